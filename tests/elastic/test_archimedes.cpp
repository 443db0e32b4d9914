// Fluid-solid coupling against Archimedes: the SPH pressure of the water holds a light jelly
// cube at the depth its weight asks, and carries all but (rho_s - rho_f) g V of a heavy one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <functional>

#include "elastic_helpers.h"
#include "common/scene_parse.h"
#include "runner/build.h"

namespace sph::test {
namespace {

struct Pool {
  std::unique_ptr<System> system;
  std::int32_t jelly = -1;
  Real spacing = 0, cube_height = 0, rho_fluid = 1000, rho_solid = 0, dt = 0;
  long steps = 0;
};

Pool make_pool(const std::string& scene_file, const std::function<void(Scene&)>& edit = {}) {
  Scene scene = load_scene(source_path(scene_file), default_material_registry());
  if (edit) edit(scene);
  Pool pool;
  pool.system = build_system(scene);
  pool.jelly = scene.material_index("jelly");
  pool.spacing = scene.bodies[1].spacing;
  const auto& box = scene.bodies[1].shape;
  pool.cube_height = box->max.z() - box->min.z();  // scene units = metres here (sim_scale 1)
  pool.rho_solid = pool.system->materials()[pool.jelly].rest_density;
  pool.rho_fluid = pool.system->materials()[scene.material_index("water")].rest_density;
  pool.dt = scene.solver.dt;
  pool.steps = static_cast<long>(std::lround(*scene.solver.duration / scene.solver.dt));
  return pool;
}

// The cube's centroid and the free surface away from it (more than 2 h, where the cube does
// not bend it): half a spacing above the top layer of water (its 99th percentile of heights).
struct Levels {
  Vec3 centroid = Vec3::Zero();
  Real surface = 0;
};
Levels levels(const Pool& pool) {
  const ParticleSet& p = pool.system->particles();
  Levels out;
  long cube = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.material[i] == pool.jelly) out.centroid += p.position[i], ++cube;
  out.centroid /= cube;
  std::vector<Real> z;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 d = p.position[i] - out.centroid;
    if (p.material[i] != pool.jelly && std::hypot(d.x(), d.y()) > 2 * pool.system->smoothing_radius())
      z.push_back(p.position[i].z());
  }
  std::nth_element(z.begin(), z.begin() + z.size() * 99 / 100, z.end());
  out.surface = z[z.size() * 99 / 100] + 0.5 * pool.spacing;
  return out;
}

// A cube lighter than water floats with the fraction rho_s / rho_f of its height below the
// free surface (Archimedes); the issue asks for the depth within one particle spacing.
TEST(Archimedes, ALightCubeFloatsAtTheDepthItsWeightAsks) {
  Pool pool = make_pool("tests/scenes/archimedes/floating_cube.json");
  System& system = *pool.system;
  Real depth_sum = 0;
  long samples = 0;
  const long from = pool.steps - static_cast<long>(0.3 / pool.dt);  // the last 0.3 s, after the bobbing
  for (long s = 0; s < pool.steps; ++s) {
    system.step();
    if (s < from || s % 10 != 0) continue;
    const Levels at = levels(pool);
    ASSERT_TRUE(at.centroid.allFinite());
    const Real bottom = at.centroid.z() - 0.5 * pool.cube_height;
    depth_sum += at.surface - bottom;
    ++samples;
  }
  const Real depth = depth_sum / samples, expected = pool.rho_solid / pool.rho_fluid * pool.cube_height;
  std::printf("floating cube: submerged %.4f m, Archimedes %.4f m (%+.2f spacings)\n", depth, expected,
              (depth - expected) / pool.spacing);
  EXPECT_NEAR(depth, expected, pool.spacing);
}

