// Benchmark of the trial loop on Khyam's experiment (issue 6): three simultaneous 15 ms orthogonal
// chirps at 1 MHz, six random echoes per link, xcorr with the earliest-peak rule, trilateration.
// Reports trials per second on one and two threads (the per-trial time is the difference of two
// runs of different lengths, so scene preparation and file writing cancel out), and the ratio of
// the trial time to what FFTW alone needs for the transforms a trial does.
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/core/fft.h"
#include "engine/experiment.h"

namespace {

const char* kScene = R"(upsim: 1
name: khyam_bench
sample_rate_hz: 1000000
duration_s: 0.025
medium: {temperature_c: 23, air_absorption: none}
room: {size_m: [6, 3, 3], reflection: 0}
propagation: {model: direct}
transmitters:
  - {id: T1, position_m: [0.5, 1.0, 0.05], transducer: ideal}
  - {id: T2, position_m: [3.5, 1.0, 0.05], transducer: ideal}
  - {id: T3, position_m: [2.0, 2.5, 0.05], transducer: ideal}
receivers:
  - {id: R1, position_m: [2.0, 1.5, 1.0], transducer: ideal}
waveforms:
  base: {type: chirp, f_start_hz: 35000, f_stop_hz: 45000, duration_s: 0.005}
access: {scheme: orthogonal_chirp, waveform: base}
noise: {snr_db: 0, reference: record}
multipath: {model: random_echoes, count: 6, reflection: 0.7, min_separation_s: 0.0001, max_excess_delay_s: 0.004}
estimators:
  - {name: cc_ep, type: xcorr, refine: parabolic, earliest_peak: 0.8}
positioning: {architecture: passive, mirror: above}
trials: 10
seed: 1
)";

upsim::engine::RunOptions::RecordCounts counts;

double RunSeconds(const std::string& scene, int trials, int threads, bool band_domain = true) {
  upsim::engine::RunOptions o;
  o.band_domain_records = band_domain;
  o.record_counts = &counts;
  o.scene_path = scene;
  o.output_path = (std::filesystem::temp_directory_path() / "upsim_bench_experiment.h5").string();
  o.data_dir = std::string(UPSIM_SOURCE_DIR) + "/data";
  o.trials = trials;
  o.threads = threads;
  o.force = true;
  o.quiet = true;
  std::ostringstream out, err;
  const auto t0 = std::chrono::steady_clock::now();
  if (upsim::engine::RunExperiment(o, out, err) != 0) {
    std::fprintf(stderr, "run failed: %s\n", err.str().c_str());
    std::exit(1);
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main() {
  const std::string scene = (std::filesystem::temp_directory_path() / "upsim_bench_khyam.yaml").string();
  std::ofstream(scene) << kScene;
  const int small = 100, large = 600;
  double per_trial[3] = {0, 0, 0};
  for (int threads : {1, 2}) {
    RunSeconds(scene, 20, threads);  // warm-up
    const double a = RunSeconds(scene, small, threads), b = RunSeconds(scene, large, threads);
    per_trial[threads] = (b - a) / (large - small);
    std::printf("threads %d: %.3f ms per trial, %.0f trials/s\n", threads, per_trial[threads] * 1e3,
                1.0 / per_trial[threads]);
  }
  std::printf("records: %lld band-domain, %lld time-domain\n", (long long)counts.band_domain, (long long)counts.time_domain);
  std::printf("speed-up on 2 threads: %.2f (target >= 1.8)\n", per_trial[1] / per_trial[2]);
  std::printf("target: >= 2500 trials/s on one thread (0.4 ms); NumPy/SciPy reference ~1.6 ms\n");

  // FFTW alone: the transforms of one trial are, per link (3), a forward real FFT of the record and
  // an inverse of the correlation; the record is 25000 samples, padded to a fast size.
  const int n = upsim::NextFastFftSize(25000 + 15000);
  upsim::RealFft fft(n);
  upsim::FftwVector<double> x(n, 0.5), y(n);
  upsim::FftwVector<upsim::Complex> X(n / 2 + 1);
  const int reps = 400;
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < reps; ++r) {
    fft.Forward(x.data(), X.data());
    fft.Inverse(X.data(), y.data());
  }
  const double fft_pair = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
  const double fft_trial = 3 * fft_pair;
  std::printf("FFTW alone: %.3f ms per trial (3 forward + 3 inverse real FFTs of %d points)\n", fft_trial * 1e3, n);
  std::printf("trial time / FFTW time: %.1f\n", per_trial[1] / fft_trial);
  return 0;
}
