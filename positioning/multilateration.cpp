#include "positioning/multilateration.h"

#include <ceres/ceres.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "engine/core/errors.h"
#include "positioning/svd_internal.h"
#include "positioning/trilateration_internal.h"

namespace upsim::positioning {

bool MultilaterationOptions::IsValid(std::string* error) const {
  if (!internal::ValidateCommon(loss, loss_scale_m, max_iterations, use_bounds, bounds, mirror,
                                bounds_tolerance_m, linear_solver, coplanar_tolerance, error))
    return false;
  if (!(std::isfinite(arrival_sigma_s) && arrival_sigma_s >= 0))
    return Fail(error, "arrival_sigma_s must be finite and >= 0 (0 = from the residuals)");
  if (!(singular_rcond > 0 && singular_rcond < 1)) return Fail(error, "singular_rcond must be in (0, 1)");
  return true;
}

namespace {

constexpr double kTinyDistance2 = 1e-30;  // m^2

// e_i = |x - a_i| + b - rho_i, metres; p = (x, y, z, b).
struct ArrivalResidual {
  double ax, ay, az, rho;
  template <typename T>
  bool operator()(const T* p, T* residual) const {
    const T dx = p[0] - ax, dy = p[1] - ay, dz = p[2] - az;
    residual[0] = sqrt(dx * dx + dy * dy + dz * dz + kTinyDistance2) + p[3] - rho;
    return true;
  }
};
using ArrivalCost = ceres::AutoDiffCostFunction<ArrivalResidual, 1, 4>;

MultilaterationSummary Refused(SolveStatus status, std::string message) {
  MultilaterationSummary s;
  s.status = status;
  s.message = std::move(message);
  return s;
}

struct Candidate {
  Vec3 x;    // world frame, m
  double b;  // c * (emission time - reference time), m
};

struct TdoaStart {
  bool ok = false;
  bool singular = false;  // the differenced system lost more rank than the geometry allows
  Candidate start;        // x in the local frame
  bool ambiguous = false, fallback = false;
  std::string note;
  Vec3 other_local = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
};

// Closed-form start from the anchors in the local (u1, u2, n) frame and rho_i = c (t_i - t_ref), skipping
// anchor `skip` (-1 = none); see the header comment for the algebra.
TdoaStart ClosedFormTdoa(const std::vector<Vec3>& local_all, const std::vector<double>& rho_all,
                         const internal::AnchorGeometry& geo, const MultilaterationOptions& options,
                         int skip) {
  TdoaStart out;
  const bool coplanar = geo.layout == internal::AnchorLayout::kCoplanar;
  std::vector<Vec3> local;
  std::vector<double> rho;
  for (std::size_t i = 0; i < local_all.size(); ++i) {
    if (static_cast<int>(i) == skip) continue;
    local.push_back(local_all[i]);
    rho.push_back(rho_all[i]);
  }
  const int n = static_cast<int>(local.size());
  double mean_rho = 0.0, mean_rho2 = 0.0, mean_a2 = 0.0;
  Vec3 mean_a = Vec3::Zero();
  for (int i = 0; i < n; ++i) {
    mean_rho += rho[i] / n;
    mean_rho2 += rho[i] * rho[i] / n;
    mean_a2 += local[i].squaredNorm() / n;
    mean_a += local[i] / n;
  }
  // Mean equation: |xi|^2 - 2 mean_a.xi - b^2 + 2 mean_rho b + mean|a|^2 - mean rho^2 = 0.
  const int m = coplanar ? 3 : 4;  // unknowns of the differenced system: (xi_1, xi_2, [xi_3,] b)
  Eigen::MatrixXd a(n, m);
  Eigen::VectorXd g(n);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < m - 1; ++k) a(i, k) = -2.0 * (local[i][k] - mean_a[k]);
    a(i, m - 1) = 2.0 * (rho[i] - mean_rho);
    g[i] = (rho[i] * rho[i] - mean_rho2) - (local[i].squaredNorm() - mean_a2);
  }
  const internal::SvdResult svd = internal::Svd(a, /*thin_u=*/true, /*full_v=*/true);
  const Eigen::VectorXd& sv = svd.singular_values;
  int rank = 0;
  for (int k = 0; k < sv.size(); ++k) rank += sv[k] > 1e-9 * sv[0] ? 1 : 0;
  const Eigen::VectorXd y0 = internal::SvdSolve(svd, g, 1e-9);  // minimum-norm least squares
  std::vector<Candidate> candidates;
  if (coplanar) {
    // (q, b) from the linear system, the height from the mean equation: two mirror roots +-h.
    out.singular = rank < 3;
    const Vec3 q(y0[0], y0[1], 0.0);
    const double b = y0[2];
    const double h2 =
        b * b - 2.0 * mean_rho * b - q.squaredNorm() + 2.0 * mean_a.dot(q) - mean_a2 + mean_rho2;
    const double scale_m = geo.singular_values[0] / std::sqrt(static_cast<double>(local_all.size()));
    const double h = h2 > 0 ? std::sqrt(h2) : 1e-6 * scale_m;
    const Vec3 above(q.x(), q.y(), h), below(q.x(), q.y(), -h);
    const internal::MirrorDecision d =
        internal::ChooseMirror(geo.centroid + geo.basis * above, geo.centroid + geo.basis * below,
                               options.mirror, options.bounds, options.bounds_tolerance_m);
    out.start = {d.positive ? above : below, b};
    out.other_local = d.positive ? below : above;
    out.ambiguous = true;
    out.fallback = d.fallback;
    out.note = d.note;
    out.ok = out.start.x.allFinite() && std::isfinite(b);
    return out;
  }
  if (rank == 4) {
    out.start = {y0.head<3>(), y0[3]};
    out.note = "a single closed-form solution";
    out.ok = out.start.x.allFinite() && std::isfinite(out.start.b);
    return out;
  }
  out.singular = rank < 3;
  // One-parameter family y0 + s v; the mean equation is quadratic in s.
  const Eigen::Vector4d v = svd.v.col(3);
  const Vec3 x0 = y0.head<3>(), vx = v.head<3>();
  const double b0 = y0[3], vb = v[3];
  const double qa = vx.squaredNorm() - vb * vb;
  const double qb = 2.0 * (x0.dot(vx) - mean_a.dot(vx) - b0 * vb + mean_rho * vb);
  const double qc =
      x0.squaredNorm() - 2.0 * mean_a.dot(x0) - b0 * b0 + 2.0 * mean_rho * b0 + mean_a2 - mean_rho2;
  std::vector<double> roots;
  if (std::abs(qa) > 1e-12 * (std::abs(qb) + std::abs(qc) + 1.0)) {
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc >= 0) {
      const double sq = std::sqrt(disc);
      const double r1 = (-qb - std::copysign(sq, qb)) / (2.0 * qa);  // stable form
      roots.push_back(r1);
      if (r1 != 0.0) roots.push_back(qc / (qa * r1));
    } else {
      roots.push_back(-qb / (2.0 * qa));  // noise: the vertex
    }
  } else if (std::abs(qb) > 0) {
    roots.push_back(-qc / qb);
  } else {
    roots.push_back(0.0);
  }
  for (double s : roots) candidates.push_back({x0 + s * vx, b0 + s * vb});
  if (candidates.size() == 1) {
    out.start = candidates[0];
    out.note = "a single closed-form solution";
    out.ok = out.start.x.allFinite() && std::isfinite(out.start.b);
    return out;
  }
  // Causality: the emission precedes every arrival (rho_i - b = |x - a_i| >= 0, up to noise).
  auto causal = [&](const Candidate& cd) {
    double worst = 0.0;
    for (int i = 0; i < n; ++i) worst = std::max(worst, cd.b - rho[i]);
    return worst <= 1e-6 * (1.0 + geo.singular_values[0]);
  };
  const bool c0 = causal(candidates[0]), c1 = causal(candidates[1]);
  std::size_t chosen = 0;
  if (c0 != c1) {
    chosen = c0 ? 0 : 1;
    out.note = "two closed-form roots; kept the only one with the emission before every arrival";
  } else {
    out.ambiguous = true;
    const Vec3 w0 = geo.centroid + geo.basis * candidates[0].x,
               w1 = geo.centroid + geo.basis * candidates[1].x;
    const bool have_box = internal::HasVolume(options.bounds);
    const bool in0 = have_box && internal::OutsideDistance(options.bounds, w0) <= options.bounds_tolerance_m;
    const bool in1 = have_box && internal::OutsideDistance(options.bounds, w1) <= options.bounds_tolerance_m;
    if (in0 != in1) {
      chosen = in0 ? 0 : 1;
      out.note = "two closed-form roots (4 anchors); kept the only one inside the bounds";
    } else {
      chosen = candidates[0].x.norm() <= candidates[1].x.norm() ? 0 : 1;
      out.fallback = true;
      out.note = "two closed-form roots (4 anchors), bounds do not decide; kept the one nearer the anchors";
    }
    out.other_local = candidates[1 - chosen].x;
  }
  out.start = candidates[chosen];
  out.ok = out.start.x.allFinite() && std::isfinite(out.start.b);
  return out;
}