// A cube heavier than water held under water by a handle on its top layer, as on a spring
// balance: the handle carries the rest of the cube's weight less the buoyancy of all of it,
// m_free g - rho_f g V (V = m / rho_s); the issue asks for 5% on the apparent weight.
TEST(Archimedes, AHeavyCubeOnABalanceWeighsItsWeightLessItsBuoyancy) {
  Pool pool = make_pool("tests/scenes/archimedes/hanging_cube.json");
  System& system = *pool.system;
  const ParticleSet& p = system.particles();
  Real mass = 0, free_mass = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.material[i] != pool.jelly) continue;
    mass += p.mass[i];
    if (system.handle_of()[i] < 0) free_mass += p.mass[i];
  }
  const Real g = 9.81, volume = mass / pool.rho_solid;
  Real load_sum = 0;
  long samples = 0;
  const long from = pool.steps - static_cast<long>(0.4 / pool.dt);  // 20 periods of the pool's sloshing
  for (long s = 0; s < pool.steps; ++s) {
    system.step();
    if (s < from || s % 10 != 0) continue;
    load_sum += -system.handle_load(0).z();  // what the balance reads, downward
    ++samples;
  }
  const Real load = load_sum / samples, expected = (free_mass - pool.rho_fluid * volume) * g;
  std::printf("cube on a balance: %.4f N, m_free g - rho_f g V %.4f N (%+.1f%%); weight %.4f N, buoyancy %.4f N\n", load,
              expected, 100 * (load / expected - 1), mass * g, pool.rho_fluid * g * volume);
  EXPECT_NEAR(load, expected, 0.05 * expected);
}

// What the floor carries of a heavy cube resting on it (N), averaged over the last 0.3 s,
// and the value with its bottom sealed to the floor, W + rho_f g d_top A (d_top: depth of its
// top). The wet value, with water under it, is (rho_s - rho_f) g V.
struct FloorLoad {
  Real reaction = 0, wet = 0, sealed = 0;
};
FloorLoad floor_load(Pool& pool) {
  System& system = *pool.system;
  const ParticleSet& p = system.particles();
  Real mass = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.material[i] == pool.jelly) mass += p.mass[i];
  const Real g = 9.81, volume = mass / pool.rho_solid, area = volume / pool.cube_height;
  Real reaction_sum = 0, sealed_sum = 0;
  long samples = 0;
  const long from = pool.steps - static_cast<long>(0.3 / pool.dt);
  for (long s = 0; s < pool.steps; ++s) {
    system.step();
    if (s < from || s % 10 != 0) continue;
    reaction_sum += -system.collider_load(0, pool.jelly).z();  // the floor pushes the cube up
    const Levels at = levels(pool);
    sealed_sum += mass * g + pool.rho_fluid * g * (at.surface - (at.centroid.z() + 0.5 * pool.cube_height)) * area;
    ++samples;
  }
  FloorLoad out;
  out.reaction = reaction_sum / samples;
  out.wet = (pool.rho_solid - pool.rho_fluid) * g * volume;
  out.sealed = sealed_sum / samples;
  std::printf("cube on the floor: reaction %.4f N; wet bottom %.4f N (%+.1f%%), sealed bottom %.4f N\n", out.reaction,
              out.wet, 100 * (out.reaction / out.wet - 1), out.sealed);
  return out;
}

// On a smooth floor plane no water particle fits under the resting cube, so its bottom is
// dry: the floor carries more than the wet value and less than the sealed one.
TEST(Archimedes, AHeavyCubeOnTheFloorWithADryBottomIsBetweenTheWetAndSealedLimits) {
  Pool pool = make_pool("tests/scenes/archimedes/sinking_cube.json");
  const FloorLoad load = floor_load(pool);
  EXPECT_GT(load.reaction, load.wet);
  EXPECT_LT(load.reaction, load.sealed);
}

// On a rough floor whose asperities are one smoothing radius tall, water fills the gap
// beneath the cube and wets its bottom: the floor carries its weight less its buoyancy,
// (rho_s - rho_f) g V, within the 5%.
TEST(Archimedes, AHeavyCubeOnARoughFloorPressesWithItsWeightLessItsBuoyancy) {
  Pool pool = make_pool("tests/scenes/archimedes/sinking_cube.json", [](Scene& scene) {
    scene.colliders[0].roughness = scene.solver.smoothing_radius / scene.units.sim_scale;  // h, scene units
  });
  const FloorLoad load = floor_load(pool);
  EXPECT_NEAR(load.reaction, load.wet, 0.05 * load.wet);
}

}  // namespace
}  // namespace sph::test
