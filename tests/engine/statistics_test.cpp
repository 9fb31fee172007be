// Statistics against hand computations (no NumPy at test time; the NumPy values
// quoted in comments were worked out by hand from its documented definition).
#include "engine/statistics.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "engine/core/errors.h"

using upsim::engine::ErrorStatistics;
using upsim::engine::Percentile;
using upsim::engine::PercentileOfSorted;
using upsim::engine::SummarizeScalarErrors;
using upsim::engine::SummarizeVectorErrors;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

TEST_CASE("Percentile is linear interpolation between order statistics (NumPy's default)", "[statistics]") {
  const std::vector<double> ten = {10, 9, 8, 7, 6, 5, 4, 3, 2, 1};
  // h = (n - 1) q = 8.1: 9 + 0.1 (10 - 9).
  CHECK(Percentile(ten, 0.9) == Approx(9.1).epsilon(1e-14));
  // h = 4.5: halfway between 5 and 6.
  CHECK(Percentile(ten, 0.5) == Approx(5.5).epsilon(1e-14));
  CHECK(Percentile(ten, 0.0) == 1.0);
  CHECK(Percentile(ten, 1.0) == 10.0);
  // h = 0.25 * 3 = 0.75 on {1, 2, 4, 8}: 1 + 0.75 (2 - 1).
  CHECK(PercentileOfSorted({1, 2, 4, 8}, 0.25) == Approx(1.75).epsilon(1e-14));
  CHECK(Percentile({42.0}, 0.9) == 42.0);
  CHECK(std::isnan(Percentile({}, 0.5)));
  CHECK(std::isnan(Percentile({1, 2}, 1.5)));
  CHECK(std::isnan(Percentile({1, 2}, -0.1)));
}

TEST_CASE("Scalar error statistics match a hand computation", "[statistics]") {
  // Errors in mm: 1, -2, 3, 4 and two failures (NaN, inf).
  const double mm = 1e-3;
  const std::vector<double> e = {1 * mm, -2 * mm, kNaN, 3 * mm, 4 * mm, kInf};
  const ErrorStatistics s = SummarizeScalarErrors(e, {2.5 * mm, 0.5 * mm, 4 * mm});
  CHECK(s.n == 4);
  CHECK(s.n_failed == 2);
  CHECK(s.bias_m == Approx(1.5 * mm).epsilon(1e-12));             // 6 / 4
  CHECK(s.std_m == Approx(std::sqrt(7.0) * mm).epsilon(1e-12));   // squared deviations 21, / (n - 1)
  CHECK(s.rmse_m == Approx(std::sqrt(7.5) * mm).epsilon(1e-12));  // (1 + 4 + 9 + 16) / 4
  CHECK(s.mean_abs_m == Approx(2.5 * mm).epsilon(1e-12));
  CHECK(s.median_m == Approx(2.5 * mm).epsilon(1e-12));  // |e| = 1, 2, 3, 4: h = 1.5
  CHECK(s.p90_m == Approx(3.7 * mm).epsilon(1e-12));     // h = 2.7: 3 + 0.7
  CHECK(s.max_m == Approx(4 * mm).epsilon(1e-12));
  CHECK(s.sem_m == Approx(std::sqrt(7.0) / 2 * mm).epsilon(1e-12));
  REQUIRE(s.fraction_beyond.size() == 3);
  CHECK(s.fraction_beyond[0] == 0.5);  // 3 and 4 exceed 2.5
  CHECK(s.fraction_beyond[1] == 1.0);
  CHECK(s.fraction_beyond[2] == 0.0);  // strictly beyond: 4 is not beyond 4
}

TEST_CASE("Vector error statistics match a hand computation", "[statistics]") {
  // (1, 0, 0), (0, 2, 0), (0, 0, -2) and one failure.
  const std::vector<double> d = {1, 0, 0, 0, 2, 0, kNaN, 0, 0, 0, 0, -2};
  const ErrorStatistics s = SummarizeVectorErrors(d, {1.5});
  CHECK(s.n == 3);
  CHECK(s.n_failed == 1);
  // Mean vector (1/3, 2/3, -2/3): norm sqrt(1 + 4 + 4) / 3 = 1.
  CHECK(s.bias_m == Approx(1.0).epsilon(1e-12));
  // Sample variances 1/3, 4/3, 4/3: sum 3.
  CHECK(s.std_m == Approx(std::sqrt(3.0)).epsilon(1e-12));
  CHECK(s.rmse_m == Approx(std::sqrt(3.0)).epsilon(1e-12));  // |d| = 1, 2, 2
  CHECK(s.mean_abs_m == Approx(5.0 / 3.0).epsilon(1e-12));
  CHECK(s.median_m == Approx(2.0).epsilon(1e-12));
  CHECK(s.p90_m == Approx(2.0).epsilon(1e-12));
  CHECK(s.max_m == Approx(2.0).epsilon(1e-12));
  CHECK(s.sem_m == Approx(1.0).epsilon(1e-12));
  REQUIRE(s.fraction_beyond.size() == 1);
  CHECK(s.fraction_beyond[0] == Approx(2.0 / 3.0).epsilon(1e-14));
  // rmse^2 = bias^2 + std^2 (n - 1) / n exactly.
  CHECK(s.rmse_m * s.rmse_m == Approx(s.bias_m * s.bias_m + s.std_m * s.std_m * 2.0 / 3.0).epsilon(1e-12));
}

TEST_CASE("Statistics of empty and single samples are NaN where undefined", "[statistics]") {
  const ErrorStatistics none = SummarizeScalarErrors({kNaN, kNaN}, {1.0});
  CHECK(none.n == 0);
  CHECK(none.n_failed == 2);
  CHECK(std::isnan(none.bias_m));
  CHECK(std::isnan(none.rmse_m));
  CHECK(std::isnan(none.median_m));
  REQUIRE(none.fraction_beyond.size() == 1);
  CHECK(std::isnan(none.fraction_beyond[0]));

  const ErrorStatistics one = SummarizeScalarErrors({-0.25}, {});
  CHECK(one.n == 1);
  CHECK(one.bias_m == -0.25);
  CHECK(one.rmse_m == 0.25);
  CHECK(one.median_m == 0.25);
  CHECK(one.max_m == 0.25);
  CHECK(std::isnan(one.std_m));
  CHECK(std::isnan(one.sem_m));

  const ErrorStatistics empty_vectors = SummarizeVectorErrors({}, {});
  CHECK(empty_vectors.n == 0);
  CHECK(empty_vectors.n_failed == 0);
  CHECK(std::isnan(empty_vectors.bias_m));
}

TEST_CASE("Vector errors that are not whole 3-D vectors are refused", "[statistics]") {
  CHECK_THROWS_AS(SummarizeVectorErrors({1.0, 2.0}, {}), upsim::UpsimError);
}

TEST_CASE("The sample standard deviation is accurate for large offsets", "[statistics]") {
  // 1e3 + {-1, 0, 1} (in m): variance 1 with divisor n - 1 = 2.
  const ErrorStatistics s = SummarizeScalarErrors({999.0, 1000.0, 1001.0}, {});
  CHECK(s.bias_m == Approx(1000.0).epsilon(1e-15));
  CHECK(s.std_m == Approx(1.0).epsilon(1e-12));
}
