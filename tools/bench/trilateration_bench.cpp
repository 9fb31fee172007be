// Trilateration / multilateration throughput: solves per second on one thread.
//
// Geometries: Khyam 2017 Table 1 (three reference points at z = 0, target 1 m above; room frame shifted
// by +3 m in x so that the room is [0, 6] x [0, 3] x [0, 3] m) and six non-coplanar anchors in the same
// room. Ranges carry 1 mm Gaussian noise from a keyed RngStream. Target: >= 20000 solves / s / core.
#include <time.h>

#include <chrono>
#include <cstdio>
#include <vector>

#include "engine/core/rng.h"
#include "positioning/multilateration.h"
#include "positioning/trilateration.h"

namespace {

using upsim::Vec3;

// CPU time of this thread: the machine is shared, so wall-clock rates understate one core's throughput.
double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}
using namespace upsim::positioning;

struct Case {
  const char* name;
  std::vector<Vec3> anchors;
  Vec3 target;
};

std::vector<std::vector<double>> NoisyRanges(const Case& c, int trials, double sigma_m) {
  std::vector<std::vector<double>> out(trials);
  for (int t = 0; t < trials; ++t) {
    upsim::RngStream rng({.seed = 7, .trial = static_cast<std::uint64_t>(t)});
    for (const Vec3& a : c.anchors) out[t].push_back((c.target - a).norm() + rng.Normal(0.0, sigma_m));
  }
  return out;
}

double SolvesPerSecond(const Case& c, const std::vector<std::vector<double>>& ranges,
                       const TrilaterationOptions& options, int* failures) {
  *failures = 0;
  const std::vector<double> no_weights;
  double sink = 0.0;
  const double t0 = ThreadCpuSeconds();
  for (const auto& r : ranges) {
    const TrilaterationSummary s = Trilaterate(c.anchors, r, no_weights, options);
    if (s.status != SolveStatus::kOk) ++*failures;
    sink += s.position_m.x();
  }
  const double dt = ThreadCpuSeconds() - t0;
  if (sink == 12345.678) std::printf(" ");
  return ranges.size() / dt;
}

}  // namespace

int main() {
  const int trials = 20000;
  const double sigma_m = 1e-3;
  upsim::Box room;
  room.size_m = Vec3(6.0, 3.0, 3.0);
  const Case khyam{"3 anchors (Khyam, coplanar)",
                   {Vec3(2.4, 0.6, 0.0), Vec3(3.6, 0.6, 0.0), Vec3(3.0, 1.2, 0.0)},
                   Vec3(2.95, 0.95, 1.0)};
  const Case six{"6 anchors (general)",
                 {Vec3(0.5, 0.5, 2.9), Vec3(5.5, 0.5, 2.9), Vec3(5.5, 2.5, 2.9), Vec3(0.5, 2.5, 2.9),
                  Vec3(3.0, 0.1, 1.5), Vec3(3.0, 2.9, 0.3)},
                 Vec3(2.2, 1.4, 1.1)};
  std::printf(
      "trilateration bench: %d solves per configuration, sigma = %.1f mm, one thread, rates per CPU second\n",
      trials, sigma_m * 1e3);
  std::printf("%-30s %-22s %-8s %-10s %12s %9s\n", "geometry", "linear solver", "loss", "covariance",
              "solves/s", "failures");
  for (const Case* c : {&khyam, &six}) {
    const auto ranges = NoisyRanges(*c, trials, sigma_m);
    for (TrilaterationLinearSolver ls :
         {TrilaterationLinearSolver::kDenseQr, TrilaterationLinearSolver::kDenseNormalCholesky}) {
      for (RobustLoss loss : {RobustLoss::kNone, RobustLoss::kHuber}) {
        for (bool cov : {false, true}) {
          TrilaterationOptions o;
          o.bounds = room;
          o.linear_solver = ls;
          o.loss = loss;
          o.loss_scale_m = 0.005;
          o.compute_covariance = cov;
          int failures = 0;
          const double rate = SolvesPerSecond(*c, ranges, o, &failures);
          std::printf("%-30s %-22s %-8s %-10s %12.0f %9d%s\n", c->name,
                      ls == TrilaterationLinearSolver::kDenseQr ? "DENSE_QR" : "DENSE_NORMAL_CHOLESKY",
                      RobustLossName(loss), cov ? "jacobian" : "off", rate, failures,
                      rate >= 20000 ? "" : "  (below 20000 target)");
        }
      }
    }
    TrilaterationOptions o;
    o.bounds = room;
    o.covariance_method = CovarianceMethod::kCeres;
    int failures = 0;
    const std::vector<std::vector<double>> few(ranges.begin(), ranges.begin() + trials / 10);
    const double rate = SolvesPerSecond(*c, few, o, &failures);
    std::printf("%-30s %-22s %-8s %-10s %12.0f %9d\n", c->name, "DENSE_QR", "none", "ceres", rate, failures);
  }

  // TDOA: six anchors, unknown emission time.
  {
    const double c_m_s = 343.0, t0_s = 0.0123;
    std::vector<std::vector<double>> times(trials);
    for (int t = 0; t < trials; ++t) {
      upsim::RngStream rng({.seed = 8, .trial = static_cast<std::uint64_t>(t)});
      for (const Vec3& a : six.anchors)
        times[t].push_back(t0_s + (six.target - a).norm() / c_m_s + rng.Normal(0.0, sigma_m / c_m_s));
    }
    for (bool cov : {false, true}) {
      MultilaterationOptions o;
      o.bounds = room;
      o.compute_covariance = cov;
      int failures = 0;
      double sink = 0.0;
      const double t0 = ThreadCpuSeconds();
      for (const auto& ts : times) {
        const MultilaterationSummary s = Multilaterate(six.anchors, ts, c_m_s, o);
        if (s.status != SolveStatus::kOk) ++failures;
        sink += s.position_m.x();
      }
      const double dt = ThreadCpuSeconds() - t0;
      std::printf("%-30s %-22s %-8s %-10s %12.0f %9d%s\n", "6 anchors TDOA (multilat.)", "DENSE_QR", "none",
                  cov ? "jacobian" : "off", trials / dt, failures, sink == 1.5 ? " " : "");
    }
  }
  return 0;
}
