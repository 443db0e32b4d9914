// The FLUIDS v.2 domain walls: penalty springs with dampers on the six faces of the domain
// box, an optional sloped floor ("tumbler") and an optionally oscillating wall ("wave pool").
#pragma once

#include <array>

#include "common/particles.h"
#include "common/scene.h"

namespace sph {

// A wall plane: points x with (x - point).normal >= 0 are inside the domain.
struct WallPlane {
  Vec3 point = Vec3::Zero();     // scene units
  Vec3 normal = Vec3::UnitZ();   // unit, into the domain
  Vec3 velocity = Vec3::Zero();  // m/s (the moving wall)

  Real distance(const Vec3& x) const { return (x - point).dot(normal); }  // scene units
  Vec3 mirror(const Vec3& x) const { return x - 2 * distance(x) * normal; }
  // Free-slip image of a velocity: the normal part relative to the wall is reversed.
  Vec3 mirror_velocity(const Vec3& v) const { return v - 2 * (v - velocity).dot(normal) * normal; }
};

struct BoxWalls {
  DomainSettings domain;
  Real particle_radius = 0.004;  // metres: a wall pushes within 2 radii of its plane
  Real sim_scale = 1;

  // Position and velocity (m/s, along the axis) of the moving wall at time t.
  Real moving_wall_offset(Real t) const;
  Real moving_wall_speed(Real t) const;

  // The six walls at time t: x min, x max, y min, y max, z min (the floor), z max.
  std::array<WallPlane, 6> planes(Real t) const;

  // FLUIDS v.2 wall force, per wall: a += (k d - c (v - v_wall).n) n, with d the penetration
  // in metres of the particle's 2-radius shell, applied only while d > 0.
  void apply(ParticleSet& particles, Real time) const;
  // The acceleration apply() adds to particle i (not fixed or kinematic), from the walls at
  // its time (planes(time)), in wall order: a pass that sets i's acceleration can add it
  // there instead, with the same bits.
  Vec3 acceleration(const ParticleSet& particles, Index i, const std::array<WallPlane, 6>& walls) const {
    const Real reach = 2 * particle_radius;  // metres
    const Real k = domain.wall_stiffness, c = domain.wall_damping;
    const Vec3& v = particles.velocity_eval[i];
    Vec3 a = Vec3::Zero();
    for (const WallPlane& w : walls) {
      const Real d = reach - w.distance(particles.position[i]) * sim_scale;
      if (d > 0) a += (k * d - c * (v - w.velocity).dot(w.normal)) * w.normal;
    }
    return a;
  }
};

}  // namespace sph
