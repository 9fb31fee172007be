// Multilateration (TDOA): a position from arrival times when the emission time is unknown.
//
// The receivers (anchors) share one clock; the transmitter is not synchronised with it. Model:
//   arrival_time_i = clock_offset_s + |x - a_i| / c + e_i,
// with clock_offset_s the emission instant read on the receivers' clock (unknown), c the speed of sound
// (given) and e_i independent timing errors. The unknowns are x (3) and clock_offset_s (1): at least 4
// anchors, not all on one line. Multilaterate()
//   1. checks the input and the anchor geometry (as trilateration.h: kTooFewAnchors, kDegenerateGeometry,
//      kInvalidInput);
//   2. finds a closed-form start: with b = c * clock_offset_s and rho_i = c * arrival_time_i, the equations
//      |x - a_i|^2 = (rho_i - b)^2 minus their mean are linear in (x, b). With 5 or more anchors in general
//      position they fix (x, b); with 4 anchors, or coplanar anchors (where the height above the plane does
//      not enter the differenced equations), a one-parameter family remains, and the undifferenced mean
//      equation, quadratic along that family, picks its (up to) two roots (Bancroft-like). Roots that put
//      the emission after an arrival are dropped. For coplanar anchors the two roots are the mirror pair
//      +-h and MirrorChoice decides, as in trilateration.h; for 4 anchors in general position a second,
//      non-mirror root may exist and is chosen inside the bounds when possible, else nearer the anchors;
//   3. refines (x, b) with Ceres (automatic derivatives) on 1/2 sum_i rho(e_i^2), e_i = |x - a_i| + b -
//      rho_i in metres (robust loss and its scale in metres as in trilateration.h, with the same
//      leave-one-out starts and Huber polish). With 4 unknowns, an outlier needs redundancy to be seen:
//      with 6 anchors an outlier on a high-leverage anchor barely shows in the residuals and a robust loss
//      often cannot beat plain least squares; with 8 it usually can (see the tests);
//   4. reports covariance, DOPs and a status. The Jacobian row of anchor i is [u_i^T, 1] (u_i the unit
//      vector from the anchor to x, the clock column in metres). When u_i . n is (nearly) the same for
//      every anchor - coplanar anchors with the source far away, or anchors on a circle with the source on
//      its axis - the height along n and the clock offset are confounded: the reciprocal condition number
//      of this Jacobian (rcond) falls below options.singular_rcond and the status is kSingular (the
//      position is still reported, but its height is not determined by the data).
// Nothing here throws on data. The function is thread-safe (no state).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "engine/core/geometry.h"
#include "positioning/trilateration.h"

namespace upsim::positioning {

struct MultilaterationOptions {
  RobustLoss loss = RobustLoss::kNone;
  // Scale of the robust loss, in metres of range (c times the timing residual).
  double loss_scale_m = 0.01;
  int max_iterations = 50;
  // Constrain the position to `bounds` (the room); the start is clamped into it.
  bool use_bounds = false;
  Box bounds;
  MirrorChoice mirror = MirrorChoice::kInsideBounds;
  double bounds_tolerance_m = 0.01;  // as in TrilaterationOptions
  bool compute_covariance = true;
  // Standard deviation of each arrival time, to scale the covariance; 0 = from the residuals when n > 4,
  // otherwise unit in metres of range (covariance per m^2 of range variance).
  double arrival_sigma_s = 0.0;
  // Reciprocal condition number of the Jacobian [u_i^T, 1] below which the geometry is kSingular.
  double singular_rcond = 1e-6;
  TrilaterationLinearSolver linear_solver = TrilaterationLinearSolver::kDenseQr;
  double coplanar_tolerance = 1e-9;

  bool IsValid(std::string* error) const;
};

struct MultilaterationSummary {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  Vec3 position_m = Vec3::Constant(kNaN);
  // Emission instant on the receivers' clock, s.
  double clock_offset_s = kNaN;
  // Covariance of (x, y, z, clock_offset_s): m^2, m s, s^2. NaN when not computed or singular.
  Eigen::Matrix4d covariance_full = Eigen::Matrix4d::Constant(kNaN);
  // The position block of covariance_full, m^2.
  Eigen::Matrix3d covariance_m2 = Eigen::Matrix3d::Constant(kNaN);
  // Standard deviation of clock_offset_s from the covariance, s.
  double clock_offset_sigma_s = kNaN;
  // Correlation between the position along the height direction (the anchor-plane normal when the anchors
  // are coplanar, else +z) and the clock offset: near +-1 when the two are confounded.
  double height_clock_correlation = kNaN;
  // DOPs of the position part of (J^T J)^-1 and the clock part (TDOP, metres of range per metre).
  double pdop = kNaN, hdop = kNaN, vdop = kNaN, tdop = kNaN;
  // Reciprocal condition number (smallest / largest singular value) of the Jacobian at the solution.
  double rcond = kNaN;
  double final_cost = kNaN;
  int iterations = 0;
  SolveStatus status = SolveStatus::kInvalidInput;
  // True when two solutions fit the data equally (coplanar mirror pair, or the 4-anchor second root).
  bool mirror_ambiguous = false;
  bool mirror_fallback = false;
  std::string mirror_note;
  Vec3 mirror_position_m = Vec3::Constant(kNaN);
  std::string message;
};

// Solves for the position and the emission instant from arrival times on a common receiver clock.
MultilaterationSummary Multilaterate(const std::vector<Vec3>& anchors_m,
                                     const std::vector<double>& arrival_times_s, double speed_of_sound_m_s,
                                     const MultilaterationOptions& options);

}  // namespace upsim::positioning
