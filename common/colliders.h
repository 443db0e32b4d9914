// Static colliders (plane, solid box, sphere, capsule) with penalty contact and Coulomb
// friction. The paper hangs its bodies on a support bar: a capsule collider.
#pragma once

#include <vector>

#include "common/particles.h"
#include "common/scene.h"

namespace sph {

// Signed distance (scene units, negative inside the solid) and outward unit normal.
Real collider_signed_distance(const ColliderDesc& c, const Vec3& p, Vec3& normal);

struct Colliders {
  std::vector<ColliderDesc> list;
  Real particle_radius = 0.004;  // metres
  Real sim_scale = 1;
  Real default_stiffness = 20000, default_damping = 256;
  // Per material index: whether its particles are solid, i.e. rest on a collider's asperities
  // (ColliderDesc::roughness) rather than reaching its surface. Empty: every material is fluid.
  std::vector<char> material_is_solid;

  // Normal: a_n = k d - c v.n for penetration d (metres) of the contact shell, only pushing:
  // two particle radii, plus the collider's roughness for solid particles.
  // Friction: Coulomb, |a_t| <= mu a_n, and never more than what stops the tangential
  // velocity within this step (|v_t| / dt), so friction cannot reverse the sliding.
  void apply(ParticleSet& particles, Real dt) const;
  // The contact acceleration collider c gives a particle of `material` at x with velocity v (m/s).
  Vec3 contact_acceleration(const ColliderDesc& c, std::int32_t material, const Vec3& x, const Vec3& v,
                            Real dt) const;
  // The force (N) the particles (of `material` only, when >= 0) exert on collider c in their
  // present state: minus the sum of the contact forces it gives them.
  Vec3 load(const ParticleSet& particles, std::size_t c, Real dt, std::int32_t material = -1) const;
};

}  // namespace sph
