// Building estimators by type name; unknown types and refused configurations give an error.
#include "positioning/tof_factory.h"

#include <catch2/catch.hpp>

#include "tof_test_util.h"

using namespace upsim;
using namespace upsim::positioning;
using namespace upsim::tof_test;

TEST_CASE("MakeTofEstimator builds every type and refuses unknown or unfit ones") {
  const double fs = 1e6;
  const int n = 8000;
  const Signal chirp{fs, 0.0, Chirp(35e3, 45e3, 5e-3, fs)};
  std::string err;
  TofEstimatorSpec spec;
  spec.name = "cc";
  spec.type = "xcorr";
  auto x = MakeTofEstimator(spec, chirp, n, fs, &err);
  REQUIRE(x);
  CHECK(std::string(x->type()) == "xcorr");
  const Signal rec{fs, 0.0, Delay(chirp.samples, 1234.5, n)};
  CHECK(std::abs(x->Estimate(rec).tof_s - 1234.5 / fs) < 2e-9);
  spec.type = "threshold";
  REQUIRE(MakeTofEstimator(spec, chirp, n, fs, &err));
  spec.type = "kalman";
  CHECK_FALSE(MakeTofEstimator(spec, chirp, n, fs, &err));
  CHECK(err.find("unknown type 'kalman'") != std::string::npos);
  CHECK_FALSE(IsKnownTofEstimatorType("kalman"));
  // Options that do not fit the waveform: phase_mvs without hops, fmcw on a one-shot chirp.
  spec.type = "phase_mvs";
  CHECK_FALSE(MakeTofEstimator(spec, chirp, n, fs, &err));
  CHECK(err.find("no hops") != std::string::npos);
  spec.type = "fmcw";
  spec.fmcw.f_start_hz = 35e3;
  spec.fmcw.f_stop_hz = 45e3;
  spec.fmcw.period_s = 5e-3;
  CHECK_FALSE(MakeTofEstimator(spec, chirp, n, fs, &err));
  CHECK(err.find("period") != std::string::npos);
  spec.type = "template_xcorr";  // no template record
  CHECK_FALSE(MakeTofEstimator(spec, chirp, n, fs, &err));
  spec.type = "xcorr";
  CHECK_FALSE(MakeTofEstimator(spec, chirp, 100, fs, &err));  // record shorter than the reference
  spec.xcorr.refine = static_cast<TofRefine>(42);
  CHECK_FALSE(MakeTofEstimator(spec, chirp, n, fs, &err));
}
