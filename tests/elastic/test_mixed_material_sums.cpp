// The SPH sums where materials differ. The density, against a direct sum over every particle
// and its mirror images: mass-weighted in a fluid-only scene (Muller 2003 eq. 3), a number
// density where a solid takes part in pressure (rho_i = m_i sum_j W_ij, Solenthaler and
// Pajarola 2008). The viscous force between two fluids of different viscosities: each pair
// takes their mean. Whichever pass computes them (the vectorised ones in AVX2 builds, the
// scalar ones otherwise), the sums must be those formulas.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "common/kernels.h"
#include "elastic_helpers.h"

namespace sph::test {
namespace {

// Water filling the bottom of a mirror-walled box, a jelly block beside it touching the
// floor and a wall (both jittered, so no distance sits on a lattice value, and every
// particle inside the box: the images are those of particles on the domain side);
// `with_jelly` false leaves the water alone.
nlohmann::json pool_scene(bool with_jelly) {
  nlohmann::json j = {
      {"name", "density_check"},
      {"units", {{"length", "m"}, {"sim_scale", 1}}},
      {"solver",
       {{"dt", 1e-4}, {"steps", 1}, {"gravity", {0, 0, -9.81}}, {"smoothing_radius", 0.02},
        {"particle_radius", 0.005}}},
      {"domain", {{"min", {0, 0, 0}}, {"max", {0.1, 0.08, 0.1}}, {"mirror", true}}},
      {"materials",
       {{"water", {{"kind", "fluid"}, {"rest_density", 1000}, {"stiffness", 400}, {"viscosity", 0.5}}},
        {"jelly", {{"kind", "elastic"}, {"youngs_modulus", 1e5}, {"poisson_ratio", 0.3}, {"density", 800}}}}},
      {"bodies",
       {{{"name", "pool"},
         {"material", "water"},
         {"spacing", 0.01},
         {"jitter", 0.2},
         {"shape", {{"type", "box"}, {"min", {0, 0, 0}}, {"max", {0.06, 0.08, 0.04}}}}}}}};
  if (with_jelly)
    j["bodies"].push_back({{"name", "cube"},
                           {"material", "jelly"},
                           {"spacing", 0.01},
                           {"jitter", 0.2},
                           {"shape", {{"type", "box"}, {"min", {0.0645, 0, 0}}, {"max", {0.0995, 0.04, 0.04}}}}});
  return j;
}

// sum_j weight_j W(|x_i - x_j|) over every particle j (i included) and over the mirror image
// of every j across each of the box's six faces.
Real direct_density(const System& system, Index i, bool number_density) {
  const ParticleSet& p = system.particles();
  const Real h = system.smoothing_radius();
  const Poly6Kernel poly6(h);
  const Vec3 lo = system.scene().domain.min, hi = system.scene().domain.max;
  const Vec3& xi = p.position[i];
  Real rho = 0;
  for (Index j = 0; j < static_cast<Index>(p.size()); ++j) {
    const Real weight = number_density ? p.mass[i] : p.mass[j];
    rho += weight * poly6.value_r2((xi - p.position[j]).squaredNorm());
    for (int a = 0; a < 3; ++a)
      for (const Real face : {lo[a], hi[a]}) {
        Vec3 image = p.position[j];
        image[a] = 2 * face - image[a];
        rho += weight * poly6.value_r2((xi - image).squaredNorm());
      }
  }
  return rho;
}

void expect_direct_densities(const nlohmann::json& scene, bool number_density) {
  std::unique_ptr<System> system = make_system(scene);  // builds the lists and the densities
  const ParticleSet& p = system->particles();
  ASSERT_GT(p.size(), 100u);
  Real worst = 0;
  for (Index i = 0; i < static_cast<Index>(p.size()); ++i) {
    const Real expected = direct_density(*system, i, number_density);
    ASSERT_GT(expected, 0);
    worst = std::max(worst, std::abs(p.density[i] - expected) / expected);
  }
  // Only the order of the sums differs: a few ulps per term.
  EXPECT_LT(worst, 1e-12);
}

TEST(Density, FluidOnlyIsTheMassWeightedSumWithMirrorImages) { expect_direct_densities(pool_scene(false), false); }

TEST(Density, WithASolidInPressureIsTheNumberDensityWithMirrorImages) {
  const nlohmann::json scene = pool_scene(true);
  // The heavier water next to the lighter jelly: the mass-weighted sum differs by up to 2%
  // here (measured), far beyond the bound, so this tells the two apart.
  expect_direct_densities(scene, true);
}

// Two blocks of fluid side by side, sliding past each other along y at +-0.5 m/s, no gravity,
// walls far away; the left block's viscosity mu_left, the right one's mu_right.
nlohmann::json shear_scene(Real mu_left, Real mu_right) {
  auto fluid = [](Real mu) {
    return nlohmann::json{{"kind", "fluid"}, {"rest_density", 1000}, {"stiffness", 50}, {"viscosity", mu}};
  };
  auto block = [](const char* name, const char* material, Real x0, Real vy) {
    return nlohmann::json{{"name", name},
                          {"material", material},
                          {"spacing", 0.01},
                          {"jitter", 0.2},
                          {"velocity", {0, vy, 0}},
                          {"shape", {{"type", "box"}, {"min", {x0, 0, 0}}, {"max", {x0 + 0.05, 0.06, 0.05}}}}};
  };
  return {{"name", "shear"},
          {"units", {{"length", "m"}, {"sim_scale", 1}}},
          {"solver",
           {{"dt", 1e-4}, {"steps", 1}, {"gravity", {0, 0, 0}}, {"smoothing_radius", 0.02},
            {"particle_radius", 0.005}}},
          {"domain", {{"min", {-1, -1, -1}}, {"max", {1, 1, 1}}, {"mirror", false}}},
          {"materials", {{"left", fluid(mu_left)}, {"right", fluid(mu_right)}}},
          {"bodies", {block("a", "left", 0, 0.5), block("b", "right", 0.05, -0.5)}}};
}

// Each block moves as one, so only pairs across the two blocks have a relative velocity, and
// with pair means their viscosity is (mu_left + mu_right) / 2 whatever the two are: the first
// step's accelerations equal those of the scene with that mean for both blocks (one
// viscosity, the other pass), to the bit, as the mean of 0.5 and 5 is exactly 2.75.
TEST(Viscosity, EachPairTakesTheMeanOfTwoMaterialsViscosities) {
  std::unique_ptr<System> mixed = make_system(shear_scene(0.5, 5.0));
  std::unique_ptr<System> mean = make_system(shear_scene(2.75, 2.75));
  mixed->step();
  mean->step();
  const ParticleSet &a = mixed->particles(), &b = mean->particles();
  ASSERT_EQ(a.size(), b.size());
  Real shear = 0;  // the largest y acceleration: the viscous drag across the blocks
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.id[i], b.id[i]);
    EXPECT_EQ(a.acceleration[i], b.acceleration[i]) << "particle " << a.id[i];
    shear = std::max(shear, std::abs(a.acceleration[i].y()));
  }
  EXPECT_GT(shear, 1.0);  // the drag is there (m/s^2)
  // A mistake that kept one viscosity per particle would differ: the right block's own value.
  std::unique_ptr<System> own = make_system(shear_scene(5.0, 5.0));
  own->step();
  Real differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    differ = std::max(differ, (a.acceleration[i] - own->particles().acceleration[i]).norm());
  EXPECT_GT(differ, 0.1 * shear);
}

