#include "positioning/trilateration_internal.h"

#include "positioning/svd_internal.h"

#include <algorithm>
#include <cmath>

namespace upsim::positioning::internal {

AnchorGeometry AnalyzeAnchors(const std::vector<Vec3>& anchors_m, double tolerance) {
  AnchorGeometry g;
  const int n = static_cast<int>(anchors_m.size());
  if (n == 0) return g;
  for (const Vec3& a : anchors_m) g.centroid += a;
  g.centroid /= n;
  Eigen::Matrix<double, Eigen::Dynamic, 3> m(n, 3);
  for (int i = 0; i < n; ++i) m.row(i) = (anchors_m[i] - g.centroid).transpose();
  // The 3 x 3 scatter matrix has the same right singular vectors; its eigenvalues are s^2.
  const SvdResult svd = Svd(m, /*thin_u=*/false, /*full_v=*/true);
  g.singular_values = svd.singular_values.head<3>();
  g.basis = svd.v;
  const Vec3& s = g.singular_values;
  if (!(s[0] > 0)) {
    g.layout = AnchorLayout::kPoint;
  } else if (s[1] <= tolerance * s[0]) {
    g.layout = AnchorLayout::kCollinear;
  } else if (s[2] <= tolerance * s[0]) {
    g.layout = AnchorLayout::kCoplanar;
  } else {
    g.layout = AnchorLayout::kGeneral;
  }
  Vec3 normal = g.basis.col(2);
  int k = 0;
  normal.cwiseAbs().maxCoeff(&k);
  if (normal[k] < 0) normal = -normal;
  // Keep the basis right-handed with n as its third column.
  Vec3 u1 = g.basis.col(0);
  g.basis.col(2) = normal;
  g.basis.col(1) = normal.cross(u1);
  return g;
}

double OutsideDistance(const Box& box, const Vec3& p) {
  double d2 = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double lo = std::min(0.0, box.size_m[a]), hi = std::max(0.0, box.size_m[a]);
    const double e = p[a] < lo ? lo - p[a] : (p[a] > hi ? p[a] - hi : 0.0);
    d2 += e * e;
  }
  return std::sqrt(d2);
}

bool HasVolume(const Box& box) {
  return box.size_m.allFinite() && box.size_m.x() > 0 && box.size_m.y() > 0 && box.size_m.z() > 0;
}

Vec3 ClampInto(const Box& box, const Vec3& p, double margin) {
  Vec3 q = p;
  for (int a = 0; a < 3; ++a) {
    const double m = std::min(margin, 0.25 * box.size_m[a]);
    q[a] = std::clamp(p[a], m, box.size_m[a] - m);
  }
  return q;
}

MirrorDecision ChooseMirror(const Vec3& p_pos, const Vec3& p_neg, MirrorChoice choice, const Box& bounds,
                            double inside_tol_m) {
  MirrorDecision d;
  switch (choice) {
    case MirrorChoice::kPositiveSide:
      d.positive = true;
      d.note = "coplanar anchors: kept the solution on the positive side of the anchor plane (as asked)";
      return d;
    case MirrorChoice::kNegativeSide:
      d.positive = false;
      d.note = "coplanar anchors: kept the solution on the negative side of the anchor plane (as asked)";
      return d;
    case MirrorChoice::kInsideBounds:
      break;
  }
  if (!HasVolume(bounds)) {
    d.positive = true;
    d.fallback = true;
    d.note = "coplanar anchors: no bounds given for inside_bounds; fell back to the positive side";
    return d;
  }
  const double out_pos = OutsideDistance(bounds, p_pos), out_neg = OutsideDistance(bounds, p_neg);
  const bool in_pos = out_pos <= inside_tol_m, in_neg = out_neg <= inside_tol_m;
  if (in_pos && !in_neg) {
    d.positive = true;
    d.note = "coplanar anchors: kept the positive-side solution, the only one inside the bounds";
  } else if (in_neg && !in_pos) {
    d.positive = false;
    d.note = "coplanar anchors: kept the negative-side solution, the only one inside the bounds";
  } else if (in_pos && in_neg) {
    d.positive = true;
    d.fallback = true;
    d.note = "coplanar anchors: both mirror solutions lie inside the bounds; fell back to the positive side";
  } else {
    d.positive = out_pos <= out_neg;
    d.fallback = true;
    d.note = std::string("coplanar anchors: neither mirror solution lies inside the bounds; kept the ") +
             (d.positive ? "positive" : "negative") + "-side one, nearer to the room";
  }
  return d;
}

void WeightedLoss::Evaluate(double s, double rho[3]) const {
  switch (kind_) {
    case RobustLoss::kNone:
      rho[0] = s;
      rho[1] = 1.0;
      rho[2] = 0.0;
      break;
    case RobustLoss::kHuber:  // as ceres::HuberLoss
      if (s > a2_) {
        const double r = std::sqrt(s);
        rho[0] = 2.0 * a_ * r - a2_;
        rho[1] = std::max(std::numeric_limits<double>::min(), a_ / r);
        rho[2] = -rho[1] / (2.0 * s);
      } else {
        rho[0] = s;
        rho[1] = 1.0;
        rho[2] = 0.0;
      }
      break;
    case RobustLoss::kCauchy: {  // as ceres::CauchyLoss
      const double sum = 1.0 + s / a2_;
      const double inv = 1.0 / sum;
      rho[0] = a2_ * std::log(sum);
      rho[1] = std::max(std::numeric_limits<double>::min(), inv);
      rho[2] = -inv * inv / a2_;
      break;
    }
  }
  rho[0] *= w_;
  rho[1] *= w_;
  rho[2] *= w_;
}

void LeanSolverOptions(int max_iterations, TrilaterationLinearSolver solver, ceres::Solver::Options* o) {
  o->minimizer_type = ceres::TRUST_REGION;
  o->trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  o->linear_solver_type =
      solver == TrilaterationLinearSolver::kDenseQr ? ceres::DENSE_QR : ceres::DENSE_NORMAL_CHOLESKY;
  o->max_num_iterations = max_iterations;
  o->num_threads = 1;
  o->logging_type = ceres::SILENT;
  o->minimizer_progress_to_stdout = false;
  o->function_tolerance = 1e-14;
  o->gradient_tolerance = 1e-12;
  o->parameter_tolerance = 1e-10;
}

}  // namespace upsim::positioning::internal
