// Helpers for the elastic tests: small scenes built in code, and the system's elastic part.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "common/scene_parse.h"
#include "elastic/elastic_solid.h"
#include "runner/build.h"

namespace sph::test {

inline std::string source_path(const std::string& relative) { return std::string(SPH_SOURCE_DIR) + "/" + relative; }

// A box of elastic particles (metres: sim_scale 1) at `spacing`, h = 2 spacings, no gravity,
// walls far away; the material's SPH pressure is off unless the caller turns it on.
inline nlohmann::json block_scene(int nx, int ny, int nz, Real spacing = 0.01) {
  const Real lx = nx * spacing, ly = ny * spacing, lz = nz * spacing;
  nlohmann::json j = {
      {"name", "block"},
      {"units", {{"length", "m"}, {"sim_scale", 1}}},
      {"solver",
       {{"dt", 1e-4}, {"steps", 1}, {"gravity", {0, 0, 0}}, {"smoothing_radius", 2 * spacing},
        {"particle_radius", spacing / 2}}},
      {"domain", {{"min", {-1, -1, -1}}, {"max", {1 + lx, 1 + ly, 1 + lz}}, {"mirror", false}}},
      {"materials",
       {{"jelly",
         {{"kind", "elastic"}, {"youngs_modulus", 1e5}, {"poisson_ratio", 0.3}, {"density", 1000},
          {"in_pressure", false}}}}},
      {"bodies",
       {{{"name", "block"},
         {"material", "jelly"},
         {"spacing", spacing},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {lx, ly, lz}}}}}}}};
  return j;
}

inline std::unique_ptr<System> make_system(const nlohmann::json& scene_json) {
  return build_system(parse_scene(scene_json, "", default_material_registry()));
}

inline ElasticSolid& elastic_of(System& system) {
  for (const auto& e : system.extensions())
    if (auto* solid = dynamic_cast<ElasticSolid*>(e.get())) return *solid;
  throw std::runtime_error("no elastic extension");
}

// The elastic accelerations alone at the present positions and velocities.
inline void elastic_accelerations(System& system) {
  ElasticSolid& solid = elastic_of(system);
  for (auto& a : system.particles().acceleration) a.setZero();
  solid.update_state(system);
  solid.accumulate_forces(system);
}

inline Real largest_acceleration(const System& system) {
  Real m = 0;
  for (const auto& a : system.particles().acceleration) m = std::max(m, a.norm());
  return m;
}

}  // namespace sph::test
