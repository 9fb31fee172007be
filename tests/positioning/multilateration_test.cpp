// Tests of positioning/multilateration (TDOA, unknown emission time): exact geometry, a Monte Carlo check
// of the reported covariance, the confounding of height and clock offset, and every refusal.
#include "positioning/multilateration.h"

#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <vector>

#include "engine/core/rng.h"

namespace {

using upsim::Box;
using upsim::RngKey;
using upsim::RngStream;
using upsim::Vec3;
using namespace upsim::positioning;

constexpr double kC = 343.0;  // m/s

Box Room() {
  Box b;
  b.size_m = Vec3(6.0, 3.0, 3.0);
  return b;
}

std::vector<Vec3> SixAnchors() {
  return {Vec3(0.5, 0.5, 2.9), Vec3(5.5, 0.5, 2.9), Vec3(5.5, 2.5, 2.9),
          Vec3(0.5, 2.5, 2.9), Vec3(3.0, 0.1, 1.5), Vec3(3.0, 2.9, 0.3)};
}

std::vector<double> Arrivals(const std::vector<Vec3>& anchors, const Vec3& x, double t0_s) {
  std::vector<double> t;
  for (const Vec3& a : anchors) t.push_back(t0_s + (x - a).norm() / kC);
  return t;
}

RngStream Stream(std::uint64_t trial) {
  return RngStream(RngKey{.seed = 2026, .point = 6, .trial = trial, .purpose = upsim::RngPurpose::kTest});
}

MultilaterationOptions RoomOptions() {
  MultilaterationOptions o;
  o.bounds = Room();
  return o;
}

}  // namespace

TEST_CASE("Multilaterate: exact arrivals with an unknown emission time recover position and offset",
          "[multilateration]") {
  const std::vector<Vec3> six = SixAnchors();
  for (std::uint64_t t = 0; t < 30; ++t) {
    RngStream rng = Stream(t);
    const Vec3 x(rng.Uniform(0.3, 5.7), rng.Uniform(0.3, 2.7), rng.Uniform(0.3, 2.7));
    // Offsets from a few ms to an absolute clock reading of 1000 s (conditioning of the start).
    const double t0 = t % 3 == 0 ? 1000.0 + rng.Uniform(0, 1) : rng.Uniform(-0.05, 0.05);
    for (std::size_t n : {6u, 5u}) {
      const std::vector<Vec3> a(six.begin(), six.begin() + n);
      const MultilaterationSummary s = Multilaterate(a, Arrivals(a, x, t0), kC, RoomOptions());
      INFO("trial " << t << ", " << n << " anchors: " << SolveStatusName(s.status) << " " << s.message);
      REQUIRE(s.status == SolveStatus::kOk);
      REQUIRE((s.position_m - x).norm() < 1e-9 * (t % 3 == 0 ? 1e3 : 1.0));
      REQUIRE(std::abs(s.clock_offset_s - t0) < 1e-9 / kC * (t % 3 == 0 ? 1e3 : 1.0));
    }
  }
  SECTION("four anchors in general position (two roots, causality and bounds decide)") {
    const std::vector<Vec3> four = {Vec3(0.5, 0.5, 2.9), Vec3(5.5, 0.5, 2.9), Vec3(3.0, 2.9, 0.3),
                                    Vec3(0.3, 2.0, 0.5)};
    int solved = 0;
    for (std::uint64_t t = 0; t < 30; ++t) {
      RngStream rng = Stream(100 + t);
      const Vec3 x(rng.Uniform(0.5, 5.5), rng.Uniform(0.5, 2.5), rng.Uniform(0.5, 2.5));
      const MultilaterationSummary s = Multilaterate(four, Arrivals(four, x, 0.002), kC, RoomOptions());
      REQUIRE(s.status == SolveStatus::kOk);
      if ((s.position_m - x).norm() < 1e-8) ++solved;
      if (!s.mirror_ambiguous) REQUIRE((s.position_m - x).norm() < 1e-8);
    }
    // When both roots are causal and inside the room the data cannot tell them apart; most are resolved.
    CHECK(solved >= 25);
  }
  SECTION("coplanar anchors (four on the ceiling): mirror pair, inside bounds keeps the room") {
    const std::vector<Vec3> ceiling = {Vec3(0.5, 0.5, 3.0), Vec3(5.5, 0.5, 3.0), Vec3(5.0, 2.6, 3.0),
                                       Vec3(1.0, 2.0, 3.0)};
    const Vec3 x(1.7, 1.1, 0.9);
    const MultilaterationSummary s = Multilaterate(ceiling, Arrivals(ceiling, x, 0.01), kC, RoomOptions());
    REQUIRE(s.status == SolveStatus::kOk);
    REQUIRE((s.position_m - x).norm() < 1e-8);
    REQUIRE(std::abs(s.clock_offset_s - 0.01) < 1e-8 / kC);
    REQUIRE(s.mirror_ambiguous);
    REQUIRE((s.mirror_position_m - Vec3(1.7, 1.1, 5.1)).norm() < 1e-8);
    // Coplanar anchors correlate height and clock offset strongly.
    REQUIRE(std::abs(s.height_clock_correlation) > 0.5);
  }
}

