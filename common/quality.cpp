#include "common/quality.h"

namespace sph {

// Chosen from the trade study (docs/speed-accuracy.md, "Quality presets"): interactive
// trades the spacing (1.5 times: 3.4 times fewer particles in 3-D), a larger step and the
// fluid's force sum in floats (the same dam-break front at 0.72 to 0.83 of the cost) for speed;
// accurate a finer lattice and a smaller step.
const std::vector<QualityLevel>& quality_levels() {
  static const std::vector<QualityLevel> levels = {
      {"interactive", "spacing x 1.5, adaptive step at C = 0.6, single-precision fluid forces", 1.5, "adaptive", 0.6,
       "single"},
      {"balanced", "the scene's spacing, adaptive step at C = 0.4", 1.0, "adaptive", 0.4, "double"},
      {"accurate", "spacing x 0.75, adaptive step at C = 0.25", 0.75, "adaptive", 0.25, "double"},
  };
  return levels;
}

const QualityLevel* find_quality_level(const std::string& name) {
  for (const auto& l : quality_levels())
    if (l.name == name) return &l;
  return nullptr;
}

void apply_quality_to_solver(const QualityLevel& level, nlohmann::json& solver) {
  if (!solver.is_object()) return;  // the schema reports it
  if (!solver.contains("spacing_scale")) solver["spacing_scale"] = level.spacing_scale;
  if (!solver.contains("dt_policy")) solver["dt_policy"] = level.dt_policy;
  if (!solver.contains("courant")) solver["courant"] = level.courant;
  if (!solver.contains("fluid_precision")) solver["fluid_precision"] = level.fluid_precision;
}

}  // namespace sph
