// The SPH sums where materials differ. The density, against a direct sum over every particle
// and its mirror images: mass-weighted in a fluid-only scene (Muller 2003 eq. 3), a number
// density where a solid takes part in pressure (rho_i = m_i sum_j W_ij, Solenthaler and
// Pajarola 2008). The viscous force between two fluids of different viscosities: each pair
// takes their mean. Whichever pass computes them (the vectorised ones in AVX2 builds, the
// scalar ones otherwise), the sums must be those formulas.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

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

}  // namespace
}  // namespace sph::test
