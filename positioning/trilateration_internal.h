// Internal helpers shared by trilateration.cpp and multilateration.cpp (not a public API).
//
// Anchor layout from the singular values s1 >= s2 >= s3 of the centred anchor matrix (rows a_i - mean):
// s2 <= tol s1 -> collinear (or a single point), s3 <= tol s1 -> coplanar, else general. The basis has
// the right singular vectors as columns: u1, u2 span the best-fit plane, n = u3 its normal, oriented so
// that its largest-magnitude component is positive (the mirror side convention of trilateration.h).
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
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

// The checks shared by TrilaterationOptions::IsValid and MultilaterationOptions::IsValid.
bool ValidateCommon(RobustLoss loss, double loss_scale_m, int max_iterations, bool use_bounds, const Box& bounds,
                    MirrorChoice mirror, double bounds_tolerance_m, TrilaterationLinearSolver solver,
                    double coplanar_tolerance, std::string* error);

// Fills Ceres solver options for a tiny dense problem: no logging, one thread, LM.
void LeanSolverOptions(int max_iterations, TrilaterationLinearSolver solver, ceres::Solver::Options* o);

}  // namespace upsim::positioning::internal