TEST_CASE("Multilaterate: reported covariance matches 3000 noisy solves", "[multilateration]") {
  const std::vector<Vec3> six = SixAnchors();
  const Vec3 x(2.2, 1.4, 1.1);
  const double t0 = 0.0123, sigma_s = 2e-3 / kC;
  MultilaterationOptions o = RoomOptions();
  o.arrival_sigma_s = sigma_s;
  const MultilaterationSummary ref = Multilaterate(six, Arrivals(six, x, t0), kC, o);
  REQUIRE(ref.status == SolveStatus::kOk);
  // Analytic: sigma_r^2 (J^T J)^-1 with J rows [u_i^T, 1], u_i the unit vectors, clock column in metres.
  Eigen::MatrixXd j(6, 4);
  for (int i = 0; i < 6; ++i) j.row(i) << (x - six[i]).normalized().transpose(), 1.0;
  const Eigen::Matrix4d analytic_m =
      (kC * sigma_s) * (kC * sigma_s) * Eigen::Matrix4d(j.transpose() * j).inverse();
  REQUIRE((ref.covariance_m2 - analytic_m.topLeftCorner<3, 3>()).norm() < 1e-9 * analytic_m.norm());
  REQUIRE(ref.clock_offset_sigma_s == Approx(std::sqrt(analytic_m(3, 3)) / kC).epsilon(1e-9));
  REQUIRE(ref.pdop ==
          Approx(std::sqrt(analytic_m.topLeftCorner<3, 3>().trace()) / (kC * sigma_s)).epsilon(1e-9));

  const int trials = 3000;
  std::vector<Eigen::Vector4d> errs(trials);
  Eigen::Vector4d mean = Eigen::Vector4d::Zero();
  o.compute_covariance = false;
  for (int t = 0; t < trials; ++t) {
    RngStream rng = Stream(2000 + t);
    std::vector<double> ts = Arrivals(six, x, t0);
    for (double& ti : ts) ti += rng.Normal(0.0, sigma_s);
    const MultilaterationSummary s = Multilaterate(six, ts, kC, o);
    REQUIRE(s.status == SolveStatus::kOk);
    errs[t] << s.position_m - x, s.clock_offset_s - t0;
    mean += errs[t];
  }
  mean /= trials;
  Eigen::Matrix4d sample = Eigen::Matrix4d::Zero();
  for (const auto& e : errs) sample += (e - mean) * (e - mean).transpose();
  sample /= trials - 1;
  CHECK(sample.topLeftCorner<3, 3>().trace() == Approx(ref.covariance_m2.trace()).epsilon(0.10));
  for (int k = 0; k < 4; ++k) CHECK(sample(k, k) == Approx(ref.covariance_full(k, k)).epsilon(0.10));
}

TEST_CASE("Multilaterate: height and clock offset confounded -> kSingular", "[multilateration]") {
  // Anchors on a circle in z = 3 and the source on its axis: every u_i . z is the same, so the z column of
  // the Jacobian is proportional to the clock column.
  std::vector<Vec3> circle;
  for (int k = 0; k < 5; ++k) {
    const double phi = 2.0 * M_PI * k / 5.0;
    circle.push_back(Vec3(3.0 + 1.2 * std::cos(phi), 1.5 + 1.2 * std::sin(phi), 3.0));
  }
  const MultilaterationSummary s =
      Multilaterate(circle, Arrivals(circle, Vec3(3.0, 1.5, 1.0), 0.004), kC, RoomOptions());
  REQUIRE(s.status == SolveStatus::kSingular);
  REQUIRE(s.rcond < 1e-6);
  REQUIRE_FALSE(s.message.empty());
  // Off the axis the same anchors work.
  const Vec3 off(4.6, 0.7, 1.0);
  const MultilaterationSummary ok = Multilaterate(circle, Arrivals(circle, off, 0.004), kC, RoomOptions());
  REQUIRE(ok.status == SolveStatus::kOk);
  REQUIRE((ok.position_m - off).norm() < 1e-8);
}

