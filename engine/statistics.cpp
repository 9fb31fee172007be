#include "engine/statistics.h"

#include <algorithm>
#include <cmath>

#include "engine/core/errors.h"

namespace upsim::engine {
namespace {

// Fills n, median, p90, max, mean_abs, rmse and fraction_beyond from the
// magnitudes a_i (all finite).
void FillMagnitudeFigures(std::vector<double> magnitudes, const std::vector<double>& thresholds_m,
                          ErrorStatistics* s) {
  s->n = static_cast<std::int64_t>(magnitudes.size());
  s->fraction_beyond.assign(thresholds_m.size(), ErrorStatistics::kNaN);
  if (magnitudes.empty()) return;
  std::sort(magnitudes.begin(), magnitudes.end());
  const double n = static_cast<double>(magnitudes.size());
  double sum = 0, sum_squares = 0;
  for (double a : magnitudes) {
    sum += a;
    sum_squares += a * a;
  }
  s->mean_abs_m = sum / n;
  s->rmse_m = std::sqrt(sum_squares / n);
  s->median_m = PercentileOfSorted(magnitudes, 0.5);
  s->p90_m = PercentileOfSorted(magnitudes, 0.9);
  s->max_m = magnitudes.back();
  for (std::size_t j = 0; j < thresholds_m.size(); ++j) {
    // First magnitude strictly greater than the threshold.
    const auto first = std::upper_bound(magnitudes.begin(), magnitudes.end(), thresholds_m[j]);
    s->fraction_beyond[j] = static_cast<double>(magnitudes.end() - first) / n;
  }
}

// Mean and sample variance (n - 1) by a two-pass sum.
void MeanAndVariance(const std::vector<double>& x, double* mean, double* variance) {
  const double n = static_cast<double>(x.size());
  double sum = 0;
  for (double v : x) sum += v;
  *mean = x.empty() ? ErrorStatistics::kNaN : sum / n;
  if (x.size() < 2) {
    *variance = ErrorStatistics::kNaN;
    return;
  }
  double squares = 0, compensation = 0;
  for (double v : x) {
    squares += (v - *mean) * (v - *mean);
    compensation += v - *mean;
  }
  *variance = (squares - compensation * compensation / n) / (n - 1);
}

}  // namespace

double PercentileOfSorted(const std::vector<double>& sorted, double q) {
  if (sorted.empty() || !(q >= 0.0 && q <= 1.0)) return ErrorStatistics::kNaN;
  const double h = (static_cast<double>(sorted.size()) - 1.0) * q;
  const std::size_t lo = static_cast<std::size_t>(std::floor(h));
  if (lo + 1 >= sorted.size()) return sorted.back();
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[lo + 1] - sorted[lo]);
}

double Percentile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  return PercentileOfSorted(values, q);
}

ErrorStatistics SummarizeScalarErrors(const std::vector<double>& errors_m,
                                      const std::vector<double>& thresholds_m) {
  ErrorStatistics s;
  std::vector<double> finite;
  finite.reserve(errors_m.size());
  for (double e : errors_m) {
    if (std::isfinite(e)) {
      finite.push_back(e);
    } else {
      ++s.n_failed;
    }
  }
  double mean = 0, variance = 0;
  MeanAndVariance(finite, &mean, &variance);
  std::vector<double> magnitudes(finite.size());
  for (std::size_t i = 0; i < finite.size(); ++i) magnitudes[i] = std::abs(finite[i]);
  FillMagnitudeFigures(std::move(magnitudes), thresholds_m, &s);
  if (s.n > 0) s.bias_m = mean;
  if (s.n > 1) {
    s.std_m = std::sqrt(variance);
    s.sem_m = s.std_m / std::sqrt(static_cast<double>(s.n));
  }
  return s;
}

ErrorStatistics SummarizeVectorErrors(const std::vector<double>& errors_xyz_m,
                                      const std::vector<double>& thresholds_m) {
  if (errors_xyz_m.size() % 3 != 0)
    throw UpsimError("SummarizeVectorErrors: " + std::to_string(errors_xyz_m.size()) +
                     " values are not a whole number of 3-D vectors");
  ErrorStatistics s;
  std::vector<double> component[3], magnitudes;
  for (std::size_t i = 0; i + 2 < errors_xyz_m.size(); i += 3) {
    const double x = errors_xyz_m[i], y = errors_xyz_m[i + 1], z = errors_xyz_m[i + 2];
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
      ++s.n_failed;
      continue;
    }
    component[0].push_back(x);
    component[1].push_back(y);
    component[2].push_back(z);
    magnitudes.push_back(std::sqrt(x * x + y * y + z * z));
  }
  double mean[3], variance[3];
  for (int c = 0; c < 3; ++c) MeanAndVariance(component[c], &mean[c], &variance[c]);
  FillMagnitudeFigures(std::move(magnitudes), thresholds_m, &s);
  if (s.n > 0) s.bias_m = std::sqrt(mean[0] * mean[0] + mean[1] * mean[1] + mean[2] * mean[2]);
  if (s.n > 1) {
    s.std_m = std::sqrt(variance[0] + variance[1] + variance[2]);
    s.sem_m = s.std_m / std::sqrt(static_cast<double>(s.n));
  }
  return s;
}

}  // namespace upsim::engine
