// The runtime guard of `sph run` (docs/stability.md): cheap checks that stop a run that has
// gone unstable, with a diagnostic naming the step, the particle, its material and the
// quantity, before it writes a bad frame.
//  - every step: every particle's position, velocity, evaluation velocity, density and
//    pressure are finite;
//  - at every stats row: the total energy (kinetic + gravitational, uniform and point, of
//    every particle but the handles' + elastic) has not risen past the energy budget (the starting energy + the handles' work
//    + what emitters brought in less what drains took out) by more than the margin,
//    half the scene's energy scale S plus its whole mass moving at 0.1 m/s:
//      E - budget > 0.5 S + 0.5 M (0.1 m/s)^2,
//    S = the starting energy measured from the domain's lowest point + |handles' work| +
//    |exchanged energy|. Fluid compression and wall springs hold energy the sum leaves out;
//    the margin covers them, while a blow-up grows by orders of magnitude within steps.
//    A scene with a moving wall (FLUIDS' wave pool) is not energy-checked: the wall's work
//    is not accounted.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "fluids/system.h"

namespace sph {

class RunGuard {
 public:
  explicit RunGuard(const System& system, Real elastic_energy);

  // False (and the diagnostic) at the first particle with a non-finite value.
  static bool state_is_finite(const System& system, std::string* diagnostic);
  // The check after every step, in one pass over the particles: values finite, and the
  // energy without the elastic part (a lower bound, so it cannot stop a sound run) within
  // the budget; with the adaptive step, the step not below solver.dt_min.
  bool check_step(const System& system, std::string* diagnostic);
  // False (and the diagnostic) when the energy has risen past the budget by more than the
  // margin; `elastic_energy` is the elastic extension's present energy (0 without one).
  bool within_energy_budget(const System& system, Real elastic_energy, std::string* diagnostic);
  // The largest (energy - budget) / margin seen by within_energy_budget: above 1 it stopped
  // the run; summary.json records it as energy_excess, so a user sees how near a run came.
  Real worst_excess() const { return worst_excess_; }
  bool checks_energy() const { return checks_energy_; }
  // Checkpoints: the starting energies and the worst excess so far.
  void save_state(StateWriter& out) const { fields(out, *this); }
  void load_state(StateReader& in) { fields(in, *this); }

  Real total_energy(const System& system, Real elastic_energy) const;
  Real budget(const System& system) const;
  Real margin(const System& system) const;

 private:
  struct Sums {
    Real energy = 0, mass = 0, probe = 0;
  };
  Sums sums(const System& system, bool probe) const;
  Real margin(const System& system, Real free_mass) const;
  bool judge(const System& system, Real energy, Real free_mass, std::string* diagnostic);
  template <class Archive, class Self>
  static void fields(Archive& a, Self& s) {
    a(s.start_energy_), a(s.start_above_floor_), a(s.worst_excess_), a(s.checks_energy_);
  }
  Real start_energy_ = 0;        // J
  Real start_above_floor_ = 0;   // J, the starting energy measured from the domain's lowest point
  Real worst_excess_ = -INFINITY;
  bool checks_energy_ = true;
  mutable std::vector<Sums> chunk_sums_;  // scratch of sums(): no allocation after the first step
};

}  // namespace sph