// sum_i rho(e_i^2) at a local-frame candidate, for choosing between starts.
double TdoaRobustCost(const std::vector<Vec3>& local, const std::vector<double>& rho,
                      const MultilaterationOptions& options, const Candidate& cd) {
  const internal::WeightedLoss loss(options.loss, options.loss_scale_m, 1.0);
  double cost = 0.0;
  for (std::size_t i = 0; i < local.size(); ++i) {
    const double e = (cd.x - local[i]).norm() + cd.b - rho[i];
    double r[3];
    loss.Evaluate(e * e, r);
    cost += r[0];
  }
  return cost;
}

}  // namespace

MultilaterationSummary Multilaterate(const std::vector<Vec3>& anchors_m,
                                     const std::vector<double>& arrival_times_s, double speed_of_sound_m_s,
                                     const MultilaterationOptions& options) {
  using internal::AnchorLayout;
  std::string error;
  if (!options.IsValid(&error)) return Refused(SolveStatus::kInvalidInput, "options: " + error);
  if (!(std::isfinite(speed_of_sound_m_s) && speed_of_sound_m_s > 0))
    return Refused(SolveStatus::kInvalidInput, "speed_of_sound_m_s must be finite and > 0");
  const int n = static_cast<int>(anchors_m.size());
  if (arrival_times_s.size() != anchors_m.size())
    return Refused(SolveStatus::kInvalidInput, "arrival_times_s has " +
                                                   std::to_string(arrival_times_s.size()) + " values for " +
                                                   std::to_string(n) + " anchors");
  for (int i = 0; i < n; ++i) {
    if (!anchors_m[i].allFinite())
      return Refused(SolveStatus::kInvalidInput, "anchor " + std::to_string(i) + " is not finite");
    if (!std::isfinite(arrival_times_s[i]))
      return Refused(SolveStatus::kInvalidInput, "arrival time " + std::to_string(i) + " is not finite");
  }
  if (n < 4)
    return Refused(SolveStatus::kTooFewAnchors,
                   "TDOA with an unknown emission time needs at least 4 anchors, got " + std::to_string(n));
  const internal::AnchorGeometry geo = internal::AnalyzeAnchors(anchors_m, options.coplanar_tolerance);
  if (geo.layout == AnchorLayout::kPoint || geo.layout == AnchorLayout::kCollinear)
    return Refused(SolveStatus::kDegenerateGeometry,
                   geo.layout == AnchorLayout::kPoint ? "all anchors coincide" : "anchors are collinear");
  const bool coplanar = geo.layout == AnchorLayout::kCoplanar;
  const double c = speed_of_sound_m_s;
  // Times relative to the earliest arrival keep rho_i = c (t_i - t_ref) small (conditioning).
  const double t_ref = *std::min_element(arrival_times_s.begin(), arrival_times_s.end());
  std::vector<double> rho(n);
  for (int i = 0; i < n; ++i) rho[i] = c * (arrival_times_s[i] - t_ref);
  std::vector<Vec3> local(n);  // anchors in the (u1, u2, n) frame at the centroid
  for (int i = 0; i < n; ++i) {
    local[i] = geo.basis.transpose() * (anchors_m[i] - geo.centroid);
    if (coplanar) local[i].z() = 0.0;
  }
  MultilaterationSummary out;
  TdoaStart best = ClosedFormTdoa(local, rho, geo, options, -1);
  const bool robust = options.loss != RobustLoss::kNone;
  if (robust && n - 1 >= (coplanar ? 4 : 5)) {
    // An outlier drags the all-arrivals start; the subset without it fits the others best under the loss.
    double best_cost = TdoaRobustCost(local, rho, options, best.start);
    for (int skip = 0; skip < n; ++skip) {
      TdoaStart cand = ClosedFormTdoa(local, rho, geo, options, skip);
      if (!cand.ok) continue;
      const double cost = TdoaRobustCost(local, rho, options, cand.start);
      if (cost < best_cost) {
        best_cost = cost;
        best = std::move(cand);
      }
    }
  }
  if (!best.ok) return Refused(SolveStatus::kSingular, "the closed-form start is not finite");
  const bool singular_start = best.singular;
  out.mirror_ambiguous = best.ambiguous;
  out.mirror_fallback = best.fallback;
  out.mirror_note = best.note;
  out.mirror_position_m = geo.centroid + geo.basis * best.other_local;
  const Candidate start{geo.centroid + geo.basis * best.start.x, best.start.b};
  if (!start.x.allFinite() || !std::isfinite(start.b))
    return Refused(SolveStatus::kSingular, "the closed-form start is not finite");

  // --- Ceres refinement of (x, b). ---
  double p[4] = {start.x.x(), start.x.y(), start.x.z(), start.b};
  if (options.use_bounds) {
    const Vec3 cl = internal::ClampInto(options.bounds, start.x, 1e-9);
    p[0] = cl.x(), p[1] = cl.y(), p[2] = cl.z();
  }
  ceres::Problem problem(internal::LeanProblemOptions());
  std::vector<ArrivalResidual> functors(n);
  std::vector<ArrivalCost> costs;
  std::vector<internal::WeightedLoss> losses;
  costs.reserve(n);
  losses.reserve(n);
  for (int i = 0; i < n; ++i) {
    functors[i] = {anchors_m[i].x(), anchors_m[i].y(), anchors_m[i].z(), rho[i]};
    costs.emplace_back(&functors[i], ceres::DO_NOT_TAKE_OWNERSHIP);
    losses.emplace_back(options.loss, options.loss_scale_m, 1.0);
    problem.AddResidualBlock(&costs[i], robust ? &losses[i] : nullptr, p);
  }
  if (options.use_bounds) {
    for (int k = 0; k < 3; ++k) {
      problem.SetParameterLowerBound(p, k, 0.0);
      problem.SetParameterUpperBound(p, k, options.bounds.size_m[k]);
    }
  }
  ceres::Solver::Options solver_options;
  internal::LeanSolverOptions(options.max_iterations, options.linear_solver, &solver_options);
  ceres::Solver::Summary ceres_summary;
  ceres::Solve(solver_options, &problem, &ceres_summary);

  out.position_m = Vec3(p[0], p[1], p[2]);
  out.clock_offset_s = t_ref + p[3] / c;
  out.final_cost = ceres_summary.final_cost;
  out.iterations = ceres_summary.num_successful_steps + ceres_summary.num_unsuccessful_steps;
  out.status = SolveStatus::kOk;
  if (ceres_summary.termination_type == ceres::NO_CONVERGENCE && options.loss == RobustLoss::kHuber &&
      out.position_m.allFinite() && std::isfinite(p[3])) {
    // Huber with several arrivals beyond its scale converges only linearly in Ceres: polish (see internal).
    const std::vector<double> wv(n, 1.0);
    auto eval = [&](const Eigen::Vector4d& q, Eigen::VectorXd* e,
                    Eigen::Matrix<double, Eigen::Dynamic, 4>* j) {
      for (int i = 0; i < n; ++i) {
        const Vec3 d = q.head<3>() - anchors_m[i];
        const double r = std::sqrt(d.squaredNorm() + kTinyDistance2);
        (*e)[i] = r + q[3] - rho[i];
        j->row(i) << (d / r).transpose(), 1.0;
      }
    };
    Eigen::Vector4d polished(p[0], p[1], p[2], p[3]);
    int extra = 0;
    if (internal::HuberNewtonPolish<4>(eval, wv, options.loss_scale_m, options.max_iterations, &polished,
                                       &extra) &&
        (!options.use_bounds || internal::OutsideDistance(options.bounds, polished.head<3>()) == 0.0)) {
      for (int k = 0; k < 4; ++k) p[k] = polished[k];
      out.position_m = polished.head<3>();
      out.clock_offset_s = t_ref + p[3] / c;
      out.iterations += extra;
      out.final_cost = 0.5 * internal::HuberCost<4>(eval, wv, options.loss_scale_m, polished);
      ceres_summary.termination_type = ceres::CONVERGENCE;
    }
  }
  if (ceres_summary.termination_type != ceres::CONVERGENCE || !out.position_m.allFinite() ||
      !std::isfinite(p[3])) {
    out.status = SolveStatus::kNoConvergence;
    out.message = std::string("ceres: ") + ceres::TerminationTypeToString(ceres_summary.termination_type) +
                  ": " + ceres_summary.message;
  }
  const Vec3 normal = geo.normal();
  if (coplanar) {
    const double side = normal.dot(out.position_m - geo.centroid);
    out.mirror_position_m = out.position_m - 2.0 * side * normal;
  }

  // --- Jacobian [u_i^T, 1] at the solution: conditioning, DOPs, covariance. ---
  Eigen::MatrixX4d jac(n, 4);
  Eigen::VectorXd w_eff(n);
  double weighted_sq = 0.0;
  for (int i = 0; i < n; ++i) {
    const Vec3 d = out.position_m - anchors_m[i];
    const double r = std::sqrt(d.squaredNorm() + kTinyDistance2);
    const double e = r + p[3] - rho[i];
    jac.row(i) << (d / r).transpose(), 1.0;
    w_eff[i] = robust ? losses[i].Derivative(e * e) : 1.0;
    weighted_sq += w_eff[i] * e * e;
  }
  const Eigen::VectorXd jsv = internal::Svd(jac, false, false).singular_values;
  Eigen::Vector4d js = Eigen::Vector4d::Zero();  // fewer than 4 rows: the missing ones are 0
  js.head(std::min<Eigen::Index>(4, jsv.size())) = jsv.head(std::min<Eigen::Index>(4, jsv.size()));
  out.rcond = js[0] > 0 ? js[3] / js[0] : 0.0;
  if (singular_start || !(out.rcond >= options.singular_rcond)) {
    {  // the cause of a failure to converge too: report it first
      out.status = SolveStatus::kSingular;
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.3g", out.rcond);
      out.message = std::string("the Jacobian [u_i, 1] is singular (rcond ") + buf +
                    "): a position direction and the clock offset are confounded (coplanar anchors with the "
                    "source on their axis or far away, or a solution that ran off to the far field)";
    }
  }
  const Eigen::Matrix4d info_plain = jac.transpose() * jac;
  if (out.status == SolveStatus::kOk) {
    const Eigen::Matrix4d qdop = info_plain.inverse();
    out.pdop = std::sqrt(qdop(0, 0) + qdop(1, 1) + qdop(2, 2));
    out.hdop = std::sqrt(qdop(0, 0) + qdop(1, 1));
    out.vdop = std::sqrt(qdop(2, 2));
    out.tdop = std::sqrt(qdop(3, 3));
  } else {
    out.pdop = out.hdop = out.vdop = out.tdop = std::numeric_limits<double>::infinity();
  }
  if (options.compute_covariance && out.status == SolveStatus::kOk) {
    const Eigen::Matrix4d info = jac.transpose() * w_eff.asDiagonal() * jac;
    double s2 = 1.0;  // m^2 of range
    if (options.arrival_sigma_s > 0)
      s2 = (c * options.arrival_sigma_s) * (c * options.arrival_sigma_s);
    else if (n > 4)
      s2 = weighted_sq / (n - 4);
    Eigen::Matrix4d cov_m = s2 * info.inverse();  // (x, b) in metres
    // b = c (t0 - t_ref): scale the clock row and column by 1 / c.
    Eigen::Vector4d scale(1.0, 1.0, 1.0, 1.0 / c);
    out.covariance_full = scale.asDiagonal() * cov_m * scale.asDiagonal();
    out.covariance_m2 = out.covariance_full.topLeftCorner<3, 3>();
    out.clock_offset_sigma_s = std::sqrt(out.covariance_full(3, 3));
    const Vec3 hdir = coplanar ? normal : Vec3::UnitZ();
    const double var_h = hdir.dot(cov_m.topLeftCorner<3, 3>() * hdir);
    const double cov_hb = hdir.dot(cov_m.topRightCorner<3, 1>());
    out.height_clock_correlation = cov_hb / std::sqrt(var_h * cov_m(3, 3));
  }
  return out;
}

}  // namespace upsim::positioning
