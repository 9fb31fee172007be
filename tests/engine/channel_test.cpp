#include "engine/channel.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "engine/core/units.h"

using namespace upsim;
using namespace upsim::engine;

TEST_CASE("Record SNR gives Laureti's energy ratio") {
  Signal clean{1e6, 0.0, std::vector<double>(10000)};
  for (int i = 0; i < 10000; ++i) clean.samples[i] = (i < 2000) ? std::sin(0.25 * i) : 0.0;
  const double sigma = NoiseSigmaForSnr(clean, 10.0);
  // EN(y) / (N sigma^2) = 10 exactly.
  CHECK(clean.Energy() / (10000 * sigma * sigma) == Approx(10.0).epsilon(1e-12));
  // Emission reference uses the window's mean power: 5 times higher here (2000 of 10000).
  const double sigma_e = NoiseSigmaForSnr(clean, 10.0, 0, 2000);
  CHECK(sigma_e * sigma_e == Approx(5.0 * sigma * sigma).epsilon(1e-12));
}

TEST_CASE("Added noise has the requested sigma and is reproducible") {
  Signal a{1e6, 0.0, std::vector<double>(100000, 0.0)};
  Signal b = a;
  RngStream s1(RngKey{1, 2, 3, 4, RngPurpose::kNoise}), s2(RngKey{1, 2, 3, 4, RngPurpose::kNoise});
  AddWhiteNoise(0.3, &s1, &a);
  AddWhiteNoise(0.3, &s2, &b);
  CHECK(a.samples == b.samples);
  const double var = a.Energy() / a.samples.size();
  CHECK(std::sqrt(var) == Approx(0.3).epsilon(0.01));  // sampling error ~0.2 %
}

TEST_CASE("Random echo delays respect the separation and the bounds") {
  RandomEchoOptions o;
  o.count = 6;
  o.min_separation_s = 1e-4;
  o.max_excess_delay_s = 2e-3;
  REQUIRE(o.IsValid(nullptr));
  for (int trial = 0; trial < 200; ++trial) {
    RngStream s(RngKey{5, 0, 0, static_cast<std::uint64_t>(trial), RngPurpose::kEchoes});
    const auto d = DrawEchoDelays(o, &s);
    REQUIRE(d.size() == 6u);
    REQUIRE(d.front() >= o.min_separation_s);
    REQUIRE(d.back() <= o.max_excess_delay_s);
    for (size_t i = 1; i < d.size(); ++i) REQUIRE(d[i] - d[i - 1] >= o.min_separation_s - 1e-15);
  }
}

TEST_CASE("Echo options that cannot work are refused") {
  std::string err;
  RandomEchoOptions o;
  o.count = 100;
  o.min_separation_s = 1e-4;
  o.max_excess_delay_s = 1e-3;
  CHECK_FALSE(o.IsValid(&err));
  CHECK(err.find("cannot fit") != std::string::npos);
  o = RandomEchoOptions{};
  o.reflection = 1.5;
  CHECK_FALSE(o.IsValid(&err));
  o = RandomEchoOptions{};
  o.min_separation_s = std::nan("");
  CHECK_FALSE(o.IsValid(&err));
  o = RandomEchoOptions{};
  o.count = -1;
  CHECK_FALSE(o.IsValid(&err));
}
