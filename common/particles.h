// Particle storage for every material: one array per quantity (structure of arrays).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "common/types.h"

namespace sph {

enum ParticleFlag : std::uint8_t {
  kFixed = 1,      // never moves (fixed regions)
  kKinematic = 2,  // moved on a prescribed path (handles), not by forces
  kNeedsStart = 4, // set on creation: the next leapfrog step does the second-order start
};

// Units: positions in scene units (physics distance = scene distance * sim_scale, as in
// FLUIDS); velocities and accelerations in SI (m/s, m/s^2); mass kg; density kg/m^3;
// pressure Pa.
struct ParticleSet {
  std::vector<Vec3> position;
  std::vector<Vec3> velocity;       // leapfrog half-step velocity v(t - dt/2)
  std::vector<Vec3> velocity_eval;  // velocity at the time of `position` (used by forces, written to frames)
  std::vector<Vec3> acceleration;
  std::vector<Real> mass;
  std::vector<Real> density;
  std::vector<Real> pressure;
  std::vector<std::int32_t> material;  // index into the system's material table
  std::vector<ParticleId> id;
  std::vector<std::uint8_t> flags;
  // Extra per-particle scalars (from particle files or modules), kept in step with the arrays.
  std::map<std::string, std::vector<Real>> attributes;

  ParticleId next_id = 0;

  std::size_t size() const { return position.size(); }
  bool empty() const { return position.empty(); }

  // Appends a particle with a fresh persistent id, zero acceleration and kNeedsStart set;
  // returns its index.
  Index add(const Vec3& x, const Vec3& v, Real m, std::int32_t mat, std::uint8_t flag_bits = 0);

  // Keeps the particles with keep[i] != 0, in order. Returns the old-to-new index map
  // (-1 for removed ones) so modules holding per-particle data can follow.
  std::vector<Index> compact(const std::vector<std::uint8_t>& keep);

  // Reorders the particles: new particle k is old particle new_to_old[k] (a permutation of
  // 0..size()-1), in every array and attribute; ids travel with their particles.
  void permute(const std::vector<Index>& new_to_old);

  void reserve(std::size_t n);
};

// Every array, the attributes and next_id (common/state_io.h).
template <class Archive>
void state_fields(Archive& a, ParticleSet& p) {
  a(p.position), a(p.velocity), a(p.velocity_eval), a(p.acceleration), a(p.mass), a(p.density), a(p.pressure);
  a(p.material), a(p.id), a(p.flags), a(p.attributes), a(p.next_id);
}

}  // namespace sph