// Two jittered jelly cubes in pressure, the second pushed half a spacing into the first, no
// gravity, walls far away. A stiff pressure (pressure_stiffness) on a very soft solid
// (E = 1 Pa): at the first step the elastic forces are round-off, the pressure's are not.
nlohmann::json pressed_cubes_scene() {
  auto cube = [](const char* name, Real x0) {
    return nlohmann::json{{"name", name},
                          {"material", "jelly"},
                          {"spacing", 0.01},
                          {"jitter", 0.2},
                          {"shape", {{"type", "box"}, {"min", {x0, 0, 0}}, {"max", {x0 + 0.06, 0.06, 0.06}}}}};
  };
  return {{"name", "pressed_cubes"},
          {"units", {{"length", "m"}, {"sim_scale", 1}}},
          {"solver",
           {{"dt", 1e-5}, {"steps", 1}, {"gravity", {0, 0, 0}}, {"smoothing_radius", 0.02},
            {"particle_radius", 0.005}}},
          {"domain", {{"min", {-1, -1, -1}}, {"max", {1, 1, 1}}, {"mirror", false}}},
          {"materials",
           {{"jelly",
             {{"kind", "elastic"}, {"youngs_modulus", 1.0}, {"poisson_ratio", 0.3}, {"density", 1000},
              {"in_pressure", true}, {"pressure_stiffness", 400}}}}},
          {"bodies", {cube("a", 0), cube("b", 0.055)}}};
}

