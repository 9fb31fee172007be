#include "acoustics/image_source.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <map>

#include "engine/core/errors.h"
#include "engine/core/units.h"

using namespace upsim;
using namespace upsim::acoustics;

namespace {

struct Image1d {
  double x;
  int hits0, hits1;
};

// Independent construction: along one axis, reflect the source alternately across the planes
// x = 0 and x = L (starting with either), which yields the two images of every order n >= 1.
std::vector<std::vector<Image1d>> Images1d(double s, double L, int max_order) {
  std::vector<std::vector<Image1d>> by_order(max_order + 1);
  by_order[0].push_back({s, 0, 0});
  for (int start = 0; start < 2; ++start) {
    Image1d im{s, 0, 0};
    int wall = start;
    for (int n = 1; n <= max_order; ++n, wall = 1 - wall) {
      if (wall == 0) {
        im.x = -im.x;
        ++im.hits0;
      } else {
        im.x = 2 * L - im.x;
        ++im.hits1;
      }
      by_order[n].push_back(im);
    }
  }
  return by_order;
}

struct Brute {
  Vec3 p;
  int order;
  std::array<int, 6> hits;
  double gain, path;
};

std::vector<Brute> BruteForce(const ShoeboxRoom& room, const Vec3& s, const Vec3& r, int max_order) {
  const auto ix = Images1d(s.x(), room.size_m.x(), max_order);
  const auto iy = Images1d(s.y(), room.size_m.y(), max_order);
  const auto iz = Images1d(s.z(), room.size_m.z(), max_order);
  std::vector<Brute> out;
  for (int nx = 0; nx <= max_order; ++nx)
    for (int ny = 0; nx + ny <= max_order; ++ny)
      for (int nz = 0; nx + ny + nz <= max_order; ++nz)
        for (const auto& a : ix[nx])
          for (const auto& b : iy[ny])
            for (const auto& c : iz[nz]) {
              Brute br;
              br.p = Vec3(a.x, b.x, c.x);
              br.order = nx + ny + nz;
              br.hits = {a.hits0, a.hits1, b.hits0, b.hits1, c.hits0, c.hits1};
              double refl = 1;
              for (int w = 0; w < 6; ++w) refl *= std::pow(room.reflection[w], br.hits[w]);
              br.path = (br.p - r).norm();
              br.gain = refl / (4 * kPi * br.path);
              out.push_back(br);
            }
  return out;
}

ShoeboxRoom TestRoom() {
  ShoeboxRoom room;
  room.size_m = Vec3(4.1, 3.3, 2.7);
  room.reflection = {0.9, 0.8, 0.7, 0.6, 0.5, 0.95};
  return room;
}

}  // namespace

TEST_CASE("Direct path: delay d / c and gain 1 / (4 pi d)") {
  const ShoeboxRoom room = TestRoom();
  const Vec3 s(1.0, 1.2, 1.5), r(3.1, 2.4, 0.9);
  ImageSourceOptions o;
  o.max_order = 0;
  o.max_delay_s = 1.0;
  o.speed_of_sound_m_s = 343.37;
  const auto images = ComputeImageSources(room, s, r, o);
  REQUIRE(images.size() == 1);
  const double d = std::sqrt(2.1 * 2.1 + 1.2 * 1.2 + 0.6 * 0.6);
  CHECK(images[0].order == 0);
  CHECK(images[0].path_m == Approx(d).epsilon(1e-14));
  CHECK(images[0].delay_s == Approx(d / 343.37).epsilon(1e-14));
  CHECK(images[0].gain == Approx(1.0 / (4 * kPi * d)).epsilon(1e-14));
  CHECK(images[0].reflection == 1.0);
  CHECK((images[0].position_m - s).norm() < 1e-12);
  // The direct path comes first whatever the order limit.
  o.max_order = 3;
  const auto all = ComputeImageSources(room, s, r, o);
  CHECK(all.front().order == 0);
  CHECK(all.front().delay_s == images[0].delay_s);
}

