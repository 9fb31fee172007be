#include "positioning/svd_internal.h"

#include <Eigen/SVD>
#include <algorithm>
#include <limits>

namespace upsim::positioning::internal {

SvdResult Svd(const Eigen::MatrixXd& a, bool thin_u, bool full_v) {
  unsigned flags = 0;
  if (thin_u) flags |= Eigen::ComputeThinU;
  if (full_v) flags |= Eigen::ComputeFullV;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, flags);
  SvdResult r;
  r.singular_values = svd.singularValues();
  if (thin_u) r.u = svd.matrixU();
  if (full_v) r.v = svd.matrixV();
  return r;
}

Eigen::VectorXd SvdSolve(const SvdResult& svd, const Eigen::VectorXd& b, double threshold) {
  const Eigen::Index k = svd.singular_values.size();
  const double floor = std::max(k > 0 ? svd.singular_values[0] * threshold : 0.0,
                                std::numeric_limits<double>::min());
  Eigen::Index rank = 0;
  while (rank < k && svd.singular_values[rank] > floor) ++rank;
  const Eigen::VectorXd t = svd.u.leftCols(rank).transpose() * b;
  return svd.v.leftCols(rank) * t.cwiseQuotient(svd.singular_values.head(rank));
}

}  // namespace upsim::positioning::internal