TEST_CASE("Multilaterate: each degenerate case returns its status", "[multilateration]") {
  const std::vector<Vec3> six = SixAnchors();
  const Vec3 x(2.2, 1.4, 1.1);
  const std::vector<double> t = Arrivals(six, x, 0.001);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const MultilaterationOptions o = RoomOptions();
  // Khyam's three reference points cannot fix position and emission time.
  const std::vector<Vec3> khyam = {Vec3(2.4, 0.6, 0.0), Vec3(3.6, 0.6, 0.0), Vec3(3.0, 1.2, 0.0)};
  CHECK(Multilaterate(khyam, Arrivals(khyam, Vec3(2.95, 0.95, 1.0), 0.0), kC, o).status ==
        SolveStatus::kTooFewAnchors);
  const std::vector<Vec3> line = {Vec3(0, 1, 1), Vec3(1, 1, 1), Vec3(2, 1, 1), Vec3(4, 1, 1), Vec3(5, 1, 1)};
  CHECK(Multilaterate(line, Arrivals(line, x, 0.0), kC, o).status == SolveStatus::kDegenerateGeometry);
  std::vector<double> bad = t;
  bad[2] = nan;
  CHECK(Multilaterate(six, bad, kC, o).status == SolveStatus::kInvalidInput);
  bad[2] = std::numeric_limits<double>::infinity();
  CHECK(Multilaterate(six, bad, kC, o).status == SolveStatus::kInvalidInput);
  CHECK(Multilaterate(six, {t[0], t[1]}, kC, o).status == SolveStatus::kInvalidInput);
  CHECK(Multilaterate(six, t, 0.0, o).status == SolveStatus::kInvalidInput);
  CHECK(Multilaterate(six, t, nan, o).status == SolveStatus::kInvalidInput);
  std::vector<Vec3> bad_anchor = six;
  bad_anchor[0].z() = nan;
  CHECK(Multilaterate(bad_anchor, t, kC, o).status == SolveStatus::kInvalidInput);
  // Options refused.
  std::string error;
  CHECK(MultilaterationOptions().IsValid(&error));
  MultilaterationOptions b = o;
  b.arrival_sigma_s = -1.0;
  CHECK_FALSE(b.IsValid(&error));
  CHECK(Multilaterate(six, t, kC, b).status == SolveStatus::kInvalidInput);
  b = o;
  b.singular_rcond = 0.0;
  CHECK_FALSE(b.IsValid(&error));
  b = o;
  b.loss_scale_m = -0.01;
  CHECK_FALSE(b.IsValid(&error));
  b = o;
  b.max_iterations = 0;
  CHECK_FALSE(b.IsValid(&error));
  b = {};
  b.use_bounds = true;
  CHECK_FALSE(b.IsValid(&error));
  // No convergence.
  b = o;
  b.max_iterations = 1;
  std::vector<double> noisy = t;
  RngStream rng = Stream(55);
  for (double& ti : noisy) ti += rng.Normal(0.0, 0.3 / kC);
  CHECK(Multilaterate(six, noisy, kC, b).status == SolveStatus::kNoConvergence);
}

TEST_CASE("Multilaterate: a robust loss resists one late arrival (a multipath echo)", "[multilateration]") {
  // Eight anchors near the room corners: with 4 unknowns, redundancy 4, so that one outlier is identifiable
  // from any anchor (with six, an outlier on a high-leverage anchor is nearly invisible in the residuals).
  std::vector<Vec3> eight;
  for (double ax : {0.1, 5.9})
    for (double ay : {0.1, 2.9})
      for (double az : {0.1, 2.9}) eight.push_back(Vec3(ax, ay, az));
  int better = 0;
  for (std::uint64_t k = 0; k < 40; ++k) {
    RngStream rng = Stream(700 + k);
    const Vec3 x(rng.Uniform(1.0, 5.0), rng.Uniform(0.7, 2.3), rng.Uniform(0.5, 2.0));
    std::vector<double> t = Arrivals(eight, x, 0.003);
    for (double& ti : t) ti += rng.Normal(0.0, 1e-3 / kC);
    t[k % 8] += 0.5 / kC;
    MultilaterationOptions o = RoomOptions();
    const MultilaterationSummary plain = Multilaterate(eight, t, kC, o);
    o.loss = RobustLoss::kHuber;
    o.loss_scale_m = 0.005;
    const MultilaterationSummary huber = Multilaterate(eight, t, kC, o);
    REQUIRE(plain.status == SolveStatus::kOk);
    if (huber.status == SolveStatus::kOk && (huber.position_m - x).norm() < (plain.position_m - x).norm())
      ++better;
  }
  CHECK(better >= 36);
}
