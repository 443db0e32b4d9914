#include "runner/guard.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace sph {

namespace {

std::string material_name(const System& system, Index i) {
  const int m = system.particles().material[i];
  return m >= 0 && static_cast<std::size_t>(m) < system.materials().size() ? system.materials()[m].name
                                                                             : std::to_string(m);
}

std::string describe(const System& system, Index i) {
  return "particle id " + std::to_string(system.particles().id[i]) + " (material " + material_name(system, i) + ")";
}

// The lowest gravitational potential per kilogram anywhere in the domain (J/kg): -g . x at
// the domain corner furthest along g.
Real lowest_potential_per_kg(const System& system) {
  const Scene& scene = system.scene();
  const Vec3 g = scene.solver.gravity;
  Real low = INFINITY;
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 x((corner & 1) ? scene.domain.max.x() : scene.domain.min.x(),
                 (corner & 2) ? scene.domain.max.y() : scene.domain.min.y(),
                 (corner & 4) ? scene.domain.max.z() : scene.domain.min.z());
    low = std::min(low, -g.dot(x * system.sim_scale()));
  }
  return low;
}

}  // namespace

RunGuard::RunGuard(const System& system, Real elastic_energy) : checks_energy_(!system.scene().domain.wall_motion) {
  const Sums s = sums(system, false);
  start_energy_ = s.energy + elastic_energy;
  start_above_floor_ = start_energy_ - s.mass * lowest_potential_per_kg(system);
}

bool RunGuard::state_is_finite(const System& system, std::string* diagnostic) {
  const ParticleSet& p = system.particles();
  for (std::size_t k = 0; k < p.size(); ++k) {
    const char* bad = !p.position[k].allFinite()       ? "position"
                      : !p.velocity[k].allFinite()      ? "velocity"
                      : !p.velocity_eval[k].allFinite() ? "evaluation velocity"
                      : !std::isfinite(p.density[k])    ? "density"
                      : !std::isfinite(p.pressure[k])   ? "pressure"
                                                        : nullptr;
    if (bad) {
      *diagnostic = "step " + std::to_string(system.step_count()) + ": " + describe(system, static_cast<Index>(k)) +
                    " has a non-finite " + bad;
      return false;
    }
  }
  return true;
}

// Kinetic and gravitational energy of the free particles, and their mass. Handle particles
// move as their paths say: their energy is prescribed, and what they give the rest is the
// handles' work. `probe` (optional) gets the sum of every value state_is_finite checks, which
// is non-finite exactly when one of them is (or, harmlessly, when they overflow).
RunGuard::Sums RunGuard::sums(const System& system, bool probe) const {
  const ParticleSet& p = system.particles();
  const auto& handle_of = system.handle_of();
  const Vec3 g = system.scene().solver.gravity;
  const auto& pg = system.scene().solver.point_gravity;
  const Real scale = system.sim_scale();
  // Chunks of kChunk particles, each summed in order, then the chunks in order: the same sums
  // at any thread count. Run in parallel, so each core reads the particles it advanced in
  // the step rather than one core reading them all (and then waiting for them to come back).
  constexpr Index kChunk = 4096;
  const Index n = static_cast<Index>(p.size());
  const Index chunks = (n + kChunk - 1) / kChunk;
  std::vector<Sums>& part = chunk_sums_;
  part.assign(chunks, Sums{});
#pragma omp parallel for schedule(static) if (chunks > 1)
  for (Index c = 0; c < chunks; ++c) {
    Sums& out = part[c];
    for (Index i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i) {
      if (probe)
        out.probe += p.position[i].sum() + p.velocity[i].sum() + p.velocity_eval[i].sum() + p.density[i] +
                     p.pressure[i];
      if (static_cast<std::size_t>(i) < handle_of.size() && handle_of[i] >= 0) continue;
      out.energy += p.mass[i] * (0.5 * p.velocity_eval[i].squaredNorm() - g.dot(p.position[i] * scale));
      // Point gravity pulls with constant strength toward its centre: potential strength * distance.
      if (pg) out.energy += p.mass[i] * pg->strength * (pg->center - p.position[i]).norm() * scale;
      out.mass += p.mass[i];
    }
  }
  Sums out;
  for (const Sums& c : part) out.probe += c.probe, out.energy += c.energy, out.mass += c.mass;
  return out;
}

Real RunGuard::total_energy(const System& system, Real elastic_energy) const {
  return sums(system, false).energy + elastic_energy;
}

Real RunGuard::budget(const System& system) const {
  return start_energy_ + system.external_work() + system.exchanged_energy();
}

Real RunGuard::margin(const System& system, Real free_mass) const {
  const Real scale = std::abs(start_above_floor_) + std::abs(system.external_work()) + std::abs(system.exchanged_energy());
  constexpr Real kSpeed = 0.1;  // m/s
  return 0.5 * scale + 0.5 * free_mass * kSpeed * kSpeed;
}

Real RunGuard::margin(const System& system) const { return margin(system, sums(system, false).mass); }

bool RunGuard::check_step(const System& system, std::string* diagnostic) {
  // An adaptive step that has collapsed: the state is stiffening without bound (a blow-up
  // the step chases) and the run would crawl on rather than end.
  const SolverSettings& solver = system.scene().solver;
  if (system.adaptive_dt() && system.allowed_dt() < solver.dt_min) {
    char text[384];
    std::snprintf(text, sizeof text, "step %ld: the adaptive step fell to %.4g s (limited by %s), below solver.dt_min = %.4g s",
                  system.step_count(), system.allowed_dt(), system.last_limit().what.c_str(), solver.dt_min);
    *diagnostic = text;
    return false;
  }
  const Sums s = sums(system, true);
  if (!std::isfinite(s.probe)) return state_is_finite(system, diagnostic);  // finds and names it
  return judge(system, s.energy, s.mass, diagnostic);
}

bool RunGuard::within_energy_budget(const System& system, Real elastic_energy, std::string* diagnostic) {
  const Sums s = sums(system, false);
  return judge(system, s.energy + elastic_energy, s.mass, diagnostic);
}

bool RunGuard::judge(const System& system, Real energy, Real free_mass, std::string* diagnostic) {
  if (!checks_energy_) return true;
  const Real allowed = budget(system), slack = margin(system, free_mass);
  // A zero margin (no free particles and no energy scale: a scene without particles) would
  // make the ratio 0 / 0, and summary.json's energy_excess null.
  const Real excess = slack > 0 ? (energy - allowed) / slack : (energy - allowed > 0 ? INFINITY : 0);
  worst_excess_ = std::max(worst_excess_, excess);
  if (!(energy - allowed > slack)) return true;
  const ParticleSet& p = system.particles();
  std::size_t fastest = 0;
  for (std::size_t i = 1; i < p.size(); ++i)
    if (p.velocity_eval[i].squaredNorm() > p.velocity_eval[fastest].squaredNorm()) fastest = i;
  char text[512];
  std::snprintf(text, sizeof text,
                "step %ld: total energy %.6g J is %.6g J above the energy budget %.6g J (margin %.6g J); the fastest is "
                "%s at %.4g m/s",
                system.step_count(), energy, energy - allowed, allowed, slack,
                describe(system, static_cast<Index>(fastest)).c_str(), p.velocity_eval[fastest].norm());
  *diagnostic = text;
  return false;
}

}  // namespace sph
