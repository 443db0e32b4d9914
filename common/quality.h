// Quality presets: a scene's "quality": "interactive" | "balanced" | "accurate" stands for a
// particle spacing scale, a time-step policy and, for each material kind that registers one
// (MaterialRegistry::add_quality_defaults), its own defaults (the elastic neighbour cap).
// A preset only fills fields the scene leaves out: explicit fields and --set win. The values
// come from the speed/accuracy study (docs/speed-accuracy.md).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/types.h"

namespace sph {

struct QualityLevel {
  std::string name, summary;
  Real spacing_scale = 1;  // solver.spacing_scale: every lattice spacing, h and radius times this
  std::string dt_policy = "adaptive";
  Real courant = 0.4;
  std::string fluid_precision = "double";  // solver.fluid_precision
};

const std::vector<QualityLevel>& quality_levels();
const QualityLevel* find_quality_level(const std::string& name);  // nullptr: none of that name

// Fills the solver fields of `level` that the scene's "solver" object leaves out.
void apply_quality_to_solver(const QualityLevel& level, nlohmann::json& solver);

}  // namespace sph
