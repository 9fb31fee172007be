#!/usr/bin/env bash
# Builds upsim and runs the whole test suite with ctest. Installs missing
# Debian packages first, so it works on a fresh Debian 12 machine.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/build.sh
ctest --test-dir build --output-on-failure -j "$(nproc)" "$@"
