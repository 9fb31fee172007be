#include "engine/prepare.h"

#include <exception>

namespace upsim::engine {

bool PrepareScene(const std::string& path, const std::string& data_dir, PreparedScene* out, Diagnostics* diags) {
  try {
    if (!ReadSceneDocument(path, &out->document, diags)) return false;
    const std::vector<SweepPoint> sweep = ExpandSweep(out->document, diags);
    if (!diags->ok() || sweep.empty()) return false;
    out->points.assign(sweep.size(), PreparedPoint{});
    ParseOptions po;
    po.data_dir = data_dir;
    for (size_t k = 0; k < sweep.size(); ++k) {
      PreparedPoint& p = out->points[k];
      p.sweep = sweep[k];
      SceneDocument pdoc;
      Diagnostics pd;
      const SceneDocument* use = &out->document;
      if (!p.sweep.overrides.empty()) {
        if (!ApplySweepPoint(out->document, p.sweep, &pdoc)) {
          diags->Error(path, 0, "sweep", p.sweep.Label(), "this sweep point cannot be applied to the scene");
          continue;
        }
        use = &pdoc;
      }
      if (ParseScene(*use, &p.scene, &pd, po)) BuildPointPlan(p.scene, data_dir, &p.plan, &pd);
      diags->Merge(pd);
    }
    return diags->ok();
  } catch (const std::exception& e) {
    diags->Error(path, 0, "", "", std::string("internal error while preparing the scene: ") + e.what());
    return false;
  }
}

}  // namespace upsim::engine
