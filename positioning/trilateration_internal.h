// Internal helpers shared by trilateration.cpp and multilateration.cpp (not a public API).
//
// Anchor layout from the singular values s1 >= s2 >= s3 of the centred anchor matrix (rows a_i - mean):
// s2 <= tol s1 -> collinear (or a single point), s3 <= tol s1 -> coplanar, else general. The basis has
// the right singular vectors as columns: u1, u2 span the best-fit plane, n = u3 its normal, oriented so
// that its largest-magnitude component is positive (the mirror side convention of trilateration.h).
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "engine/core/geometry.h"
#include "positioning/trilateration.h"

namespace upsim::positioning::internal {

enum class AnchorLayout { kPoint, kCollinear, kCoplanar, kGeneral };

struct AnchorGeometry {
  AnchorLayout layout = AnchorLayout::kPoint;
  Vec3 centroid = Vec3::Zero();
  Eigen::Matrix3d basis = Eigen::Matrix3d::Identity();  // columns u1, u2, n
  Vec3 singular_values = Vec3::Zero();
  Vec3 normal() const { return basis.col(2); }
};

AnchorGeometry AnalyzeAnchors(const std::vector<Vec3>& anchors_m, double tolerance);

// Euclidean distance from p to the box [0, size] (0 inside or on it).
double OutsideDistance(const Box& box, const Vec3& p);
bool HasVolume(const Box& box);
// p clamped into the box, at least `margin` from each wall when the box is large enough.
Vec3 ClampInto(const Box& box, const Vec3& p, double margin);

struct MirrorDecision {
  bool positive = true;   // keep the positive-side solution
  bool fallback = false;  // the rule could not decide by its own criterion
  std::string note;
};
// Chooses between the positive-side solution p_pos and the negative-side one p_neg. `inside_tol_m` is the
// distance outside the box still counted as inside (range noise may push a solution a little out).
MirrorDecision ChooseMirror(const Vec3& p_pos, const Vec3& p_neg, MirrorChoice choice, const Box& bounds,
                            double inside_tol_m);

// w * rho(s) with rho identity, Huber or Cauchy of scale a (metres): a Ceres loss that needs no allocation.
class WeightedLoss final : public ceres::LossFunction {
 public:
  WeightedLoss(RobustLoss kind, double scale_m, double weight)
      : kind_(kind), a2_(scale_m * scale_m), a_(scale_m), w_(weight) {}
  void Evaluate(double s, double rho[3]) const override;
  // rho'(s) without the weight, for the reweighted covariance.
  double Derivative(double s) const {
    double r[3];
    Evaluate(s, r);
    return r[1] / w_;
  }

 private:
  RobustLoss kind_;
  double a2_, a_, w_;
};

// Newton polish for a Huber cost 1/2 sum_i w_i rho(e_i^2) when Ceres stopped at its iteration limit.
// Ceres' step for a residual in Huber's linear zone (rho'' < 0) is the reweighted Gauss-Newton step, which
// over-estimates the curvature of that residual (zero along e): with several residuals beyond the scale the
// iteration converges only linearly. For a fixed partition into quadratic (|e| <= a) and linear zones the
// cost is smooth; the step here uses J^T W J of the quadratic zone with the exact gradient (both zones),
// a backtracking line search on the true cost, and stops when the step is below 1e-12 (1 + |p|).
// `eval(p, e, J)` fills the residuals e (n) and their Jacobian J (n x N) at p. Returns true on convergence
// and leaves p at the polished point; false leaves p unchanged.
// sum_i w_i rho(e_i^2) for Huber of scale a (twice the Ceres cost).
template <int N, typename Eval>
double HuberCost(const Eval& eval, const std::vector<double>& weights, double scale_m,
                 const Eigen::Matrix<double, N, 1>& x) {
  const int n = static_cast<int>(weights.size());
  Eigen::VectorXd e(n);
  Eigen::Matrix<double, Eigen::Dynamic, N> j(n, N);
  eval(x, &e, &j);
  double c = 0.0;
  for (int i = 0; i < n; ++i) {
    const double a = std::abs(e[i]);
    c += weights[i] * (a <= scale_m ? a * a : 2.0 * scale_m * a - scale_m * scale_m);
  }
  return c;
}

template <int N, typename Eval>
bool HuberNewtonPolish(const Eval& eval, const std::vector<double>& weights, double scale_m,
                       int max_iterations, Eigen::Matrix<double, N, 1>* p, int* iterations) {
  using VecN = Eigen::Matrix<double, N, 1>;
  using MatN = Eigen::Matrix<double, N, N>;
  const int n = static_cast<int>(weights.size());
  Eigen::VectorXd e(n);
  Eigen::Matrix<double, Eigen::Dynamic, N> jac(n, N);
  auto cost = [&](const VecN& x) { return HuberCost<N>(eval, weights, scale_m, x); };
  VecN x = *p;
  double c0 = cost(x);
  for (int it = 0; it < max_iterations; ++it) {
    eval(x, &e, &jac);
    MatN h = MatN::Zero();
    VecN g = VecN::Zero();
    for (int i = 0; i < n; ++i) {
      const auto ji = jac.row(i).transpose();
      if (std::abs(e[i]) <= scale_m) {
        h.noalias() += weights[i] * ji * ji.transpose();
        g.noalias() += weights[i] * e[i] * ji;
      } else {
        g.noalias() += weights[i] * scale_m * (e[i] > 0 ? 1.0 : -1.0) * ji;
      }
    }
    Eigen::LDLT<MatN> ldlt(h);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive() ||
        ldlt.vectorD().minCoeff() <= 1e-12 * ldlt.vectorD().maxCoeff())
      return false;  // fewer residuals in the quadratic zone than unknowns
    const VecN dx = -ldlt.solve(g);
    double t = 1.0;
    VecN trial = x + dx;
    double c1 = cost(trial);
    for (int k = 0; k < 30 && !(c1 <= c0); ++k) {
      t *= 0.5;
      trial = x + t * dx;
      c1 = cost(trial);
    }
    if (!(c1 <= c0)) return false;
    x = trial;
    c0 = c1;
    if (iterations) ++*iterations;
    if ((t * dx).norm() <= 1e-12 * (1.0 + x.norm())) {
      *p = x;
      return true;
    }
  }
  return false;
}

// The checks shared by TrilaterationOptions::IsValid and MultilaterationOptions::IsValid.
bool ValidateCommon(RobustLoss loss, double loss_scale_m, int max_iterations, bool use_bounds,
                    const Box& bounds, MirrorChoice mirror, double bounds_tolerance_m,
                    TrilaterationLinearSolver solver, double coplanar_tolerance, std::string* error);

// Fills Ceres solver options for a tiny dense problem: no logging, one thread, LM.
void LeanSolverOptions(int max_iterations, TrilaterationLinearSolver solver, ceres::Solver::Options* o);

}  // namespace upsim::positioning::internal
