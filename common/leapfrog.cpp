#include "common/leapfrog.h"

#include <omp.h>

namespace sph {

void leapfrog_advance_range(ParticleSet& p, Real dt, Real sim_scale, Real dt_prev, Index first, Index last) {
  const Real to_scene = dt / sim_scale;
  const Real kick = 0.5 * (dt_prev + dt);  // = dt exactly when dt_prev = dt
  for (Index i = first; i < last; ++i) {
    if (p.flags[i] & (kFixed | kKinematic)) continue;
    const Vec3& a = p.acceleration[i];
    // A new particle starts from v(t): v(t + dt/2) = v(t) + a dt/2.
    const bool start = p.flags[i] & kNeedsStart;
    Vec3 v_half = start ? Vec3(p.velocity_eval[i] - a * (0.5 * dt)) : p.velocity[i];
    v_half += a * (start ? dt : kick);
    p.velocity[i] = v_half;
    p.velocity_eval[i] = v_half + a * (0.5 * dt);
    p.position[i] += v_half * to_scene;
    p.flags[i] &= static_cast<std::uint8_t>(~kNeedsStart);
  }
}

void leapfrog_advance(ParticleSet& p, Real dt, Real sim_scale, Real dt_prev) {
  const Index n = static_cast<Index>(p.size());
#pragma omp parallel
  {
    const int threads = omp_get_num_threads(), thread = omp_get_thread_num();
    leapfrog_advance_range(p, dt, sim_scale, dt_prev, static_cast<Index>(static_cast<long>(n) * thread / threads),
                           static_cast<Index>(static_cast<long>(n) * (thread + 1) / threads));
  }
}

}  // namespace sph
