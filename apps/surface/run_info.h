// What the drawing and surfacing tools need to know of a finished run, read from the
// resolved scene the run wrote (RUN_DIR/scene.json): particle size, spacing, domain, the
// materials' kinds, and the scene's output.render and output.surface settings.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/types.h"

namespace sph::surface {

struct RunInfo {
  bool has_scene = false;       // false: the folder has no scene.json (defaults below)
  double particle_radius = 0.5; // solver.particle_radius, scene units
  double spacing = 0;           // the finest body spacing, scene units (0: none given)
  std::optional<std::pair<Vec3, Vec3>> domain;
  std::vector<std::string> material_kinds;  // by material index ("fluid", "elastic", ...)
  nlohmann::json render = nlohmann::json::object();   // output.render of the scene
  nlohmann::json surface = nlohmann::json::object();  // output.surface of the scene
};

// Throws sph::InputError for a scene.json that does not parse or lacks what a run writes.
RunInfo read_run_info(const std::string& run_dir);

}  // namespace sph::surface
