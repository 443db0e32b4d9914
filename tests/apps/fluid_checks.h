// Measurements on fluid runs shared by the validation tests.
#pragma once

#include <Eigen/Eigenvalues>
#include <functional>

#include "common/scene_parse.h"
#include "common/spatial_hash.h"
#include <gtest/gtest.h>

#include "cli_helpers.h"
#include "runner/build.h"

namespace sph::test {

// Full kernel support: at least `lattice_neighbours` neighbours within h (as many as inside
// the initial lattice), their centroid within 0.1 h of the particle (not at a surface), and
// their spread isotropic (smallest / largest eigenvalue of the second moment >= 0.6: not in
// a sheet or a thread of spray).
inline std::vector<char> full_support(const System& s, std::size_t lattice_neighbours) {
  const ParticleSet& p = s.particles();
  const NeighbourList& nl = s.neighbours();
  const Real h = s.smoothing_radius() / s.sim_scale();
  std::vector<char> full(p.size(), 0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (nl.count(static_cast<Index>(i)) < lattice_neighbours) continue;
    Vec3 c = Vec3::Zero();
    Mat3 m = Mat3::Zero();
    for (auto k = nl.offset[i]; k < nl.end(static_cast<Index>(i)); ++k) {
      const Vec3 r = p.position[nl.index[k]] - p.position[i];
      c += r;
      m += r * r.transpose();
    }
    const Real n = static_cast<Real>(nl.count(static_cast<Index>(i)));
    const Eigen::SelfAdjointEigenSolver<Mat3> es(m / n);
    full[i] = (c / n).norm() <= 0.1 * h && es.eigenvalues()[0] >= 0.6 * es.eigenvalues()[2];
  }
  return full;
}

struct DensityStats {
  Real mean = 0, max = 0;  // relative to rest density
  long particles = 0;
};

inline DensityStats full_support_density(const System& s, std::size_t lattice_neighbours, Real rest_density) {
  const auto full = full_support(s, lattice_neighbours);
  DensityStats d;
  for (std::size_t i = 0; i < full.size(); ++i)
    if (full[i]) {
      d.mean += s.particles().density[i];
      d.max = std::max(d.max, s.particles().density[i] / rest_density);
      ++d.particles;
    }
  if (d.particles) d.mean /= d.particles * rest_density;
  return d;
}

// The dam break stays physical: where particles have full kernel support, the mean density
// stays within 3% of rest and the largest within 10%, frame after frame.
inline void check_dam_break_density(Real duration, std::vector<std::string> overrides = {}) {
  overrides.push_back("solver.duration=" + std::to_string(duration));
  const Scene scene = load_scene(source_path("scenes/fluids/dam_break.json"), default_material_registry(), overrides);
  auto system = build_system(scene);
  const Real rho0 = system->materials()[0].rest_density;
  const long steps = static_cast<long>(std::lround(duration / scene.solver.dt));
  constexpr std::size_t lattice_neighbours = 26;  // h = 2 spacings: the 26 nearest lattice sites
  Real worst_mean = 0, worst_max = 0;
  for (long s = 1; s <= steps; ++s) {
    system->step();
    if (s % 100) continue;
    const DensityStats d = full_support_density(*system, lattice_neighbours, rho0);
    ASSERT_GT(d.particles, 500) << "step " << s;
    EXPECT_NEAR(d.mean, 1.0, 0.03) << "mean density / rest at step " << s;
    EXPECT_LT(d.max, 1.10) << "largest density / rest at step " << s;
    worst_mean = std::max(worst_mean, std::abs(d.mean - 1));
    worst_max = std::max(worst_max, d.max);
  }
  std::printf("dam break, %.2f s: worst mean density error %.2f%%, largest density %.3f rest\n", duration,
              100 * worst_mean, worst_max);
}

}  // namespace sph::test
