// The cantilever of scenes/elastic/cantilever.json and a fit of its tip motion.
#pragma once

#include <cmath>
#include <vector>

#include "elastic_helpers.h"
#include "study/beam_theory.h"

namespace sph::test {

using study::fit_first_mode;
using study::ModeFit;

struct BeamResult {
  Real static_deflection = 0, expected_deflection = 0, frequency = 0, expected_frequency = 0;
  Real largest_deflection = 0, length = 0;
};

// The cantilever with `n` particles across its thickness (the scene has 6), run for 0.3 s.
inline BeamResult run_cantilever(int n) {
  nlohmann::json j = read_json_file(source_path("scenes/elastic/cantilever.json"));
  const Real t = 0.05, L = 0.5, s = t / n;
  j["bodies"][0]["spacing"] = s;
  j["bodies"][0]["shape"]["min"] = {-3 * s, 0, 0};
  j["solver"]["dt"] = 1.6e-5 * 6 / n;  // the same Courant number at every resolution
  const Scene scene = parse_scene(j, source_path("scenes/elastic/cantilever.json"), default_material_registry());
  auto system = build_system(scene);
  const Real E = scene.materials[0].params["youngs_modulus"].get<Real>();
  const Real rho = scene.materials[0].params["density"].get<Real>();
  const Real g = -scene.solver.gravity.z();
  // The particle nearest the tip of the centre line: x = L - s/2.
  const Vec3 tip(L - s / 2, t / 2, t / 2);
  ParticleId tip_id = -1;
  Real best = INFINITY;
  for (std::size_t i = 0; i < system->particles().size(); ++i) {
    const Real d = (system->particles().position[i] - tip).norm();
    if (d < best) best = d, tip_id = system->particles().id[i];
  }
  auto tip_z = [&] {
    const auto& p = system->particles();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.id[i] == tip_id) return p.position[i].z();
    return Real(NAN);
  };
  const Real z0 = tip_z();
  const long steps = std::lround(0.3 / scene.solver.dt);
  std::vector<Real> time, w;
  BeamResult r;
  r.length = L;
  for (long k = 0; k < steps; ++k) {
    system->step();
    if (k % 10 == 0) {
      time.push_back(system->time());
      w.push_back(tip_z() - z0);
      r.largest_deflection = std::max(r.largest_deflection, -w.back());
    }
  }
  // Euler-Bernoulli at the tip particle, x = L - s/2 (w(L) = 3 rho g L^4 / (2 E t^2)).
  r.expected_deflection = study::euler_bernoulli_deflection(E, rho, g, t, L, L - s / 2);
  r.expected_frequency = study::euler_bernoulli_first_frequency(E, rho, t, L);
  const ModeFit fit = fit_first_mode(time, w, 0.5 * r.expected_frequency, 1.5 * r.expected_frequency);
  r.static_deflection = -fit.offset;
  r.frequency = fit.frequency;
  return r;
}

}  // namespace sph::test
