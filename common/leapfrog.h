// The leapfrog integrator of FLUIDS v.2 ("Verlet variant"), with a second-order start.
#pragma once

#include <cmath>

#include "common/particles.h"

namespace sph {

// For every particle that is neither fixed nor kinematic:
//   v(t + dt/2) = v(t - dt_prev/2) + a(t) (dt_prev + dt) / 2
//   x(t + dt)   = x(t) + v(t + dt/2) dt / sim_scale      (positions in scene units)
// (dt_prev: the previous step; with a fixed step the kick is a(t) dt, bit for bit.)
// A particle flagged kNeedsStart (new) starts from v(t - dt/2) = v(t) - a(t) dt/2, which keeps
// the scheme second order (FLUIDS starts from v(-dt/2) = v(0), a first-order start).
// velocity_eval, the velocity at the new positions' time used by the next step's viscosity
// and wall damping, is predicted as v(t + dt/2) + a(t) dt/2 (FLUIDS uses the average of the
// two half-step velocities, which is the velocity of the previous time, one step late).
void leapfrog_advance(ParticleSet& particles, Real dt, Real sim_scale, Real dt_prev);
// The same for particles [first, last) only, serially: for a caller that splits the
// particles among its threads as its other passes do (each particle is independent).
void leapfrog_advance_range(ParticleSet& particles, Real dt, Real sim_scale, Real dt_prev, Index first, Index last);
inline void leapfrog_advance(ParticleSet& particles, Real dt, Real sim_scale) {
  leapfrog_advance(particles, dt, sim_scale, dt);
}

// The largest step at which this scheme keeps a damped oscillator x'' = -w^2 x - 2 zeta w v
// bounded, v the predicted velocity_eval that the walls and colliders damp:
// (2 / w)(sqrt(1 + 4 zeta^2) - 2 zeta), from the roots of its update matrix (checked by
// simulation in tests/common/test_leapfrog.cpp). Undamped 2 / w; heavily damped 1 / (2 zeta w),
// i.e. dt < 1 / b for a damping rate b.
inline Real damped_leapfrog_limit(Real omega, Real zeta) {
  return 2 / omega * (std::sqrt(1 + 4 * zeta * zeta) - 2 * zeta);
}

}  // namespace sph
