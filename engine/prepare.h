// Preparing a scene for work: read, expand the sweep, parse and plan every point, collecting every
// error of every point at once. `upsim validate`, `run`, `rir` and `waveform` all start here, so
// that they accept and refuse exactly the same scenes.
#pragma once

#include <string>
#include <vector>

#include "engine/diagnostics.h"
#include "engine/plan.h"
#include "engine/scene.h"
#include "engine/sweep.h"

namespace upsim::engine {

struct PreparedPoint {
  SweepPoint sweep;
  Scene scene;
  PointPlan plan;
};

struct PreparedScene {
  SceneDocument document;  // the file as read (before any sweep override)
  std::vector<PreparedPoint> points;
};

// False with every error in *diags; never throws.
bool PrepareScene(const std::string& path, const std::string& data_dir, PreparedScene* out, Diagnostics* diags);

}  // namespace upsim::engine
