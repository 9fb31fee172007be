// Internal (no stability promise): the singular value decomposition the positioning solvers use,
// behind a non-template function so that Eigen's JacobiSVD is instantiated once for the module
// (each instantiation costs about ten seconds of compile time).
#pragma once

#include <Eigen/Core>

namespace upsim::positioning::internal {

struct SvdResult {
  Eigen::VectorXd singular_values;  // min(rows, cols) values, descending
  Eigen::MatrixXd u;                // thin U (rows x min(rows, cols)) when asked for, else empty
  Eigen::MatrixXd v;                // full V (cols x cols) when asked for, else empty
};

// JacobiSVD of a (two-sided Jacobi with column-pivoting QR preconditioning, Eigen's default).
SvdResult Svd(const Eigen::MatrixXd& a, bool thin_u, bool full_v);

// The minimum-norm least-squares solution of a x = b from Svd(a, true, true): V_r S_r^-1 U_r^T b
// over the singular values above threshold x the largest (JacobiSVD::solve after setThreshold).
Eigen::VectorXd SvdSolve(const SvdResult& svd, const Eigen::VectorXd& b, double threshold);

}  // namespace upsim::positioning::internal
