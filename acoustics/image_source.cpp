#include "acoustics/image_source.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/units.h"

namespace upsim::acoustics {

bool ShoeboxRoom::IsValid(std::string* error) const {
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(size_m[a]) || size_m[a] <= 0.0) {
      return Fail(error, "room.size_m = " + FormatVec3(size_m) + ": every size must be finite and > 0");
    }
  }
  for (int w = 0; w < kWallCount; ++w) {
    if (!std::isfinite(reflection[w]) || reflection[w] < 0.0 || reflection[w] > 1.0) {
      std::ostringstream s;
      s << "room.reflection[" << w << "] (wall " << kWallNames[w] << ") = " << reflection[w]
        << ": a pressure reflection coefficient must be in [0, 1]";
      return Fail(error, s.str());
    }
  }
  return true;
}

bool ImageSourceOptions::IsValid(std::string* error) const {
  if (max_order < -1) {
    return Fail(error, "max_order = " + std::to_string(max_order) + ": must be -1 (no limit) or >= 0");
  }
  if (std::isnan(max_delay_s) || max_delay_s <= 0.0) {
    std::ostringstream s;
    s << "max_delay_s = " << max_delay_s << ": must be > 0";
    return Fail(error, s.str());
  }
  if (std::isinf(max_delay_s) && max_order < 0) {
    return Fail(error, "max_delay_s = inf with max_order = -1: the image set would be infinite");
  }
  if (!std::isfinite(speed_of_sound_m_s) || speed_of_sound_m_s <= 0.0) {
    std::ostringstream s;
    s << "speed_of_sound_m_s = " << speed_of_sound_m_s << ": must be finite and > 0";
    return Fail(error, s.str());
  }
  return true;
}

double ImageCountOfOrder(int n) { return n <= 0 ? (n == 0 ? 1.0 : 0.0) : 4.0 * n * n + 2.0; }

double ImageCountUpToOrder(int n) {
  if (n < 0) return 0.0;
  const double m = n;
  return (2 * m + 1) * (2 * m * m + 2 * m + 3) / 3.0;
}

double EstimateImageCount(const ShoeboxRoom& room, const ImageSourceOptions& options) {
  // Every image lies in its own mirrored copy of the room (volume V), so the images within
  // radius R of the receiver lie in cells inside a sphere of radius R + |diagonal|.
  double by_order = options.max_order >= 0 ? ImageCountUpToOrder(options.max_order)
                                           : std::numeric_limits<double>::infinity();
  double by_time = std::numeric_limits<double>::infinity();
  if (std::isfinite(options.max_delay_s)) {
    const double r = options.speed_of_sound_m_s * options.max_delay_s + room.size_m.norm();
    by_time = 4.0 / 3.0 * kPi * r * r * r / room.size_m.prod();
  }
  return std::min(by_order, by_time);
}

namespace {

// Integer m range with |a + 2 m L| <= r and |2 m - q| <= budget (budget < 0: none).
void AxisRange(double a, double L, double r, int q, int budget, long* lo, long* hi) {
  double l = -std::numeric_limits<double>::infinity(), h = std::numeric_limits<double>::infinity();
  if (std::isfinite(r)) {
    l = std::ceil((-r - a) / (2 * L));
    h = std::floor((r - a) / (2 * L));
  }
  if (budget >= 0) {
    l = std::max(l, std::ceil((q - budget) / 2.0));
    h = std::min(h, std::floor((q + budget) / 2.0));
  }
  *lo = static_cast<long>(l);
  *hi = static_cast<long>(h);
}

bool DelayLess(const ImageSource& a, const ImageSource& b) {
  if (a.delay_s != b.delay_s) return a.delay_s < b.delay_s;
  if (a.order != b.order) return a.order < b.order;
  return a.wall_hits < b.wall_hits;
}

}  // namespace

