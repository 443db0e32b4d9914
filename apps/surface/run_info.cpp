#include "surface/run_info.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "common/schema.h"

namespace sph::surface {

RunInfo read_run_info(const std::string& run_dir) {
  RunInfo info;
  const std::string path = (std::filesystem::path(run_dir) / "scene.json").string();
  std::ifstream in(path);
  if (!in) return info;
  try {
    const nlohmann::json scene = nlohmann::json::parse(in);
    info.has_scene = true;
    const double scale = scene.at("units").at("sim_scale").get<double>();
    info.particle_radius = scene.at("solver").at("particle_radius").get<double>() / scale;
    double spacing = std::numeric_limits<double>::infinity();
    for (const auto& b : scene.at("bodies"))
      if (b.contains("spacing") && b.at("spacing").is_number()) spacing = std::min(spacing, b.at("spacing").get<double>());
    if (std::isfinite(spacing)) info.spacing = spacing;
    info.domain = std::make_pair(json_to_vec3(scene.at("domain").at("min")), json_to_vec3(scene.at("domain").at("max")));
    // Materials are numbered in the order of their names, as nlohmann::json stores them.
    for (const auto& [name, m] : scene.at("materials").items()) info.material_kinds.push_back(m.at("kind").get<std::string>());
    const nlohmann::json& output = scene.at("output");
    if (output.contains("render")) info.render = output.at("render");
    if (output.contains("surface")) info.surface = output.at("surface");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path, e.what());
  }
  return info;
}

}  // namespace sph::surface
