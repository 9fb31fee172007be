#include "engine/core/rng.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

using namespace upsim;

TEST_CASE("A stream is a pure function of its key") {
  RngKey k{42, 3, 1, 17, RngPurpose::kNoise, 0};
  RngStream a(k), b(k);
  for (int i = 0; i < 100; ++i) CHECK(a.NextU64() == b.NextU64());
  RngKey k2 = k;
  k2.trial = 18;
  RngStream c(k), d(k2);
  int same = 0;
  for (int i = 0; i < 100; ++i) same += c.NextU64() == d.NextU64();
  CHECK(same == 0);
  RngKey k3 = k;
  k3.purpose = RngPurpose::kEchoes;
  RngStream e(k), f(k3);
  CHECK(e.NextU64() != f.NextU64());
}

TEST_CASE("Normal draws have mean 0 and variance 1") {
  RngStream s(RngKey{7});
  const int n = 200000;
  double m = 0, v = 0;
  for (int i = 0; i < n; ++i) {
    const double x = s.Normal();
    m += x;
    v += x * x;
  }
  m /= n;
  v = v / n - m * m;
  CHECK(std::abs(m) < 5.0 / std::sqrt(n));        // 5 sigma of the sample mean
  CHECK(std::abs(v - 1.0) < 5.0 * std::sqrt(2.0 / n));
}

TEST_CASE("Uniform draws lie in [0, 1) and UniformInt in [0, n)") {
  RngStream s(RngKey{9});
  std::vector<int> counts(10, 0);
  for (int i = 0; i < 100000; ++i) {
    const double u = s.Uniform();
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
    ++counts[s.UniformInt(10)];
  }
  for (int c : counts) CHECK(std::abs(c - 10000) < 500);  // > 5 sigma (sigma = 95)
}