std::vector<ImageSource> ComputeImageSources(const ShoeboxRoom& room, const Vec3& source_m,
                                             const Vec3& receiver_m, const ImageSourceOptions& options) {
  std::string error;
  if (!room.IsValid(&error) || !options.IsValid(&error)) throw UpsimError("ComputeImageSources: " + error);
  const double c = options.speed_of_sound_m_s;
  const double r_max =
      std::isfinite(options.max_delay_s) ? c * options.max_delay_s : std::numeric_limits<double>::infinity();
  const double r2_max = r_max * r_max;
  const int n_max = options.max_order;  // -1: none
  const Vec3& L = room.size_m;
  const auto& b = room.reflection;

  std::vector<ImageSource> images;
  const double estimate = EstimateImageCount(room, options);
  // Reserve for the typical case only (the estimate is an upper bound, ~1.3x for 0.1 s).
  images.reserve(static_cast<size_t>(std::min(estimate, 2e5)));

  for (int q = 0; q < 2; ++q) {
    const double ax = (1 - 2 * q) * source_m.x() - receiver_m.x();
    long mx_lo, mx_hi;
    AxisRange(ax, L.x(), r_max, q, n_max, &mx_lo, &mx_hi);
    for (long mx = mx_lo; mx <= mx_hi; ++mx) {
      const double dx = ax + 2.0 * mx * L.x();
      const double rx2 = r2_max - dx * dx;
      if (rx2 < 0) continue;
      const int ox = static_cast<int>(std::labs(2 * mx - q));
      const int hx0 = static_cast<int>(std::labs(mx - q)), hx1 = static_cast<int>(std::labs(mx));
      const double gx = std::pow(b[0], hx0) * std::pow(b[1], hx1);
      const int budget_y = n_max < 0 ? -1 : n_max - ox;
      if (n_max >= 0 && budget_y < 0) continue;
      for (int j = 0; j < 2; ++j) {
        const double ay = (1 - 2 * j) * source_m.y() - receiver_m.y();
        long my_lo, my_hi;
        AxisRange(ay, L.y(), std::sqrt(rx2), j, budget_y, &my_lo, &my_hi);
        for (long my = my_lo; my <= my_hi; ++my) {
          const double dy = ay + 2.0 * my * L.y();
          const double ry2 = rx2 - dy * dy;
          if (ry2 < 0) continue;
          const int oy = static_cast<int>(std::labs(2 * my - j));
          const int hy0 = static_cast<int>(std::labs(my - j)), hy1 = static_cast<int>(std::labs(my));
          const double gxy = gx * std::pow(b[2], hy0) * std::pow(b[3], hy1);
          const int budget_z = n_max < 0 ? -1 : budget_y - oy;
          if (n_max >= 0 && budget_z < 0) continue;
          for (int k = 0; k < 2; ++k) {
            const double az = (1 - 2 * k) * source_m.z() - receiver_m.z();
            long mz_lo, mz_hi;
            AxisRange(az, L.z(), std::sqrt(ry2), k, budget_z, &mz_lo, &mz_hi);
            for (long mz = mz_lo; mz <= mz_hi; ++mz) {
              const double dz = az + 2.0 * mz * L.z();
              const double d2 = dx * dx + dy * dy + dz * dz;
              if (d2 > r2_max || d2 == 0.0) continue;
              const int oz = static_cast<int>(std::labs(2 * mz - k));
              const int hz0 = static_cast<int>(std::labs(mz - k)), hz1 = static_cast<int>(std::labs(mz));
              if (std::sqrt(d2) / c > options.max_delay_s) continue;
              ImageSource im;
              im.position_m = receiver_m + Vec3(dx, dy, dz);
              im.order = ox + oy + oz;
              im.wall_hits = {hx0, hx1, hy0, hy1, hz0, hz1};
              im.reflection = gxy * std::pow(b[4], hz0) * std::pow(b[5], hz1);
              im.path_m = std::sqrt(d2);
              im.delay_s = im.path_m / c;
              im.gain = im.reflection / (4.0 * kPi * im.path_m);
              images.push_back(im);
            }
          }
        }
      }
    }
  }
  std::sort(images.begin(), images.end(), DelayLess);
  return images;
}

}  // namespace upsim::acoustics