TEST_CASE("Image counts per order: 4 n^2 + 2, and (2N + 1)(2N^2 + 2N + 3) / 3 up to N") {
  const ShoeboxRoom room = TestRoom();
  ImageSourceOptions o;
  o.max_delay_s = std::numeric_limits<double>::infinity();
  // Symmetric geometry too (centre of the room): coincident images must all be kept.
  for (const Vec3& s : {Vec3(1.0, 1.2, 1.5), Vec3(2.05, 1.65, 1.35)}) {
    for (int N : {0, 1, 2, 5, 9}) {
      o.max_order = N;
      const auto images = ComputeImageSources(room, s, Vec3(2.05, 1.65, 1.35) + Vec3(0.3, 0.2, 0.1), o);
      std::map<int, int> per_order;
      for (const auto& im : images) per_order[im.order]++;
      INFO("N = " << N);
      CHECK(images.size() == static_cast<size_t>((2 * N + 1) * (2 * N * N + 2 * N + 3) / 3));
      CHECK(static_cast<double>(images.size()) == ImageCountUpToOrder(N));
      for (int n = 0; n <= N; ++n) CHECK(per_order[n] == (n == 0 ? 1 : 4 * n * n + 2));
    }
  }
  CHECK(ImageCountOfOrder(0) == 1);
  CHECK(ImageCountOfOrder(3) == 38);
}

TEST_CASE("Images of equal delay are all kept (source and receiver at the centre of a cube)") {
  ShoeboxRoom room;
  room.size_m = Vec3(4, 4, 4);
  ImageSourceOptions o;
  o.max_order = 2;
  o.max_delay_s = 1;
  const Vec3 c(2, 2, 2);
  const auto images = ComputeImageSources(room, c, c + Vec3(0.5, 0, 0), o);
  CHECK(images.size() == 25u);
  // With the receiver at the centre too (path 0 skipped), the six first-order images are at 4 m.
  const auto centre = ComputeImageSources(room, c, c, o);
  int at4 = 0;
  for (const auto& im : centre) at4 += std::abs(im.path_m - 4.0) < 1e-12;
  CHECK(at4 == 6);
  CHECK(centre.size() == 24u);  // the direct path (distance 0) is skipped
}

TEST_CASE("Image positions, delays and gains match an independent mirror construction") {
  const ShoeboxRoom room = TestRoom();
  const Vec3 s(1.0, 1.2, 1.5), r(3.1, 2.4, 0.9);
  const double c = 343.0;
  const int N = 7;
  ImageSourceOptions o;
  o.max_order = N;
  o.max_delay_s = std::numeric_limits<double>::infinity();
  o.speed_of_sound_m_s = c;
  const auto images = ComputeImageSources(room, s, r, o);
  auto brute = BruteForce(room, s, r, N);
  REQUIRE(images.size() == brute.size());
  std::vector<bool> used(brute.size(), false);
  int matched = 0;
  for (const auto& im : images) {
    for (size_t b = 0; b < brute.size(); ++b) {
      if (used[b] || (brute[b].p - im.position_m).norm() > 1e-9 || brute[b].hits != im.wall_hits) continue;
      used[b] = true;
      ++matched;
      CHECK(im.order == brute[b].order);
      CHECK(im.path_m == Approx(brute[b].path).epsilon(1e-12));
      CHECK(im.delay_s == Approx(brute[b].path / c).epsilon(1e-12));
      CHECK(im.gain == Approx(brute[b].gain).epsilon(1e-12));
      break;
    }
  }
  CHECK(matched == static_cast<int>(images.size()));
  for (size_t i = 1; i < images.size(); ++i) CHECK(images[i - 1].delay_s <= images[i].delay_s);
}

