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
#include <ctime>
#include <vector>

#include "acoustics/image_source.h"
#include "acoustics/medium.h"
#include "acoustics/propagation.h"
#include "acoustics/render.h"
#include "acoustics/transducer.h"
#include "engine/core/units.h"

using namespace upsim;
using namespace upsim::acoustics;

namespace {

// CPU time of this thread: the machine is shared, and wall-clock medians include time slices
// given to other processes (visible as ~4 ms steps under load); CPU time does not.
double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

struct Timing {
  double best_ms, median_ms, cpu_median_ms;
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
  std::vector<double> times, cpu;
  Timing t{};
  std::vector<double> out(ro.n_samples);
  for (int r = 0; r < repeats; ++r) {
    const double c0 = ThreadCpuMs();
    const auto t0 = std::chrono::steady_clock::now();
    std::fill(out.begin(), out.end(), 0.0);
    const auto images = ComputeImageSources(room, Vec3(1, 1, 1.5), Vec3(2.5, 3, 1.2), io);
    RenderImpulseResponse(images, medium, ro, out.data());
    const auto t1 = std::chrono::steady_clock::now();
    times.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    cpu.push_back(ThreadCpuMs() - c0);
    t.images = images.size();
    t.checksum = 0;
    for (double v : out) t.checksum += v * v;
  }
  std::sort(times.begin(), times.end());
  t.best_ms = times.front();
  t.median_ms = times[times.size() / 2];
  std::sort(cpu.begin(), cpu.end());
  t.cpu_median_ms = cpu[cpu.size() / 2];
  return t;
}

// A positioning-like scene: 3 transmitters on the ceiling facing down, 4 receivers at 1 m facing
// up, MA40S4S at both ends, 5 ms 35-45 kHz chirps, 30 ms records, every image, iso9613.
void RunPropagator(DirectivityEvaluation mode) {
  TransducerModel ma;
  std::string error;
  if (!LoadTransducer("ma40s4s", std::string(UPSIM_SOURCE_DIR) + "/data/transducers", &ma, &error)) {
    std::printf("  propagator: %s\n", error.c_str());
    return;
  }
  PropagationOptions o;
  o.room.size_m = Vec3(4, 4, 3);
  o.room.reflection.fill(0.6);
  o.sample_rate_hz = 1e6;
  o.n_samples = 30000;
  o.directivity = mode;
  Signal chirp;
  chirp.sample_rate_hz = 1e6;
  for (int i = 0; i < 5000; ++i) {
    const double t = i / 1e6;
    chirp.samples.push_back(std::sin(kTwoPi * (35e3 * t + 0.5 * (10e3 / 5e-3) * t * t)));
  }
  std::vector<Emitter> tx;
  for (const Vec3& p : {Vec3(1, 2, 2.9), Vec3(3, 2, 2.9), Vec3(2, 3, 2.9)}) {
    Emitter e;
    e.position_m = p;
    e.facing = Vec3(0, 0, -1);
    e.transducer = ma;
    e.emission = chirp;
    tx.push_back(e);
  }
  std::vector<Sensor> rx;
  for (const Vec3& p : {Vec3(1.5, 1.5, 1), Vec3(2.5, 1.5, 1), Vec3(1.5, 2.5, 1), Vec3(2.5, 2.5, 1)}) {
    Sensor s;
    s.position_m = p;
    s.facing = Vec3(0, 0, 1);
    s.transducer = ma;
    rx.push_back(s);
  }
  const double t0 = ThreadCpuMs();
  const Propagator prop(o, tx, rx);
  const double t1 = ThreadCpuMs();
  double energy = 0;
  for (int r = 0; r < prop.num_receivers(); ++r) energy += prop.RenderReceiver(r).Energy();
  const double t2 = ThreadCpuMs();
  std::printf(
      "  propagator, 3 tx x 4 rx, ma40s4s both ends, 30 ms records, %zu images per link, %s directivity:\n"
      "    CPU time: construct %.1f ms, render all 4 receivers %.1f ms (%.1f ms per link); energy %.3e V^2\n",
      prop.Images(0, 0).size(),
      mode == DirectivityEvaluation::kFrequencyDependent ? "frequency-dependent" : "centre-frequency",
      t1 - t0, t2 - t1, (t2 - t1) / 12, energy);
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
  const Timing b = Run(m_iso, 31);
  std::printf("acoustics bench: 4x4x4 m, beta 0.6, fs 1 MHz, 0.1 s response (100000 samples), 1 thread\n");
  std::printf("  images: %zu (c = %.2f m/s)\n", a.images, m_none.speed_of_sound_m_s());
  std::printf("  images + render, no absorption: wall best %.2f ms, median %.2f ms; CPU median %.2f ms\n"
              "    (target 6 ms; pyroomacoustics ~12 ms on 2 threads: %.1fx faster; Habets ~420 ms: %.0fx)\n",
              a.best_ms, a.median_ms, a.cpu_median_ms, 12.0 / a.cpu_median_ms, 420.0 / a.cpu_median_ms);
  std::printf("  images + render, iso9613:       wall best %.2f ms, median %.2f ms; CPU median %.2f ms "
              "(%.1fx the lossless time)\n",
              b.best_ms, b.median_ms, b.cpu_median_ms, b.cpu_median_ms / a.cpu_median_ms);
  std::printf("  response energy: %.6e (none), %.6e (iso9613)\n", a.checksum, b.checksum);
  RunPropagator(DirectivityEvaluation::kCentreFrequency);
  RunPropagator(DirectivityEvaluation::kFrequencyDependent);
  return 0;
}
