// threshold (Pullano's baseline): first crossing on the rectified signal and on the envelope.
#include "positioning/tof_threshold.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "tof_test_util.h"

using namespace upsim;
using namespace upsim::positioning;
using namespace upsim::tof_test;

namespace {
constexpr double kFs = 1e6;
constexpr int kRecord = 4000;
constexpr double kF = 60e3;
}  // namespace

TEST_CASE("threshold on the rectified record: a gated cosine burst crosses at its arrival") {
  // A hard-gated cosine burst (amplitude 1 at once) placed at an integer sample in the time domain.
  const int n_burst = 200;
  Signal ref{kFs, 0.05e-3, std::vector<double>(n_burst)};
  for (int i = 0; i < n_burst; ++i) ref.samples[i] = std::cos(kTwoPi * kF * i / kFs);
  const int arrival = 2100;  // samples after the record start
  Signal rec{kFs, 0.0, std::vector<double>(kRecord, 0.0)};
  for (int i = 0; i < n_burst; ++i) rec.samples[arrival + i] = ref.samples[i];
  AddNoise(&rec.samples, 0.01, 1);
  const double tof = arrival / kFs - ref.start_s;
  ThresholdOptions o;  // 5 x noise RMS over the first 1 ms
  const TofEstimate e = ThresholdTofEstimator(ref, o, kRecord, kFs).Estimate(rec);
  REQUIRE(e.status == TofStatus::kOk);
  CHECK(std::abs(e.tof_s - tof) <= 1.0 / kFs);
  CHECK(e.quality > 10.0);
  o.level = ThresholdLevel::kFractionOfMax;
  o.fraction_of_max = 0.5;
  const TofEstimate f = ThresholdTofEstimator(ref, o, kRecord, kFs).Estimate(rec);
  REQUIRE(f.status == TofStatus::kOk);
  CHECK(std::abs(f.tof_s - tof) <= 1.0 / kFs);
  CHECK(f.quality == Approx(2.0));
  // A level no sample reaches.
  o.level = ThresholdLevel::kNoiseMultiple;
  o.noise_multiple = 1e4;
  CHECK(ThresholdTofEstimator(ref, o, kRecord, kFs).Estimate(rec).status == TofStatus::kNoPeak);
  // A window past the end of the record.
  o.noise_multiple = 5.0;
  o.window.min_tof_s = 1.0;
  o.window.max_tof_s = 2.0;
  CHECK(ThresholdTofEstimator(ref, o, kRecord, kFs).Estimate(rec).status == TofStatus::kOutOfRange);
}

TEST_CASE("threshold on the envelope: half-maximum of a Hann burst, compensated by T_b / 4") {
  const int n_burst = 250;  // 15 cycles at 60 kHz
  Signal ref{kFs, 0.0, std::vector<double>(n_burst)};
  for (int i = 0; i < n_burst; ++i)
    ref.samples[i] = (0.5 - 0.5 * std::cos(kTwoPi * i / n_burst)) * std::sin(kTwoPi * kF * i / kFs);
  const double tof = 1.8765e-3;
  Signal rec{kFs, 0.0, Delay(ref.samples, tof * kFs, kRecord)};
  AddNoise(&rec.samples, 0.005, 2);
  ThresholdOptions o;
  o.detector = ThresholdDetector::kEnvelope;
  o.level = ThresholdLevel::kFractionOfMax;
  o.fraction_of_max = 0.5;
  o.delay_compensation_s = 0.25 * n_burst / kFs;  // the Hann envelope reaches half height at T_b / 4
  const TofEstimate e = ThresholdTofEstimator(ref, o, kRecord, kFs).Estimate(rec);
  REQUIRE(e.status == TofStatus::kOk);
  CHECK(std::abs(e.tof_s - tof) < 1.5e-6);
  o.level = ThresholdLevel::kNoiseMultiple;  // an earlier crossing at 5 x the noise envelope
  const TofEstimate f = ThresholdTofEstimator(ref, o, kRecord, kFs).Estimate(rec);
  REQUIRE(f.status == TofStatus::kOk);
  CHECK(f.tof_s < e.tof_s);
  // ... but not before the band-limited envelope starts to rise: the analytic envelope is
  // non-causal and leads the arrival by about the inverse band width (here ~20 kHz: ~25 us).
  CHECK(f.tof_s > tof - o.delay_compensation_s - 25e-6);
}

TEST_CASE("threshold refuses bad options and answers bad records with a status") {
  Signal ref{kFs, 0.0, Chirp(35e3, 45e3, 1e-3, kFs)};
  std::string err;
  ThresholdOptions o;
  CHECK(ThresholdTofEstimator::IsValidSetup(ref, o, kRecord, kFs, &err));
  ThresholdOptions b = o;
  b.noise_window_s = 10e-3;  // longer than the record
  CHECK_FALSE(ThresholdTofEstimator::IsValidSetup(ref, b, kRecord, kFs, &err));
  b = o;
  b.noise_multiple = 0.0;
  CHECK_FALSE(b.IsValid(&err));
  b = o;
  b.level = ThresholdLevel::kFractionOfMax;
  b.fraction_of_max = 1.5;
  CHECK_FALSE(b.IsValid(&err));
  b = o;
  b.detector = static_cast<ThresholdDetector>(5);
  CHECK_FALSE(b.IsValid(&err));
  CHECK_FALSE(
      ThresholdTofEstimator::IsValidSetup(ref, o, 500, kFs, &err));  // record shorter than the reference
  ThresholdDetector d;
  CHECK(ParseThresholdDetector("envelope", &d));
  CHECK_FALSE(ParseThresholdDetector("hilbert", &d));

  const ThresholdTofEstimator est(ref, o, kRecord, kFs);
  Signal rec{kFs, 0.0, Delay(ref.samples, 2000.0, kRecord)};
  AddNoise(&rec.samples, 0.01, 3);
  CHECK(est.Estimate(rec).status == TofStatus::kOk);
  rec.samples[3] = std::nan("");
  CHECK(est.Estimate(rec).status == TofStatus::kInvalidInput);
  CHECK(est.Estimate(Signal{kFs, 0.0, std::vector<double>(kRecord, 0.0)}).status == TofStatus::kInvalidInput);
  CHECK(est.Estimate(Signal{kFs, 0.0, std::vector<double>(999, 1.0)}).status == TofStatus::kInvalidInput);
}
