// Image sources of a shoebox room (Allen and Berkley 1979): data only, no rendering.
//
// The room spans [0, Lx] x [0, Ly] x [0, Lz] (engine/core/geometry.h). Walls are
// ordered [x = 0, x = Lx, y = 0, y = Ly, z = 0, z = Lz] and each has a PRESSURE
// reflection coefficient beta in [0, 1] (energy absorption alpha = 1 - beta^2),
// independent of frequency and angle.
//
// Conventions (as in Habets' generator, /work/shared/notes/physics.md): images are
// indexed by m = (mx, my, mz) in Z^3 and parities q, j, k in {0, 1}; the image sits at
//   ((1-2q) sx + 2 mx Lx, (1-2j) sy + 2 my Ly, (1-2k) sz + 2 mz Lz),
// has reflection order |2mx - q| + |2my - j| + |2mz - k| and hits wall x0 |mx - q| times,
// x1 |mx| times (likewise y, z). Its gain is
//   reflection / (4 pi path_m),  reflection = prod_w beta_w^wall_hits[w],
// so a unit source strength gives the free-field pressure; the 1/(4 pi) is NOT dropped.
// delay_s = path_m / c exactly (never rounded to samples), measured from the emission
// instant t = 0. No latency is added anywhere.
//
// Truncation: by order (max_order >= 0) and by arrival time (delay_s <= max_delay_s),
// whichever comes first; max_order = -1 keeps every image arriving within max_delay_s.
// Coincident images (symmetric geometries) are all kept, never merged. The result is
// sorted by delay (ties broken by order, then wall hits, so the order is deterministic).
#pragma once

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "engine/core/geometry.h"

namespace upsim::acoustics {

struct ShoeboxRoom {
  Vec3 size_m = Vec3(4, 4, 4);  // each > 0
  // Pressure reflection coefficient of walls [x0, x1, y0, y1, z0, z1], each in [0, 1].
  std::array<double, 6> reflection = {0.6, 0.6, 0.6, 0.6, 0.6, 0.6};

  bool IsValid(std::string* error) const;
};

struct ImageSourceOptions {
  // Highest reflection order kept; -1: no order limit (max_delay_s alone truncates).
  int max_order = -1;
  // Images arriving later than this are dropped. > 0; may be +infinity only when max_order >= 0.
  double max_delay_s = 0.1;
  double speed_of_sound_m_s = 343.0;  // > 0

  bool IsValid(std::string* error) const;
};

struct ImageSource {
  Vec3 position_m = Vec3::Zero();     // image position in the room frame
  int order = 0;                      // total number of reflections
  std::array<int, 6> wall_hits = {};  // reflections on each wall [x0, x1, y0, y1, z0, z1]
  double reflection = 1.0;            // prod_w beta_w^wall_hits[w]
  double path_m = 0.0;                // |image - receiver|
  double delay_s = 0.0;               // path_m / c, from the emission instant
  double gain = 0.0;                  // reflection / (4 pi path_m)
};

// Every image of source_m seen from receiver_m, truncated as above, sorted by delay.
// Both points must be inside the room (not checked here: the engine validates scenes);
// a receiver exactly at an image position (path 0) is skipped.
// Throws UpsimError when room or options are not valid.
std::vector<ImageSource> ComputeImageSources(const ShoeboxRoom& room, const Vec3& source_m,
                                             const Vec3& receiver_m, const ImageSourceOptions& options);

// Cheap upper estimate of ComputeImageSources(...).size() for any source and receiver in the
// room: min(exact count up to max_order, images in a sphere of radius c max_delay_s grown by
// the room diagonal). O(1); the engine uses it to refuse scenes over a memory limit.
double EstimateImageCount(const ShoeboxRoom& room, const ImageSourceOptions& options);

// Exact number of images of order exactly n in a shoebox (no time limit): 1 for n = 0,
// 4 n^2 + 2 for n >= 1; and up to order n inclusive: (2n + 1)(2n^2 + 2n + 3) / 3.
double ImageCountOfOrder(int n);
double ImageCountUpToOrder(int n);

}  // namespace upsim::acoustics
