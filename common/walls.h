// The FLUIDS v.2 domain walls: penalty springs with dampers on the six faces of the domain
// box, an optional sloped floor ("tumbler") and an optionally oscillating wall ("wave pool").
#pragma once

#include <array>
#include <limits>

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

// The six walls at one time, and a box where none of them pushes: a particle strictly inside
// it on every axis is farther than the walls' reach from each of them, with a margin that
// rounding cannot cross, so their force there is exactly zero without measuring it. (Empty,
// lo > hi, where a wall is tilted: the sloped floor.)
struct WallSet {
  std::array<WallPlane, 6> planes;
  Vec3 clear_lo = Vec3::Constant(std::numeric_limits<Real>::infinity());  // scene units
  Vec3 clear_hi = -clear_lo;
  bool clear_of_walls(const Vec3& x) const {
    return x.x() > clear_lo.x() && x.y() > clear_lo.y() && x.z() > clear_lo.z() && x.x() < clear_hi.x() &&
           x.y() < clear_hi.y() && x.z() < clear_hi.z();
  }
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
  WallSet walls_at(Real t) const;  // planes(t) and the box clear of them

  // FLUIDS v.2 wall force, per wall: a += (k d - c (v - v_wall).n) n, with d the penetration
  // in metres of the particle's 2-radius shell, applied only while d > 0.
  void apply(ParticleSet& particles, Real time) const;
  // The acceleration apply() adds to particle i (not fixed or kinematic), from the walls at
  // its time (walls_at(time)), in wall order: a pass that sets i's acceleration can add it
  // there instead, with the same bits.
  Vec3 acceleration(const ParticleSet& particles, Index i, const WallSet& walls) const {
    Vec3 a = Vec3::Zero();
    if (walls.clear_of_walls(particles.position[i])) return a;  // (most particles)
    const Real reach = 2 * particle_radius;  // metres
    const Real k = domain.wall_stiffness, c = domain.wall_damping;
    const Vec3& v = particles.velocity_eval[i];
    for (const WallPlane& w : walls.planes) {
      const Real d = reach - w.distance(particles.position[i]) * sim_scale;
      if (d > 0) a += (k * d - c * (v - w.velocity).dot(w.normal)) * w.normal;
    }
    return a;
  }
};

}  // namespace sph
