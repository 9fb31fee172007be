// Geometry: points and directions in the room frame.
//
// The room frame is right-handed, in metres, with the shoebox room spanning
// [0, size_m.x] x [0, size_m.y] x [0, size_m.z]. Walls are numbered in the
// order [x = 0, x = Lx, y = 0, y = Ly, z = 0, z = Lz] everywhere in upsim
// (reflection coefficients, image-source wall products, scene files).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>

namespace upsim {

using Vec3 = Eigen::Vector3d;

inline constexpr int kWallCount = 6;
// Names of the walls in their canonical order, for messages and files.
inline constexpr std::array<const char*, kWallCount> kWallNames = {"x0", "x1", "y0", "y1", "z0", "z1"};

// An axis-aligned box from the origin to size_m.
struct Box {
  Vec3 size_m = Vec3::Zero();

  bool Contains(const Vec3& p) const {
    return p.x() >= 0 && p.y() >= 0 && p.z() >= 0 && p.x() <= size_m.x() && p.y() <= size_m.y() &&
           p.z() <= size_m.z();
  }
  // Distance from p (inside) to the nearest wall; negative when p is outside.
  double DistanceToNearestWall(const Vec3& p) const {
    double d = p.x();
    for (int a = 0; a < 3; ++a) {
      d = std::min(d, p[a]);
      d = std::min(d, size_m[a] - p[a]);
    }
    return d;
  }
  double Volume() const { return size_m.x() * size_m.y() * size_m.z(); }
};

// "[1, 2, 3]" with up to 6 significant digits, for messages.
std::string FormatVec3(const Vec3& v);

}  // namespace upsim
