// Quality presets ("quality" in a scene, common/quality.h): a preset fills the spacing scale,
// the step policy and each kind's registered defaults, and only where the scene is silent.
#include <gtest/gtest.h>

#include "common/quality.h"
#include "common/scene_parse.h"

namespace sph {
namespace {

using nlohmann::json;

// A fluid-like kind with a "neighbours" field and quality defaults for it.
MaterialRegistry kinds_with_quality() {
  Schema s;
  FieldSpec density;
  density.name = "rest_density", density.default_value = 1000, density.min = 0, density.min_exclusive = true;
  FieldSpec cap;
  cap.name = "neighbours", cap.type = FieldType::Integer, cap.default_value = 20, cap.min = 1;
  s.field(density).field(cap);
  MaterialRegistry reg;
  reg.add("blob", s);
  reg.add_quality_defaults("blob", "interactive", {{"neighbours", 12}});
  reg.add_quality_defaults("blob", "accurate", {{"neighbours", 32}});
  return reg;
}

json scene(const std::string& quality) {
  json j = json::parse(R"({"solver": {"steps": 10, "dt": 0.001, "smoothing_radius": 0.04, "particle_radius": 0.01},
    "domain": {"min": [0,0,0], "max": [1,1,1]},
    "materials": {"a": {"kind": "blob"}, "b": {"kind": "blob", "neighbours": 7}},
    "bodies": [{"material": "a", "spacing": 0.02, "shape": {"type": "box", "min": [0.1,0.1,0.1], "max": [0.3,0.3,0.3]}}],
    "emitters": [{"material": "a", "position": [0.5,0.5,0.5], "rate": 100, "speed": 1, "spacing": 0.02}]})");
  if (!quality.empty()) j["quality"] = quality;
  return j;
}

TEST(QualityPreset, FillsSpacingStepPolicyAndKindDefaults) {
  const MaterialRegistry kinds = kinds_with_quality();
  const Scene plain = parse_scene(scene(""), "s.json", kinds);
  EXPECT_FALSE(plain.solver.adaptive_dt);
  EXPECT_EQ(plain.solver.spacing_scale, 1.0);
  EXPECT_FALSE(plain.solver.single_precision_forces);
  const Scene s = parse_scene(scene("interactive"), "s.json", kinds);
  const QualityLevel& level = *find_quality_level("interactive");
  EXPECT_TRUE(s.solver.adaptive_dt);
  EXPECT_TRUE(s.solver.single_precision_forces);  // interactive's floats; the others keep double
  EXPECT_FALSE(parse_scene(scene("balanced"), "s.json", kinds).solver.single_precision_forces);
  EXPECT_FALSE(parse_scene(scene("accurate"), "s.json", kinds).solver.single_precision_forces);
  EXPECT_EQ(s.solver.courant, level.courant);
  EXPECT_EQ(s.solver.spacing_scale, level.spacing_scale);
  // Every lattice length follows the scale, so each particle keeps its neighbours in h.
  EXPECT_DOUBLE_EQ(s.bodies[0].spacing, 0.02 * level.spacing_scale);
  EXPECT_DOUBLE_EQ(s.emitters[0].spacing, 0.02 * level.spacing_scale);
  EXPECT_DOUBLE_EQ(s.solver.smoothing_radius, 0.04 * level.spacing_scale);
  EXPECT_DOUBLE_EQ(s.solver.particle_radius, 0.01 * level.spacing_scale);
  EXPECT_EQ(s.materials[0].params["neighbours"], 12);  // the kind's default for the level
  EXPECT_EQ(s.materials[1].params["neighbours"], 7);   // the scene's own field wins
  // A level a kind registers nothing for leaves its defaults.
  EXPECT_EQ(parse_scene(scene("balanced"), "s.json", kinds).materials[0].params["neighbours"], 20);
}

TEST(QualityPreset, ExplicitFieldsAndSetOverridesWin) {
  const MaterialRegistry kinds = kinds_with_quality();
  json j = scene("accurate");
  j["solver"]["courant"] = 0.3;
  apply_set(j, "solver.dt_policy=fixed", "s.json");
  apply_set(j, "solver.spacing_scale=1", "s.json");
  apply_set(j, "solver.fluid_precision=\"single\"", "s.json");
  const Scene s = parse_scene(j, "s.json", kinds);
  EXPECT_TRUE(s.solver.single_precision_forces);
  EXPECT_EQ(s.solver.courant, 0.3);
  EXPECT_FALSE(s.solver.adaptive_dt);
  EXPECT_DOUBLE_EQ(s.bodies[0].spacing, 0.02);
  EXPECT_EQ(s.materials[0].params["neighbours"], 32);
}

TEST(QualityPreset, TheResolvedSceneReparsesToTheSameScene) {
  // scene.json records the preset's values and the unscaled spacings: reading it again must
  // not scale twice.
  const MaterialRegistry kinds = kinds_with_quality();
  const Scene a = parse_scene(scene("interactive"), "s.json", kinds);
  const Scene b = parse_scene(a.resolved, "s.json", kinds);
  EXPECT_EQ(b.bodies[0].spacing, a.bodies[0].spacing);
  EXPECT_EQ(b.solver.smoothing_radius, a.solver.smoothing_radius);
  EXPECT_EQ(b.solver.courant, a.solver.courant);
  EXPECT_EQ(b.materials[0].params, a.materials[0].params);
  EXPECT_EQ(a.resolved["quality"], "interactive");
  EXPECT_EQ(a.resolved["solver"]["dt_policy"], "adaptive");
}

TEST(QualityPreset, BadLevelsAndFixedParticleFilesAreRefused) {
  const MaterialRegistry kinds = kinds_with_quality();
  std::string what;
  try {
    parse_scene(scene("accurat"), "s.json", kinds);
  } catch (const InputError& e) {
    what = e.what();
  }
  EXPECT_NE(what.find("quality"), std::string::npos) << what;
  EXPECT_NE(what.find("accurate"), std::string::npos) << what;  // the choices, or the nearest
  json j = scene("interactive");
  j["bodies"][0].erase("shape");
  j["bodies"][0]["particle_file"] = std::string(SPH_SOURCE_DIR) + "/tests/scenes/extremes/coincident_cluster.csv";
  what.clear();
  try {
    parse_scene(j, "s.json", kinds);
  } catch (const InputError& e) {
    what = e.what();
  }
  EXPECT_NE(what.find("solver.spacing_scale: expected 1 with a particle-file body"), std::string::npos) << what;
}

}  // namespace
}  // namespace sph
