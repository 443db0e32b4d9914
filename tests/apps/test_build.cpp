// Building a system from a scene: lattice fill, regions, fixed sets, handles, particle files,
// masses, and the particle budget.
#include <gtest/gtest.h>

#include <fstream>

#include "cli_helpers.h"
#include "common/scene_parse.h"
#include "runner/build.h"

namespace sph::test {
namespace {

nlohmann::json base_scene() {
  return nlohmann::json::parse(R"({
    "name": "build_test",
    "units": {"length": "m", "sim_scale": 1},
    "solver": {"dt": 0.0005, "steps": 10, "smoothing_radius": 0.04, "particle_radius": 0.005},
    "domain": {"min": [0, 0, 0], "max": [0.4, 0.4, 0.4], "wall_stiffness": 100000, "wall_damping": 300},
    "materials": {"water": {"kind": "fluid", "rest_density": 1000, "stiffness": 100},
                  "oil": {"kind": "fluid", "rest_density": 800, "stiffness": 100}},
    "bodies": [{"material": "water", "spacing": 0.02,
                "shape": {"type": "box", "min": [0, 0, 0], "max": [0.2, 0.2, 0.2]}}]
  })");
}

TEST(Build, LatticeFillsAtRestDensityInTheInterior) {
  const auto s = build_system(parse_scene(base_scene(), "t.json", default_material_registry()));
  const ParticleSet& p = s->particles();
  ASSERT_EQ(p.size(), 1000u);  // 10 x 10 x 10 cell centres
  // The initial densities are computed at build time. Interior particles (full support) sit
  // at rest density, and so, thanks to the mirror walls, do particles against one wall (the
  // floor here: the block's other faces are free surfaces inside the domain). Edges and
  // corners, which would need images of images, are left out of the check.
  const Real h = 0.04;
  std::size_t checked = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3& x = p.position[i];
    const bool interior_xy = x.x() > h && x.x() < 0.2 - h && x.y() > h && x.y() < 0.2 - h;
    if (interior_xy && x.z() < 0.2 - h) {
      EXPECT_NEAR(p.density[i], 1000, 1e-9) << "particle at " << x.transpose();
      ++checked;
    }
  }
  EXPECT_EQ(checked, 6u * 6u * 8u);
  // Ids are unique and in order.
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_EQ(p.id[i], static_cast<ParticleId>(i));
}

TEST(Build, RegionsSwitchMaterialsInOrderAndMassesFollow) {
  auto j = base_scene();
  j["regions"] = nlohmann::json::parse(R"([
    {"material": "oil", "shape": {"type": "box", "min": [0, 0, 0], "max": [0.1, 0.2, 0.2]}},
    {"material": "water", "shape": {"type": "box", "min": [0, 0, 0], "max": [0.05, 0.2, 0.2]}}])");
  const auto s = build_system(parse_scene(j, "t.json", default_material_registry()));
  const ParticleSet& p = s->particles();
  const int oil = s->scene().material_index("oil"), water = s->scene().material_index("water");
  std::size_t oil_count = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Real x = p.position[i].x();
    const int expected = (x > 0.05 && x <= 0.1) ? oil : water;  // the later region wins
    EXPECT_EQ(p.material[i], expected) << x;
    oil_count += p.material[i] == oil;
    // Mass scales with the material's rest density at the same spacing.
    if (p.material[i] == oil) {
      EXPECT_NEAR(p.mass[i] / p.mass[0], 0.8, 1e-12);
    }
  }
  // Cell centres at x = 0.01, 0.03, ...: oil keeps x = 0.07 and 0.09 (two slabs of 100).
  EXPECT_EQ(oil_count, 200u);
}

