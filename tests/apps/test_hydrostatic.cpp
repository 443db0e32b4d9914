// A water column in a tank: its kinetic energy decays and its pressure settles to rho g d.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "cli_helpers.h"
#include "common/scene_parse.h"
#include "fluids/statistics.h"
#include "runner/build.h"

namespace sph::test {
namespace {

TEST(Hydrostatic, KineticEnergyDecaysAndPressureSettlesToRhoGDepth) {
  const Scene scene = load_scene(source_path("scenes/validation/hydrostatic_column.json"), default_material_registry());
  auto system = build_system(scene);
  const Real rho0 = 1000, g = 9.81, h = scene.solver.smoothing_radius, spacing = scene.bodies[0].spacing;
  const long steps = static_cast<long>(std::lround(*scene.solver.duration / scene.solver.dt));
  const long averaging_from = steps - steps / 3;  // the last third of the run
  // The column starts uncompressed, so its weight launches an acoustic wave (period 4 H / c,
  // about 85 ms) that viscosity damps slowly. The pressure is compared in the time mean over
  // the last third, sampled every 5 steps (1/40 of that period), layer by layer.
  std::map<long, std::pair<Real, long>> layer_pressure;  // layer index -> (sum, samples)
  std::map<long, Real> layer_height;
  Real mean_surface = 0;
  long surface_samples = 0;
  Real energy_first = 0, energy_last = 0;
  const long quarter = steps / 4;
  for (long s = 0; s < steps; ++s) {
    system->step();
    const Real ke = kinetic_energy(system->particles());
    if (s < quarter) energy_first += ke;
    if (s >= steps - quarter) energy_last += ke;
    if (s >= averaging_from && s % 5 == 0) {
      const ParticleSet& p = system->particles();
      // Free surface: half a spacing above the top layer (the 99th percentile of heights, so
      // a particle hopping on the surface does not move it).
      std::vector<Real> z(p.size());
      for (std::size_t i = 0; i < p.size(); ++i) z[i] = p.position[i].z();
      std::nth_element(z.begin(), z.begin() + z.size() * 99 / 100, z.end());
      mean_surface += z[z.size() * 99 / 100] + 0.5 * spacing;
      ++surface_samples;
      for (std::size_t i = 0; i < p.size(); ++i) {
        const long layer = static_cast<long>(p.position[i].z() / spacing);
        layer_pressure[layer].first += p.pressure[i];
        layer_pressure[layer].second += 1;
      }
    }
  }
  // Kinetic energy decays: its mean over the last quarter is well below the first quarter's.
  EXPECT_LT(energy_last, 0.5 * energy_first);

  mean_surface /= surface_samples;
  // Pressure against depth over the layers at least h below the surface and h above the
  // floor: the least-squares slope is rho g within 10%. (The pointwise comparison with
  // rho g d is reported, not asserted: the free surface's kernel deficiency and the discrete
  // spiky-gradient sum at h = 2 spacings, about 0.95 of the continuum identity, lift the
  // pressure by up to 10% plus ~50 Pa; see docs/validation.md.)
  std::vector<Real> depth, pressure;
  for (const auto& [layer, sum] : layer_pressure) {
    const Real z = (layer + 0.5) * spacing, d = mean_surface - z;
    if (d < h || z < h || sum.second < 100) continue;
    depth.push_back(d);
    pressure.push_back(sum.first / sum.second);
  }
  ASSERT_GE(depth.size(), 20u);
  Real md = 0, mp = 0;
  for (std::size_t k = 0; k < depth.size(); ++k) md += depth[k], mp += pressure[k];
  md /= depth.size(), mp /= depth.size();
  Real sdp = 0, sdd = 0;
  for (std::size_t k = 0; k < depth.size(); ++k) {
    sdp += (depth[k] - md) * (pressure[k] - mp);
    sdd += (depth[k] - md) * (depth[k] - md);
  }
  const Real slope = sdp / sdd;
  EXPECT_NEAR(slope, rho0 * g, 0.10 * rho0 * g);
  for (std::size_t k = 0; k < depth.size(); k += 5)
    std::printf("depth %.3f m: mean pressure %.0f Pa, rho g d %.0f Pa (%+.1f%%)\n", depth[k], pressure[k],
                rho0 * g * depth[k], 100 * (pressure[k] / (rho0 * g * depth[k]) - 1));
  std::printf("dp/dd = %.0f Pa/m against rho g = %.0f Pa/m\n", slope, rho0 * g);
}

}  // namespace
}  // namespace sph::test
