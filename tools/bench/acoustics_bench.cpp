// Benchmark of the room model: 4 x 4 x 4 m shoebox, beta 0.6 on every wall, fs 1 MHz, every
// image arriving within a 0.1 s response, single-threaded. Times ComputeImageSources() plus
// RenderImpulseResponse(), without air absorption (the figure compared with other tools) and
// with ISO 9613-1 absorption (reported beside it). Best and median of repeated runs.
//
// Reference figures for the same room (from the issue): pyroomacoustics ~12 ms on two
// threads, Habets' RIR generator ~420 ms. Target here: <= 6 ms single-threaded.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "acoustics/image_source.h"
#include "acoustics/medium.h"
#include "acoustics/render.h"

using namespace upsim;
using namespace upsim::acoustics;

namespace {

struct Timing {
  double best_ms, median_ms;
  size_t images;
  double checksum;
};

Timing Run(const Medium& medium, int repeats) {
  ShoeboxRoom room;
  room.size_m = Vec3(4, 4, 4);
  room.reflection.fill(0.6);
  ImageSourceOptions io;
  io.max_order = -1;
  io.max_delay_s = 0.1;
  io.speed_of_sound_m_s = medium.speed_of_sound_m_s();
  RenderOptions ro;
  ro.sample_rate_hz = 1e6;
  ro.n_samples = 100000;
  std::vector<double> times;
  Timing t{};
  std::vector<double> out(ro.n_samples);
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    std::fill(out.begin(), out.end(), 0.0);
    const auto images = ComputeImageSources(room, Vec3(1, 1, 1.5), Vec3(2.5, 3, 1.2), io);
    RenderImpulseResponse(images, medium, ro, out.data());
    const auto t1 = std::chrono::steady_clock::now();
    times.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    t.images = images.size();
    t.checksum = 0;
    for (double v : out) t.checksum += v * v;
  }
  std::sort(times.begin(), times.end());
  t.best_ms = times.front();
  t.median_ms = times[times.size() / 2];
  return t;
}

}  // namespace

int main() {
  MediumOptions none;
  none.air_absorption = AirAbsorption::kNone;
  MediumOptions iso;
  iso.air_absorption = AirAbsorption::kIso9613;
  const Medium m_none(none), m_iso(iso);
  Run(m_none, 3);  // warm-up (page faults, FFTW plans)
  const Timing a = Run(m_none, 51);
  const Timing b = Run(m_iso, 21);
  std::printf("acoustics bench: 4x4x4 m, beta 0.6, fs 1 MHz, 0.1 s response (100000 samples), 1 thread\n");
  std::printf("  images: %zu (c = %.2f m/s)\n", a.images, m_none.speed_of_sound_m_s());
  std::printf("  images + render, no absorption: best %.2f ms, median %.2f ms (target 6 ms; "
              "pyroomacoustics ~12 ms on 2 threads: %.1fx; Habets ~420 ms: %.0fx)\n",
              a.best_ms, a.median_ms, 12.0 / a.median_ms, 420.0 / a.median_ms);
  std::printf("  images + render, iso9613:       best %.2f ms, median %.2f ms (%.1fx the lossless time)\n",
              b.best_ms, b.median_ms, b.median_ms / a.median_ms);
  std::printf("  response energy: %.6e (none), %.6e (iso9613)\n", a.checksum, b.checksum);
  return 0;
}