// A solid's pressure is clamped at zero, so it pushes only where compressed; the force pass
// leaves out the rows with zero pressure all round (System::pressure_free_row). Every
// particle's first acceleration must still be the pressure term summed over all pairs,
// a_i = 1/rho_i sum_j (m_j / rho_j) (-(p_i + p_j)) grad W_spiky (Muller 2003 eq. 10 without
// the 1/2, as the passes), with rho the number density: also beside a compressed neighbour
// where its own pressure is zero, and zero where no pressure is near (to the round-off of the
// elastic forces, the only other force here).
TEST(SolidPressure, PushesOnlyWhereCompressedAsTheDirectSum) {
  std::unique_ptr<System> system = make_system(pressed_cubes_scene());
  const ParticleSet& p = system->particles();
  const Index n = static_cast<Index>(p.size());
  const Real h = system->smoothing_radius();
  const SpikyKernel spiky(h);
  const MaterialInfo& jelly = system->materials().front();
  std::vector<Real> rho(n), pressure(n);
  for (Index i = 0; i < n; ++i) {
    rho[i] = direct_density(*system, i, true);
    pressure[i] = std::max<Real>(0, jelly.stiffness * (rho[i] - jelly.rest_density));
  }
  std::vector<Vec3> expected(n, Vec3::Zero());
  std::vector<bool> pressure_near(n, false);  // i's or a neighbour's pressure is not zero
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j) {
      const Vec3 rij = p.position[i] - p.position[j];
      const Real r = rij.norm();
      if (j == i || r >= h) continue;
      expected[i] -= p.mass[j] / rho[j] * (pressure[i] + pressure[j]) * spiky.gradient(rij, r) / rho[i];
      pressure_near[i] = pressure_near[i] || pressure[i] > 0 || pressure[j] > 0;
    }
  // The first step renumbers the particles in cell order: match them by id.
  std::map<ParticleId, Index> before;
  for (Index i = 0; i < n; ++i) before[p.id[i]] = i;
  system->step();
  Real largest = 0;
  for (const Vec3& a : expected) largest = std::max(largest, a.norm());
  ASSERT_GT(largest, 1.0);  // m/s^2: the cubes push each other apart
  int quiet = 0, pushed_by_neighbours = 0;
  for (Index k = 0; k < n; ++k) {
    const Index i = before.at(p.id[k]);
    EXPECT_LT((p.acceleration[k] - expected[i]).norm(), 1e-9 * largest) << "particle " << p.id[k];
    quiet += !pressure_near[i];
    pushed_by_neighbours += pressure[i] == 0 && expected[i].norm() > 0.05 * largest;
  }
  // Both kinds of rows are there: with zero pressure all round, and pushed only by others.
  EXPECT_GT(quiet, 20);
  EXPECT_GT(pushed_by_neighbours, 5);
}

}  // namespace
}  // namespace sph::test
