// Statistics: the summary figures of a set of errors, as the record's /summary
// table and `upsim inspect` report them.
//
// The concept: a sample of errors (metres; scalar range errors, or 3-D position
// error vectors) goes in, ErrorStatistics comes out. A non-finite error (NaN,
// +-inf) is a failed estimate: it is counted in n_failed and excluded from
// every other figure. The caller turns a failure status into NaN.
//
// Definitions, for the n finite errors e_i (scalars) or vectors d_i (3-D):
// - bias      scalar: mean(e).          3-D: |mean(d)| (norm of the mean error vector).
// - std       scalar: sample standard deviation, divisor n - 1 (NaN when n < 2).
//             3-D: sqrt(sum over x, y, z of the sample variances), divisor n - 1,
//             so that rmse^2 ~= bias^2 + std^2 in both cases.
// - rmse      sqrt(mean(a_i^2)) where a_i = |e_i| (scalars) or |d_i| (3-D).
// - mean_abs  mean(a_i).
// - median, p90, max of a_i. Percentiles use linear interpolation between
//   order statistics, NumPy's default ("linear", type 7 of Hyndman and Fan):
//   sorted a_(0) <= ... <= a_(n-1), h = (n - 1) q, value = a_(floor h) +
//   (h - floor h) (a_(floor h + 1) - a_(floor h)).
// - sem       standard error of the mean: std / sqrt(n) (as Pullano reports mean +- SEM).
// - fraction_beyond[j]: the fraction of the n finite errors with a_i > threshold_m[j]
//   (strictly), as Saad reports the share of errors beyond lambda/2 and 0.5 mm.
// Every figure is NaN when n == 0 (fractions too).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace upsim::engine {

struct ErrorStatistics {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  std::int64_t n = 0;         // finite errors used
  std::int64_t n_failed = 0;  // non-finite errors (failed estimates), excluded
  double bias_m = kNaN;
  double std_m = kNaN;
  double rmse_m = kNaN;
  double mean_abs_m = kNaN;
  double median_m = kNaN;
  double p90_m = kNaN;
  double max_m = kNaN;
  double sem_m = kNaN;
  std::vector<double> fraction_beyond;  // one per threshold, in [0, 1]
};

// Linear-interpolation percentile (NumPy's default) of `values`, q in [0, 1].
// NaN for an empty input or q outside [0, 1]. Sorts a copy.
double Percentile(std::vector<double> values, double q);
// The same on values already sorted ascending (no copy).
double PercentileOfSorted(const std::vector<double>& sorted, double q);

// Statistics of scalar signed errors (e.g. estimated minus true distance).
ErrorStatistics SummarizeScalarErrors(const std::vector<double>& errors_m,
                                      const std::vector<double>& thresholds_m);

// Statistics of 3-D error vectors, flat row-major [n, 3] (x, y, z of error i at
// 3 i .. 3 i + 2). A vector with any non-finite component is a failure.
// errors_xyz_m.size() must be a multiple of 3 (UpsimError otherwise).
ErrorStatistics SummarizeVectorErrors(const std::vector<double>& errors_xyz_m,
                                      const std::vector<double>& thresholds_m);

}  // namespace upsim::engine
