// The adaptive time step: dt = min(dt_user, C * dt_cfl), dt_cfl the smallest explicit
// stability limit of the present state (docs/scene-format.md, "The adaptive step"). For
// fluids and elastic materials C = 0.4 gives the page's rules of thumb for a fixed dt.
#include <algorithm>
#include <cmath>
#include <limits>

#include "common/leapfrog.h"
#include "fluids/system.h"

namespace sph {

StepLimit System::stable_step() const {
  StepLimit limit;
  find_stable_step(limit);
  return limit;
}

// Into `out`, whose string keeps its capacity from step to step: the names are built once
// (the constructor), so the step allocates nothing.
void System::find_stable_step(StepLimit& out) const {
  Real best = std::numeric_limits<Real>::infinity();
  const std::string* best_what = nullptr;
  auto consider = [&](Real dt, const std::string& what) {
    if (dt < best) best = dt, best_what = &what;
  };
  // The fastest particle and the largest acceleration (of the step before; the first step
  // has none), over the particles that move freely.
  const ParticleSet& p = particles_;
  const Index n = static_cast<Index>(p.size());
  Real speed2 = 0, accel2 = 0;
#pragma omp parallel for schedule(static) reduction(max : speed2, accel2)
  for (Index i = 0; i < n; ++i) {
    if (p.flags[i] & (kFixed | kKinematic)) continue;
    speed2 = std::max(speed2, p.velocity_eval[i].squaredNorm());
    accel2 = std::max(accel2, p.acceleration[i].squaredNorm());
  }
  const Real speed = std::sqrt(speed2), accel = std::sqrt(accel2);  // m/s, m/s^2
  const Real h = smoothing_radius();

  for (std::size_t m = 0; m < materials_.size(); ++m) {
    if (!material_present_[m]) continue;
    const MaterialInfo& mi = materials_[m];
    // SPH pressure p = k (rho - rho_0) carries sound at c = sqrt(k); a signal crosses h in
    // h / (c + |v|) (Monaghan 1992, the CFL condition of SPH).
    if (pressure_active_ && mi.takes_part_in_pressure)
      consider(h / (std::sqrt(mi.stiffness) + speed), limit_names_.sound_speed[m]);
    // Explicit viscous diffusion: about 0.125 h_M^2 / nu with Morris et al. 1997's smoothing
    // length h_M ~ h / 2, so 0.08 h^2 / nu before C = 0.4.
    if (mi.is_fluid && mi.viscosity > 0)
      consider(0.08 * h * h * mi.rest_density / mi.viscosity, limit_names_.viscosity[m]);
  }
  // A particle must not cross a large part of h in one step under its acceleration.
  if (accel > 0) consider(std::sqrt(h / accel), limit_names_.acceleration);
  // Penalty springs (acceleration k per metre of penetration, damping b per m/s): a damped
  // oscillator of w = sqrt(k), zeta = b / (2 w); a damper alone, its limit as k -> 0, 1 / b.
  auto spring = [&](Real k, Real b, const std::string& what) {
    if (k > 0) consider(damped_leapfrog_limit(std::sqrt(k), b / (2 * std::sqrt(k))), what);
    else if (b > 0) consider(1 / b, what);
  };
  if (n > 0) spring(scene_.domain.wall_stiffness, scene_.domain.wall_damping, limit_names_.walls);
  for (std::size_t c = 0; c < scene_.colliders.size(); ++c) {
    const ColliderDesc& d = scene_.colliders[c];
    spring(d.stiffness.value_or(scene_.domain.wall_stiffness), d.damping.value_or(scene_.domain.wall_damping),
           limit_names_.collider[c]);
  }
  for (const auto& e : extensions_) {
    const StepLimit& limit = e->stable_step(*this);
    consider(limit.dt, limit.what);
  }
  out.dt = best;
  out.what = best_what ? *best_what : limit_names_.none;
}

// The step to take now: the scene's dt, or with the adaptive step min(dt, C * stable step),
// cut short so as not to pass the time limit.
Real System::choose_dt() {
  find_stable_step(last_limit_);
  allowed_dt_ = std::min(scene_.solver.dt, scene_.solver.courant * last_limit_.dt);
  Real dt = allowed_dt_;
  // (Within rounding of a whole step the step stays whole, so a run within the limits takes
  // the very steps of a fixed-step run.)
  const Real left = time_limit_ - time_;
  if (left > 0 && left < dt * (1 - 1e-9)) dt = left;
  return dt;
}

}  // namespace sph
