// The leapfrog integrator of FLUIDS v.2 ("Verlet variant"), with a second-order start.
#pragma once

#include "common/particles.h"

namespace sph {

// For every particle that is neither fixed nor kinematic:
//   v(t + dt/2) = v(t - dt/2) + a(t) dt
//   x(t + dt)   = x(t) + v(t + dt/2) dt / sim_scale      (positions in scene units)
// A particle flagged kNeedsStart (new) starts from v(t - dt/2) = v(t) - a(t) dt/2, which keeps
// the scheme second order (FLUIDS starts from v(-dt/2) = v(0), a first-order start).
// velocity_eval, the velocity at the new positions' time used by the next step's viscosity
// and wall damping, is predicted as v(t + dt/2) + a(t) dt/2 (FLUIDS uses the average of the
// two half-step velocities, which is the velocity of the previous time, one step late).
void leapfrog_advance(ParticleSet& particles, Real dt, Real sim_scale);

}  // namespace sph
