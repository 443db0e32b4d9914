// Helpers for the tearing tests: the elastic helpers' small scenes, plus the tearing part of
// a system and the geometry of pairs.
#pragma once

#include "../elastic/elastic_helpers.h"
#include "fracture/tearing.h"

namespace sph::test {

inline Tearing& tearing_of(System& system) {
  for (const auto& e : system.extensions())
    if (auto* t = dynamic_cast<Tearing*>(e.get())) return *t;
  throw std::runtime_error("no tearing extension");
}

inline bool has_tearing(const System& system) {
  for (const auto& e : system.extensions())
    if (dynamic_cast<const Tearing*>(e.get())) return true;
  return false;
}

// A cut (scene units = metres in block_scene) made at time 0.
inline nlohmann::json cut(const Vec3& centre, const Vec3& axis, Real radius, Real rigidity, int growth_steps = 6) {
  return {{"time", 0},
          {"center", {centre.x(), centre.y(), centre.z()}},
          {"axis", {axis.x(), axis.y(), axis.z()}},
          {"radius", radius},
          {"rigidity", rigidity},
          {"growth_steps", growth_steps}};
}

inline void run_steps(System& system, int steps) {
  for (int s = 0; s < steps; ++s) system.step();
}

inline Vec3 total_momentum(const System& system) {
  const ParticleSet& p = system.particles();
  Vec3 m = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) m += p.mass[i] * p.velocity[i];
  return m;
}

}  // namespace sph::test
