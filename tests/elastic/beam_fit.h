// The cantilever of scenes/elastic/cantilever.json and a fit of its tip motion.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <vector>

#include "elastic_helpers.h"

namespace sph::test {

// z(t) - z(0) ~ a + b cos(2 pi f t) + c sin(2 pi f t): least squares in (a, b, c) for each f
// of a fine grid, keeping the best. Released straight from rest, a linear beam swings about
// its static deflection (-a) at its first bending frequency f (higher modes are small).
struct ModeFit {
  Real offset = 0, frequency = 0;
};
inline ModeFit fit_first_mode(const std::vector<Real>& t, const std::vector<Real>& w, Real f_lo, Real f_hi) {
  ModeFit best;
  Real best_residual = INFINITY;
  for (int k = 0; k <= 2000; ++k) {
    const Real f = f_lo + (f_hi - f_lo) * k / 2000.0, om = 2 * M_PI * f;
    Eigen::MatrixXd M(t.size(), 3);
    Eigen::VectorXd y(t.size());
    for (std::size_t n = 0; n < t.size(); ++n) {
      M(n, 0) = 1, M(n, 1) = std::cos(om * t[n]), M(n, 2) = std::sin(om * t[n]);
      y(n) = w[n];
    }
    const Eigen::Vector3d c = (M.transpose() * M).ldlt().solve(M.transpose() * y);
    const Real residual = (M * c - y).squaredNorm();
    if (residual < best_residual) best_residual = residual, best = {c(0), f};
  }
  return best;
}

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
  // Euler-Bernoulli under its own weight q = rho g t^2, at x = L - s/2 (Timoshenko's shear
  // term adds about 1% at L/t = 10; not included):
  // w(x) = q x^2 (6 L^2 - 4 L x + x^2) / (24 E I), I = t^4 / 12; w(L) = 3 rho g L^4 / (2 E t^2).
  const Real I = std::pow(t, 4) / 12, q = rho * g * t * t, x = L - s / 2;
  r.expected_deflection = q * x * x * (6 * L * L - 4 * L * x + x * x) / (24 * E * I);
  r.expected_frequency = 1.875 * 1.875 / (2 * M_PI * L * L) * std::sqrt(E * I / (rho * t * t));
  const ModeFit fit = fit_first_mode(time, w, 0.5 * r.expected_frequency, 1.5 * r.expected_frequency);
  r.static_deflection = -fit.offset;
  r.frequency = fit.frequency;
  return r;
}

}  // namespace sph::test
