#!/usr/bin/env bash
# Configures and builds upsim into build/ (Release, Ninja, ccache when present).
#   tools/build.sh            every target (the CLI, the test executables, the benchmarks)
#   tools/build.sh TARGET...  only those (e.g. `upsim`: what tools/demo.sh needs)
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
if [[ $# -gt 0 ]]; then
  cmake --build build -j "$(nproc)" --target "$@"
else
  cmake --build build -j "$(nproc)"
fi
