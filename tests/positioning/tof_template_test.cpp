// template_xcorr (Pullano 2020): TOF increments against one calibrated template, through
// acquisition timing jitter; refusals.
#include "positioning/tof_template.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "positioning/tof_xcorr.h"
#include "tof_test_util.h"

using namespace upsim;
using namespace upsim::positioning;
using namespace upsim::tof_test;

namespace {

constexpr double kFs = 1e6;
constexpr int kRecord = 3000;  // 3 ms
constexpr double kF = 60e3;    // Pullano's 60 kHz PVDF transducers

// A Hann-windowed burst of `cycles` cycles at 60 kHz.
std::vector<double> Burst(int cycles) {
  const int n = static_cast<int>(std::lround(cycles / kF * kFs));
  std::vector<double> s(n);
  for (int i = 0; i < n; ++i) s[i] = (0.5 - 0.5 * std::cos(kTwoPi * i / n)) * std::sin(kTwoPi * kF * i / kFs);
  return s;
}

// One pulse-echo acquisition: the electrical feedthrough (the 10-cycle drive burst) at the
// emission instant and the acoustic echo (a longer 14-cycle burst: the transducers ring) at tof,
// both seen through a time axis shifted by the acquisition jitter.
Signal Acquisition(const Signal& emission, double tof_s, double jitter_s, std::uint64_t trial) {
  std::vector<double> y = Delay(emission.samples, (emission.start_s + jitter_s) * kFs, kRecord);
  const std::vector<double> e = Delay(Burst(14), (emission.start_s + jitter_s + tof_s) * kFs, kRecord);
  for (int i = 0; i < kRecord; ++i) y[i] += 0.3 * e[i];
  AddNoise(&y, 0.002, trial, 5);
  return Signal{kFs, 0.0, y};
}

}  // namespace

TEST_CASE("template_xcorr recovers a sequence of known TOF increments through jitter") {
  const Signal emission{kFs, 0.1e-3, Burst(10)};
  const double v = 343.0;
  const double tof0 = 0.3 / v;  // calibrated at 0.3 m (Pullano's start distance)
  RngKey key;
  key.seed = 99;
  key.purpose = RngPurpose::kJitter;
  RngStream jitter(key);
  TemplateXcorrOptions o;
  o.template_record = Acquisition(emission, tof0, jitter.Uniform(-10e-6, 10e-6), 0);
  o.template_tof_s = tof0;
  o.max_jitter_s = 15e-6;
  o.max_tof_change_s = 0.2e-3;
  const TemplateXcorrTofEstimator est(emission, o, kRecord, kFs);
  // Plain xcorr of the echo shape against the same records: the jitter goes straight into it.
  const Signal echo_ref{kFs, emission.start_s, Burst(14)};
  XcorrOptions xo;
  xo.window.min_tof_s = 0.5e-3;
  const XcorrTofEstimator plain(echo_ref, xo, kRecord, kFs);
  double worst = 0.0, worst_plain = 0.0;
  for (int i = 1; i <= 8; ++i) {
    const double tof = tof0 + i * 1.25e-3 / v;  // one stepper turn: 1.25 mm per increment
    const double j = jitter.Uniform(-10e-6, 10e-6);
    const Signal rec = Acquisition(emission, tof, j, i);
    const TofEstimate e = est.Estimate(rec);
    REQUIRE(e.status == TofStatus::kOk);
    CHECK(e.quality > 0.9);
    worst = std::max(worst, std::abs((e.tof_s - tof0) - (tof - tof0)));
    worst_plain = std::max(worst_plain, std::abs(plain.Estimate(rec).tof_s - tof));
  }
  CHECK(worst < 20e-9);       // increments to a few ns (2E/N0 ~ 1e5 here)
  CHECK(worst_plain > 1e-6);  // while the jitter (up to 10 us) spoils the absolute xcorr TOF
}

TEST_CASE("template_xcorr refuses bad templates and answers bad records with a status") {
  const Signal emission{kFs, 0.1e-3, Burst(10)};
  TemplateXcorrOptions o;
  o.template_record = Acquisition(emission, 0.8e-3, 0.0, 0);
  o.template_tof_s = 0.8e-3;
  std::string err;
  CHECK(TemplateXcorrTofEstimator::IsValidSetup(emission, o, kRecord, kFs, &err));
  TemplateXcorrOptions b = o;
  b.template_tof_s = std::nan("");
  CHECK_FALSE(b.IsValid(&err));
  b = o;
  b.template_record.samples.resize(kRecord - 1);
  CHECK_FALSE(TemplateXcorrTofEstimator::IsValidSetup(emission, b, kRecord, kFs, &err));
  b = o;
  b.template_tof_s = 0.05e-3;  // echo window overlaps the pulse window
  CHECK_FALSE(TemplateXcorrTofEstimator::IsValidSetup(emission, b, kRecord, kFs, &err));
  b = o;
  b.template_tof_s = 5e-3;  // echo window outside the template
  CHECK_FALSE(TemplateXcorrTofEstimator::IsValidSetup(emission, b, kRecord, kFs, &err));
  b = o;
  b.max_tof_change_s = 0.0;
  CHECK_FALSE(b.IsValid(&err));
  b = o;
  b.pulse_start_s = 0.0;  // one end only
  CHECK_FALSE(b.IsValid(&err));
  b = o;
  b.template_record.samples[5] = std::nan("");
  CHECK_FALSE(TemplateXcorrTofEstimator::IsValidSetup(emission, b, kRecord, kFs, &err));

  const TemplateXcorrTofEstimator est(emission, o, kRecord, kFs);
  Signal rec = Acquisition(emission, 0.81e-3, 2e-6, 3);
  const TofEstimate e = est.Estimate(rec);
  CHECK(e.status == TofStatus::kOk);
  CHECK(std::abs(e.tof_s - 0.81e-3) < 20e-9);
  rec.samples[0] = std::nan("");
  CHECK(est.Estimate(rec).status == TofStatus::kInvalidInput);
  CHECK(est.Estimate(Signal{kFs, 0.0, std::vector<double>(kRecord, 0.0)}).status == TofStatus::kInvalidInput);
  CHECK(est.Estimate(Signal{kFs, 0.0, std::vector<double>(5, 1.0)}).status == TofStatus::kInvalidInput);
}
