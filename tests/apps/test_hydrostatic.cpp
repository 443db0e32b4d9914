// A water column in a tank: its kinetic energy decays and its pressure settles to rho g d.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "cli_helpers.h"
#include "common/scene_parse.h"
#include "fluids/statistics.h"
#include "runner/build.h"

namespace sph::test {
namespace {

constexpr Real kRho0 = 1000, kG = 9.81;

// The settled column: kinetic energy of the first and last quarter of the run, and the
// time-mean pressure of each layer at least h below the free surface and h above the floor,
// against its depth.
struct SettledColumn {
  Real energy_first = 0, energy_last = 0;
  std::vector<Real> depth, pressure;
  Real slope = 0;  // least-squares dp/dd over the layers
};

SettledColumn settle(bool corrected, bool single_precision = false) {
  Scene scene = load_scene(source_path("scenes/validation/hydrostatic_column.json"), default_material_registry());
  scene.solver.pressure_gradient_correction = corrected;
  scene.solver.single_precision_forces = single_precision;
  auto system = build_system(scene);
  const Real h = scene.solver.smoothing_radius, spacing = scene.bodies[0].spacing;
  const long steps = static_cast<long>(std::lround(*scene.solver.duration / scene.solver.dt));
  const long averaging_from = steps - steps / 3;  // the last third of the run
  // The column starts uncompressed, so its weight launches an acoustic wave (period 4 H / c,
  // about 85 ms) that viscosity damps slowly. The pressure is compared in the time mean over
  // the last third, sampled every 5 steps (1/40 of that period), layer by layer.
  std::map<long, std::pair<Real, long>> layer_pressure;  // layer index -> (sum, samples)
  Real mean_surface = 0;
  long surface_samples = 0;
  SettledColumn out;
  const long quarter = steps / 4;
  for (long s = 0; s < steps; ++s) {
    system->step();
    const Real ke = kinetic_energy(system->particles());
    if (s < quarter) out.energy_first += ke;
    if (s >= steps - quarter) out.energy_last += ke;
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
  mean_surface /= surface_samples;
  for (const auto& [layer, sum] : layer_pressure) {
    const Real z = (layer + 0.5) * spacing, d = mean_surface - z;
    if (d < h || z < h || sum.second < 100) continue;
    out.depth.push_back(d);
    out.pressure.push_back(sum.first / sum.second);
  }
  Real md = 0, mp = 0;
  for (std::size_t k = 0; k < out.depth.size(); ++k) md += out.depth[k], mp += out.pressure[k];
  md /= out.depth.size(), mp /= out.depth.size();
  Real sdp = 0, sdd = 0;
  for (std::size_t k = 0; k < out.depth.size(); ++k) {
    sdp += (out.depth[k] - md) * (out.pressure[k] - mp);
    sdd += (out.depth[k] - md) * (out.depth[k] - md);
  }
  out.slope = sdp / sdd;
  for (std::size_t k = 0; k < out.depth.size(); ++k)
    std::printf("depth %.3f m: mean pressure %.0f Pa, rho g d %.0f Pa (%+.1f%%)\n", out.depth[k], out.pressure[k],
                kRho0 * kG * out.depth[k], 100 * (out.pressure[k] / (kRho0 * kG * out.depth[k]) - 1));
  std::printf("dp/dd = %.0f Pa/m against rho g = %.0f Pa/m\n", out.slope, kRho0 * kG);
  return out;
}

// The shipped scene renormalises the pressure gradient (solver.pressure_gradient_correction):
// every layer's pressure is within 10% of rho g d.
TEST(Hydrostatic, KineticEnergyDecaysAndPressureSettlesToRhoGDepth) {
  const SettledColumn c = settle(true);
  // Kinetic energy decays: its mean over the last quarter is well below the first quarter's.
  EXPECT_LT(c.energy_last, 0.5 * c.energy_first);
  ASSERT_GE(c.depth.size(), 20u);
  for (std::size_t k = 0; k < c.depth.size(); ++k)
    EXPECT_NEAR(c.pressure[k], kRho0 * kG * c.depth[k], 0.10 * kRho0 * kG * c.depth[k]) << "depth " << c.depth[k];
  EXPECT_NEAR(c.slope, kRho0 * kG, 0.03 * kRho0 * kG);
}

// The force sum in floats (solver.fluid_precision "single") stands the column as well: the
// same slope bound as in double, and every layer within 10% of rho g d but the top one
// counted (1.4 h below the surface), within 15%. There the time mean depends on the packing
// the column settles into: over six settlings that differ only in rounding (neighbour skins
// 0.15 to 0.35 h, 2026-12-18) it read +7.2% to +12.8% in floats, +3.5% to +8.3% in double.
TEST(Hydrostatic, SinglePrecisionForcesSettleToRhoGDepthToo) {
  const SettledColumn c = settle(true, true);
  EXPECT_LT(c.energy_last, 0.5 * c.energy_first);
  ASSERT_GE(c.depth.size(), 20u);
  const Real top = *std::min_element(c.depth.begin(), c.depth.end());
  for (std::size_t k = 0; k < c.depth.size(); ++k) {
    const Real bound = c.depth[k] == top ? 0.15 : 0.10;
    EXPECT_NEAR(c.pressure[k], kRho0 * kG * c.depth[k], bound * kRho0 * kG * c.depth[k]) << "depth " << c.depth[k];
  }
  EXPECT_NEAR(c.slope, kRho0 * kG, 0.03 * kRho0 * kG);
}

// Without the renormalisation the discrete spiky-gradient sum, about 0.91 of the continuum
// identity in the packing the column settles into, lifts the pressure's slope by about
// 1 / 0.91: +9.4% to +10.0% over six settlings that differ only in rounding (neighbour skins
// 0.15 to 0.35 h, 2026-12-18), so between +5% and +12% here; not pointwise near the surface
// (docs/validation.md).
TEST(Hydrostatic, WithoutTheGradientCorrectionTheSlopeIsAboutTenPercentHigh) {
  const SettledColumn c = settle(false);
  EXPECT_LT(c.energy_last, 0.5 * c.energy_first);
  ASSERT_GE(c.depth.size(), 20u);
  EXPECT_GT(c.slope, 1.05 * kRho0 * kG);
  EXPECT_LT(c.slope, 1.12 * kRho0 * kG);
}

// With a material outside pressure in the table, every fluid pass takes its scalar form (the
// vectorised ones need every material in pressure), the renormalisation's sweep too. Both
// forms sum the same terms (in another order across the four lanes): after 20 steps of the
// column the two runs agree, particle by particle, to round-off.
TEST(Hydrostatic, TheScalarAndVectorisedRenormalisationsAgree) {
  const auto& kinds = default_material_registry();
  const std::string path = source_path("scenes/validation/hydrostatic_column.json");
  nlohmann::json j = nlohmann::json::parse(read_text(path));
  j["materials"]["unused_solid"] = {
      {"kind", "elastic"}, {"youngs_modulus", 1e5}, {"poisson_ratio", 0.3}, {"density", 1000}, {"in_pressure", false}};
  auto vectorised = build_system(load_scene(path, kinds));
  auto scalar = build_system(parse_scene(j, path, kinds));
  for (int s = 0; s < 20; ++s) vectorised->step(), scalar->step();
  const ParticleSet &a = vectorised->particles(), &b = scalar->particles();
  ASSERT_EQ(a.size(), b.size());
  std::map<ParticleId, std::size_t> by_id;
  for (std::size_t i = 0; i < b.size(); ++i) by_id[b.id[i]] = i;
  Real worst_pressure = 0, worst_position = 0, largest_pressure = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::size_t k = by_id.at(a.id[i]);
    worst_pressure = std::max(worst_pressure, std::abs(a.pressure[i] - b.pressure[k]));
    worst_position = std::max(worst_position, (a.position[i] - b.position[k]).norm());
    largest_pressure = std::max(largest_pressure, std::abs(a.pressure[i]));
  }
  std::printf("after 20 steps: pressure within %.2g Pa of %.0f Pa, positions within %.2g m\n", worst_pressure,
              largest_pressure, worst_position);
  EXPECT_LT(worst_pressure, 1e-9 * largest_pressure);
  EXPECT_LT(worst_position, 1e-12);
}

}  // namespace
}  // namespace sph::test
