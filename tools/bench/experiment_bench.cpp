// Benchmark of the trial loop on Khyam's experiment (issue 6): three simultaneous 15 ms orthogonal
// chirps at 1 MHz, six random echoes per link, xcorr with the earliest-peak rule, trilateration.
// Reports trials per second on one and two threads with band-domain records (the default) and on one
// thread with time-domain records (--time-domain), the per-trial time being the difference of two
// runs of different lengths (scene preparation and file writing cancel out), and the ratio of the
// trial time to what FFTW alone needs for the transforms a trial does, and for those a full-rate
// (1 MHz) implementation does.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <sstream>

#include "engine/core/fft.h"
#include "engine/diagnostics.h"
#include "engine/experiment.h"
#include "engine/plan.h"
#include "engine/prepare.h"
#include "positioning/tof_xcorr.h"

namespace {

// The trial: scenes/khyam2017_trial.yaml.
const std::string kScene = std::string(UPSIM_SOURCE_DIR) + "/scenes/khyam2017_trial.yaml";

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

// Per-trial time of one measurement: the difference of two runs of different lengths.
double PerTrialOnce(const std::string& scene, int threads, bool band_domain) {
  const int small = 200, large = band_domain ? 5200 : 700;
  const double a = RunSeconds(scene, small, threads, band_domain);
  const double b = RunSeconds(scene, large, threads, band_domain);
  return (b - a) / (large - small);
}

double Median3(double a, double b, double c) { return std::max(std::min(a, b), std::min(std::max(a, b), c)); }

double SecondsPerCall(const std::function<void()>& f, int reps) {
  f();
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < reps; ++r) f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
}

}  // namespace

int main() {
  const std::string& scene = kScene;

  // One and two threads measured in turn, three times (the shared machine's speed drifts: each
  // speed-up is taken within one pair, and the medians are reported).
  RunSeconds(scene, 20, 1, true);  // warm-up
  RunSeconds(scene, 20, 2, true);
  double one[3], two[3], ratio[3];
  for (int r = 0; r < 3; ++r) {
    one[r] = PerTrialOnce(scene, 1, true);
    two[r] = PerTrialOnce(scene, 2, true);
    ratio[r] = one[r] / two[r];
  }
  const upsim::engine::RunOptions::RecordCounts band_counts = counts;
  const double band1 = Median3(one[0], one[1], one[2]), band2 = Median3(two[0], two[1], two[2]);
  const double speedup = Median3(ratio[0], ratio[1], ratio[2]);
  RunSeconds(scene, 20, 1, false);
  const double time1 = Median3(PerTrialOnce(scene, 1, false), PerTrialOnce(scene, 1, false),
                               PerTrialOnce(scene, 1, false));
  const upsim::engine::RunOptions::RecordCounts time_counts = counts;
  std::printf("Khyam's trial (3 x 15 ms orthogonal chirps at 1 MHz, 6 echoes per link, xcorr + earliest peak,\n"
              "trilateration); per-trial time = difference of two runs, medians of three:\n");
  std::printf("  band-domain records, 1 thread : %.3f ms per trial, %6.0f trials/s (target <= 0.4 ms, >= 2500/s)\n",
              band1 * 1e3, 1 / band1);
  std::printf("  band-domain records, 2 threads: %.3f ms per trial, %6.0f trials/s; speed-up %.2f (target >= 1.8;\n"
              "    the three pairs: %.2f %.2f %.2f)\n",
              band2 * 1e3, 1 / band2, speedup, ratio[0], ratio[1], ratio[2]);
  std::printf("  time-domain records, 1 thread : %.3f ms per trial, %6.0f trials/s (--time-domain; %.1f x slower)\n",
              time1 * 1e3, 1 / time1, time1 / band1);
  std::printf("  records made in the band / time domain: %lld / %lld (band runs), %lld / %lld (time runs)\n",
              static_cast<long long>(band_counts.band_domain), static_cast<long long>(band_counts.time_domain),
              static_cast<long long>(time_counts.band_domain), static_cast<long long>(time_counts.time_domain));
  std::printf("  NumPy/SciPy reference (issue 6): about 1.6 ms per trial on one core\n");

  // FFTW alone. The transforms a band-domain trial does: per link one complex inverse FFT of the
  // correlator's decimated size M (the record's spectrum is built on the band, never transformed).
  upsim::engine::PreparedScene prepared;
  upsim::engine::Diagnostics diags;
  if (!upsim::engine::PrepareScene(scene, std::string(UPSIM_SOURCE_DIR) + "/data", &prepared, &diags)) {
    std::fprintf(stderr, "%s", diags.Format().c_str());
    return 1;
  }
  const upsim::engine::PointPlan& plan = prepared.points[0].plan;
  double fft_band = 0;
  std::printf("  correlator bands (band_loss %g):", plan.estimators[0].specs[0].xcorr.band_loss);
  for (size_t tx = 0; tx < plan.estimators[0].references.size(); ++tx) {
    upsim::positioning::XcorrOptions xo = plan.estimators[0].specs[tx].xcorr;
    xo.fft_size = plan.record_samples;
    const upsim::positioning::XcorrTofEstimator est(plan.estimators[0].references[tx], xo, plan.record_samples,
                                                    plan.sample_rate_hz);
    const int m = est.filter().decimated_size();
    std::printf(" %d bins (M = %d)", est.filter().band_bins(), m);
    upsim::ComplexFft small(m);
    upsim::FftwVector<upsim::Complex> in(m, upsim::Complex(0.5, 0.1)), out(m);
    fft_band += SecondsPerCall([&] { small.Inverse(in.data(), out.data()); }, 4000);
  }
  std::printf("\n");
  // What a full-rate implementation transforms: per link the record (25000 samples) padded to a fast
  // size for the linear correlation with the 15 ms reference, forward and inverse.
  const int n = upsim::NextFastFftSize(plan.record_samples + 15000);
  upsim::RealFft fft(n);
  upsim::FftwVector<double> x(n, 0.5), y(n);
  upsim::FftwVector<upsim::Complex> X(n / 2 + 1);
  const double fft_full = 3 * SecondsPerCall([&] {
    fft.Forward(x.data(), X.data());
    fft.Inverse(X.data(), y.data());
  }, 300);
  std::printf("  FFTW alone, the transforms of a band-domain trial (3 complex inverse FFTs of size M): %.4f ms;\n"
              "    trial time / that = %.1f\n", fft_band * 1e3, band1 / fft_band);
  std::printf("  FFTW alone, a full-rate trial's transforms (3 forward + 3 inverse real FFTs of %d points): %.3f ms;\n"
              "    band-domain trial time / that = %.2f, time-domain trial time / that = %.1f\n",
              n, fft_full * 1e3, band1 / fft_full, time1 / fft_full);
  return 0;
}
