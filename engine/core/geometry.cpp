#include "engine/core/geometry.h"

#include <cstdio>

namespace upsim {

std::string FormatVec3(const Vec3& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "[%.6g, %.6g, %.6g]", v.x(), v.y(), v.z());
  return buf;
}

}  // namespace upsim