TEST_CASE("Truncation by arrival time, and by order and time together") {
  const ShoeboxRoom room = TestRoom();
  const Vec3 s(1.0, 1.2, 1.5), r(3.1, 2.4, 0.9);
  const double c = 343.0, t_max = 0.04;
  auto brute = BruteForce(room, s, r, 40);  // order 40 reaches far beyond c t_max = 13.7 m
  ImageSourceOptions o;
  o.max_order = -1;
  o.max_delay_s = t_max;
  o.speed_of_sound_m_s = c;
  const auto images = ComputeImageSources(room, s, r, o);
  size_t expected = 0;
  for (const auto& b : brute) expected += b.path / c <= t_max;
  CHECK(images.size() == expected);
  for (const auto& im : images) CHECK(im.delay_s <= t_max);
  CHECK(EstimateImageCount(room, o) >= images.size());
  CHECK(EstimateImageCount(room, o) <= 4.0 * images.size());
  // Order and time: whichever comes first.
  o.max_order = 3;
  const auto both = ComputeImageSources(room, s, r, o);
  size_t expected_both = 0;
  for (const auto& b : brute) expected_both += b.path / c <= t_max && b.order <= 3;
  CHECK(both.size() == expected_both);
  CHECK(EstimateImageCount(room, o) >= both.size());
  CHECK(EstimateImageCount(room, o) <= ImageCountUpToOrder(3));
}

TEST_CASE("Benchmark room: 4 x 4 x 4 m, 0.1 s: the estimate bounds the count") {
  ShoeboxRoom room;
  ImageSourceOptions o;
  o.max_delay_s = 0.1;
  o.speed_of_sound_m_s = 343.0;
  const auto images = ComputeImageSources(room, Vec3(1, 1, 1.5), Vec3(2.5, 3, 1.2), o);
  const double sphere = 4.0 / 3.0 * kPi * std::pow(34.3, 3) / 64.0;  // images ~ sphere volume / V
  CHECK(images.size() == Approx(sphere).epsilon(0.05));
  CHECK(EstimateImageCount(room, o) >= images.size());
}

TEST_CASE("Invalid rooms and image options are refused") {
  std::string error;
  const Vec3 s(1, 1, 1), r(2, 2, 2);
  auto room_refused = [&](auto mutate) {
    ShoeboxRoom room;
    mutate(room);
    CHECK_THROWS_AS(ComputeImageSources(room, s, r, ImageSourceOptions()), UpsimError);
    return !room.IsValid(&error);
  };
  CHECK(ShoeboxRoom().IsValid(&error));
  CHECK(room_refused([](ShoeboxRoom& x) { x.size_m.x() = 0; }));
  CHECK(room_refused([](ShoeboxRoom& x) { x.size_m.y() = -4; }));
  CHECK(room_refused([](ShoeboxRoom& x) { x.size_m.z() = NAN; }));
  CHECK(room_refused([](ShoeboxRoom& x) { x.size_m.z() = INFINITY; }));
  CHECK(room_refused([](ShoeboxRoom& x) { x.reflection[3] = 1.1; }));
  CHECK(room_refused([](ShoeboxRoom& x) { x.reflection[0] = -0.1; }));
  CHECK(room_refused([](ShoeboxRoom& x) { x.reflection[5] = NAN; }));
  auto options_refused = [&](auto mutate) {
    ImageSourceOptions o;
    mutate(o);
    CHECK_THROWS_AS(ComputeImageSources(ShoeboxRoom(), s, r, o), UpsimError);
    return !o.IsValid(&error);
  };
  CHECK(ImageSourceOptions().IsValid(&error));
  CHECK(options_refused([](ImageSourceOptions& o) { o.max_order = -2; }));
  CHECK(options_refused([](ImageSourceOptions& o) { o.max_delay_s = 0; }));
  CHECK(options_refused([](ImageSourceOptions& o) { o.max_delay_s = -1; }));
  CHECK(options_refused([](ImageSourceOptions& o) { o.max_delay_s = NAN; }));
  CHECK(options_refused([](ImageSourceOptions& o) { o.max_delay_s = INFINITY; }));  // with max_order -1
  CHECK(options_refused([](ImageSourceOptions& o) { o.speed_of_sound_m_s = 0; }));
  CHECK(options_refused([](ImageSourceOptions& o) { o.speed_of_sound_m_s = NAN; }));
  ImageSourceOptions ok;
  ok.max_order = 2;
  ok.max_delay_s = INFINITY;
  CHECK(ok.IsValid(&error));
}