TEST(Build, FixedParticlesStayAndHandlesFollowTheirPath) {
  auto j = base_scene();
  j["fixed"] = nlohmann::json::parse(R"([{"shape": {"type": "box", "min": [0, 0, 0], "max": [0.2, 0.2, 0.02]}}])");
  j["handles"] = nlohmann::json::parse(R"([{"name": "grip", "shape": {"type": "box", "min": [0, 0, 0.18], "max": [0.2, 0.2, 0.2]},
      "path": [{"time": 0, "offset": [0, 0, 0]}, {"time": 0.01, "offset": [0, 0, 0.01]}]}])");
  auto s = build_system(parse_scene(j, "t.json", default_material_registry()));
  const ParticleSet start = s->particles();  // ids equal start indices here
  for (int k = 0; k < 10; ++k) s->step();    // t = 0.005: half way along the path
  const ParticleSet& p = s->particles();    // the step may reorder particles: match by id
  std::size_t fixed = 0, held = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3& x0 = start.position[p.id[i]];
    if (x0.z() < 0.02) {
      EXPECT_EQ(p.position[i], x0);
      ++fixed;
    } else if (x0.z() > 0.18) {
      EXPECT_NEAR((p.position[i] - x0 - Vec3(0, 0, 0.005)).norm(), 0, 1e-12);
      EXPECT_NEAR(p.velocity_eval[i].z(), 1.0, 1e-12);  // 0.01 m in 0.01 s
      ++held;
    }
  }
  EXPECT_EQ(fixed, 100u);
  EXPECT_EQ(held, 100u);
}

TEST(Build, ParticleFileBodyWithPerParticleMaterialsAndAttributes) {
  TempDir dir("pfile");
  const auto csv = dir.path / "points.csv";
  std::ofstream(csv) << "x,y,z,material,temperature\n0.1,0.1,0.1,oil,20\n0.12,0.1,0.1,water,21.5\n";
  auto j = base_scene();
  j["bodies"] = nlohmann::json::array({{{"material", "water"}, {"spacing", 0.02}, {"particle_file", csv.string()}}});
  const auto s = build_system(parse_scene(j, (dir.path / "t.json").string(), default_material_registry()));
  const ParticleSet& p = s->particles();
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p.material[0], s->scene().material_index("oil"));
  EXPECT_EQ(p.material[1], s->scene().material_index("water"));
  ASSERT_TRUE(p.attributes.count("temperature"));
  EXPECT_EQ(p.attributes.at("temperature")[1], 21.5);
}

TEST(Build, ParticleBudgetRefusesBeforeAllocating) {
  auto j = base_scene();
  j["bodies"][0]["spacing"] = 0.00002;  // ~10^12 particles
  try {
    build_system(parse_scene(j, "t.json", default_material_registry()));
    FAIL() << "expected the particle budget to refuse the scene";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bodies.0.spacing"), std::string::npos) << e.what();
  }
  j["bodies"][0]["spacing"] = 0.02;
  EXPECT_THROW(build_system(parse_scene(j, "t.json", default_material_registry()), BuildOptions{999}), InputError);
  EXPECT_NO_THROW(build_system(parse_scene(j, "t.json", default_material_registry()), BuildOptions{1000}));
}

}  // namespace
}  // namespace sph::test

namespace sph::test {
namespace {

TEST(Colliders, FallingFluidFlowsAroundASphereWithoutEnteringIt) {
  auto j = base_scene();
  j["bodies"][0]["shape"] = {{"type", "box"}, {"min", {0.1, 0.1, 0.25}}, {"max", {0.3, 0.3, 0.35}}};
  j["colliders"] = nlohmann::json::parse(R"([{"type": "sphere", "center": [0.2, 0.2, 0.12], "radius": 0.06,
                                              "friction": 0.2, "stiffness": 1000000, "damping": 1000}])");
  auto s = build_system(parse_scene(j, "t.json", default_material_registry()));
  const Vec3 centre(0.2, 0.2, 0.12);
  Real closest = 1;
  for (int k = 0; k < 400; ++k) {  // 0.2 s: the block falls 0.13 m onto the sphere and splits
    s->step();
    for (const auto& x : s->particles().position) closest = std::min(closest, (x - centre).norm());
  }
  // The penalty contact acts within 2 particle radii (0.01 m) of the surface; particles may
  // sink into that shell but never reach the solid.
  EXPECT_GT(closest, 0.06);
  Real lowest = 1;
  for (const auto& x : s->particles().position) lowest = std::min(lowest, x.z());
  EXPECT_LT(lowest, 0.06) << "the fluid should have flowed past the sphere to the floor";
}

}  // namespace
}  // namespace sph::test
