#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/scene_parse.h"

namespace sph {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// The test's stand-in for the fluid kind (the real one lives in fluids/).
MaterialRegistry test_kinds() {
  auto positive = [](const std::string& name, double def) {
    FieldSpec f;
    f.name = name, f.default_value = def, f.min = 0, f.min_exclusive = true;
    return f;
  };
  FieldSpec visc;
  visc.name = "viscosity", visc.default_value = 0.2, visc.min = 0;
  Schema fluid;
  fluid.field(positive("rest_density", 1000)).field(positive("stiffness", 3)).field(visc);
  MaterialRegistry reg;
  reg.add("fluid", fluid);
  return reg;
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag) {
    path = fs::temp_directory_path() / ("sph_test_scene_" + tag + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path);
    fs::create_directories(path / "meshes");
  }
  ~TempDir() { fs::remove_all(path); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path / name) << text;
    return (path / name).string();
  }
};

const char* kCubeObj =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
    "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";

// A scene using every section.
const char* kFullScene = R"({
  "name": "everything",
  "description": "uses every section of the format",
  "units": {"length": "mm", "sim_scale": 0.004},
  "solver": {"dt": 0.0005, "gravity": [0, 0, -9.81], "smoothing_radius": 0.01, "particle_radius": 0.004,
             "duration": 2.5, "acceleration_limit": 200, "point_gravity": {"center": [10, 10, 10], "strength": 5},
             "seed": 7},
  "domain": {"min": [0, 0, 0], "max": [40, 20, 30], "wall_stiffness": 10000, "wall_damping": 100,
             "floor_slope": 0.1, "wall_motion": {"axis": "x", "side": "max", "amplitude": 2, "frequency": 0.5}},
  "materials": {"water": {"kind": "fluid", "viscosity": 0.35}, "oil": {"kind": "fluid", "rest_density": 900}},
  "bodies": [
    {"name": "column", "material": "water", "shape": {"type": "box", "min": [1, 1, 1], "max": [10, 10, 20]},
     "spacing": 0.5, "jitter": 0.1, "velocity": [1, 0, 0]},
    {"material": "oil", "shape": {"type": "sphere", "center": [20, 10, 15], "radius": 3}, "spacing": 0.5},
    {"material": "oil", "shape": {"type": "cylinder", "a": [30, 5, 2], "b": [30, 5, 8], "radius": 2}, "spacing": 0.5},
    {"material": "water", "shape": {"type": "mesh", "file": "meshes/cube.obj", "scale": 4, "offset": [30, 12, 20]},
     "spacing": 0.5},
    {"material": "water", "particle_file": "drops.csv", "spacing": 0.5}
  ],
  "regions": [{"shape": {"type": "capsule", "a": [2, 2, 2], "b": [5, 5, 5], "radius": 1}, "material": "oil"}],
  "fixed": [{"shape": {"type": "box", "min": [1, 1, 1], "max": [10, 10, 2]}}],
  "handles": [{"name": "grip", "shape": {"type": "sphere", "center": [20, 10, 18], "radius": 1},
               "path": [{"time": 0, "offset": [0, 0, 0]}, {"time": 1, "offset": [0, 0, 2]}]}],
  "colliders": [{"type": "plane", "point": [0, 0, 1], "normal": [0, 0, 2], "friction": 0.3},
                {"type": "box", "min": [15, 0, 0], "max": [16, 20, 5], "stiffness": 5000},
                {"type": "sphere", "center": [25, 10, 5], "radius": 2, "damping": 10},
                {"type": "capsule", "a": [5, 15, 20], "b": [15, 15, 20], "radius": 0.5}],
  "emitters": [{"material": "water", "position": [20, 10, 28], "direction": [0, 3, -4], "spread": 10, "rate": 400,
                "speed": 2, "spacing": 0.5, "start": 0.5, "stop": 2}],
  "drains": [{"shape": {"type": "box", "min": [38, 0, 0], "max": [40, 20, 2]}}],
  "probes": [{"name": "tip", "point": [5, 5, 19]}],
  "output": {"every": 20, "format": "both"}
})";

TEST(SceneParse, FullSceneReadsEveryField) {
  TempDir dir("full");
  dir.write("meshes/cube.obj", kCubeObj);
  dir.write("drops.csv", "x,y,z\n5,5,5\n");
  const std::string file = dir.write("scene.json", kFullScene);
  const Scene s = load_scene(file, test_kinds());

  EXPECT_EQ(s.name, "everything");
  EXPECT_EQ(s.source_path, file);
  EXPECT_EQ(s.units.length, "mm");
  EXPECT_EQ(s.units.sim_scale, 0.004);
  EXPECT_EQ(s.solver.dt, 0.0005);
  EXPECT_EQ(s.solver.gravity, Vec3(0, 0, -9.81));
  EXPECT_FALSE(s.solver.steps.has_value());
  EXPECT_EQ(s.solver.duration, 2.5);
  EXPECT_EQ(s.solver.acceleration_limit, 200);
  ASSERT_TRUE(s.solver.point_gravity.has_value());
  EXPECT_EQ(s.solver.point_gravity->center, Vec3(10, 10, 10));
  EXPECT_EQ(s.solver.point_gravity->strength, 5);
  EXPECT_EQ(s.solver.seed, 7u);
  EXPECT_EQ(s.domain.max, Vec3(40, 20, 30));
  EXPECT_EQ(s.domain.wall_stiffness, 10000);
  EXPECT_EQ(s.domain.floor_slope, 0.1);
  ASSERT_TRUE(s.domain.wall_motion.has_value());
  EXPECT_EQ(s.domain.wall_motion->axis, 0);
  EXPECT_TRUE(s.domain.wall_motion->max_side);
  EXPECT_EQ(s.domain.wall_motion->start_time, 0);  // default

  // Materials in name order, params with the kind's defaults filled in.
  ASSERT_EQ(s.materials.size(), 2u);
  EXPECT_EQ(s.materials[0].name, "oil");
  EXPECT_EQ(s.materials[1].name, "water");
  EXPECT_EQ(s.material_index("water"), 1);
  EXPECT_EQ(s.material_index("lava"), -1);
  EXPECT_EQ(s.materials[1].kind, "fluid");
  EXPECT_EQ(s.materials[1].params, (json{{"rest_density", 1000}, {"stiffness", 3}, {"viscosity", 0.35}}));
  EXPECT_EQ(s.materials[0].params["rest_density"], 900);

  ASSERT_EQ(s.bodies.size(), 5u);
  EXPECT_EQ(s.bodies[0].name, "column");
  EXPECT_EQ(s.bodies[1].name, "body1");
  EXPECT_EQ(s.bodies[0].jitter, 0.1);
  EXPECT_EQ(s.bodies[0].velocity, Vec3(1, 0, 0));
  EXPECT_EQ(s.bodies[1].shape->type, Shape::Type::Sphere);
  EXPECT_EQ(s.bodies[2].shape->type, Shape::Type::Cylinder);
  const Shape& mesh = *s.bodies[3].shape;
  EXPECT_EQ(mesh.type, Shape::Type::Mesh);
  EXPECT_EQ(mesh.mesh_path, (dir.path / "meshes" / "cube.obj").lexically_normal().string());
  EXPECT_EQ(mesh.bounds().lo, Vec3(30, 12, 20));
  EXPECT_EQ(mesh.bounds().hi, Vec3(34, 16, 24));
  EXPECT_TRUE(mesh.contains(Vec3(32, 14, 22)));
  EXPECT_FALSE(s.bodies[4].shape.has_value());
  EXPECT_EQ(s.bodies[4].particle_file, (dir.path / "drops.csv").lexically_normal().string());

  ASSERT_EQ(s.regions.size(), 1u);
  EXPECT_EQ(s.regions[0].shape.type, Shape::Type::Capsule);
  EXPECT_EQ(s.regions[0].material, "oil");
  ASSERT_EQ(s.fixed.size(), 1u);
  ASSERT_EQ(s.handles.size(), 1u);
  EXPECT_EQ(s.handles[0].name, "grip");
  ASSERT_EQ(s.handles[0].path.size(), 2u);
  EXPECT_EQ(s.handles[0].path[1].offset, Vec3(0, 0, 2));

  ASSERT_EQ(s.colliders.size(), 4u);
  EXPECT_EQ(s.colliders[0].type, ColliderDesc::Type::Plane);
  EXPECT_EQ(s.colliders[0].normal, Vec3(0, 0, 1));  // normalised
  EXPECT_EQ(s.colliders[0].friction, 0.3);
  EXPECT_FALSE(s.colliders[0].stiffness.has_value());
  EXPECT_EQ(s.colliders[1].stiffness, 5000);
  EXPECT_EQ(s.colliders[2].damping, 10);
  EXPECT_EQ(s.colliders[3].type, ColliderDesc::Type::Capsule);

  ASSERT_EQ(s.emitters.size(), 1u);
  EXPECT_TRUE(s.emitters[0].direction.isApprox(Vec3(0, 0.6, -0.8)));
  EXPECT_EQ(s.emitters[0].stop, 2);
  EXPECT_EQ(s.drains.size(), 1u);
  ASSERT_EQ(s.probes.size(), 1u);
  EXPECT_EQ(s.probes[0].point, Vec3(5, 5, 19));
  EXPECT_EQ(s.output.every, 20);
  EXPECT_EQ(s.output.format, "both");
}

TEST(SceneParse, ResolvedSceneRoundTrips) {
  TempDir dir("roundtrip");
  dir.write("meshes/cube.obj", kCubeObj);
  dir.write("drops.csv", "x,y,z\n5,5,5\n");
  const Scene a = load_scene(dir.write("scene.json", kFullScene), test_kinds());
  // Defaults are in `resolved`, and file paths are absolute.
  EXPECT_EQ(a.resolved["solver"]["smoothing_radius"], 0.01);
  EXPECT_EQ(a.resolved["output"]["every"], 20);
  EXPECT_EQ(a.resolved["materials"]["water"]["kind"], "fluid");
  EXPECT_EQ(a.resolved["materials"]["water"]["rest_density"], 1000);
  EXPECT_EQ(a.resolved["bodies"][1]["name"], "body1");
  EXPECT_EQ(a.resolved["bodies"][1]["jitter"], 0.0);
  EXPECT_TRUE(fs::path(a.resolved["bodies"][3]["shape"]["file"].get<std::string>()).is_absolute());

  // Written out elsewhere (like DIR/scene.json) and read back: the same scene.
  TempDir out("roundtrip_out");
  const std::string copy = out.write("scene.json", a.resolved.dump(2));
  const Scene b = load_scene(copy, test_kinds());
  EXPECT_EQ(b.resolved, a.resolved);
  EXPECT_EQ(b.name, a.name);
  EXPECT_EQ(b.bodies.size(), a.bodies.size());
  EXPECT_EQ(b.bodies[3].shape->mesh_path, a.bodies[3].shape->mesh_path);
  EXPECT_EQ(b.bodies[4].particle_file, a.bodies[4].particle_file);
  EXPECT_EQ(b.materials[1].params, a.materials[1].params);
  EXPECT_EQ(b.colliders[0].normal, a.colliders[0].normal);
  EXPECT_EQ(b.emitters[0].direction, a.emitters[0].direction);
}

TEST(SceneParse, MinimalSceneGetsDefaultsAndItsFileNameAsName) {
  TempDir dir("minimal");
  const std::string file = dir.write("tiny_tank.json", R"({"solver": {"steps": 0}, "domain": {"min": [0,0,0], "max": [1,1,1]}})");
  const Scene s = load_scene(file, test_kinds());
  EXPECT_EQ(s.name, "tiny_tank");
  EXPECT_EQ(s.solver.steps, 0);
  EXPECT_EQ(s.solver.dt, 0.001);
  EXPECT_EQ(s.solver.gravity, Vec3(0, 0, -9.8));
  EXPECT_EQ(s.domain.wall_stiffness, 20000);
  EXPECT_EQ(s.domain.wall_damping, 256);
  EXPECT_EQ(s.output.every, 10);
  EXPECT_EQ(s.output.format, "vtp");
  EXPECT_TRUE(s.bodies.empty());
  EXPECT_EQ(s.resolved["name"], "tiny_tank");
}

TEST(SceneParse, EmitterOnlySceneIsValid) {
  const json j = json::parse(R"({"solver": {"steps": 10}, "domain": {"min": [0,0,0], "max": [1,1,1]},
    "materials": {"water": {"kind": "fluid"}},
    "emitters": [{"material": "water", "position": [0.5,0.5,0.5], "rate": 100, "speed": 1, "spacing": 0.02}]})");
  const Scene s = parse_scene(j, "", test_kinds());
  EXPECT_EQ(s.name, "scene");
  EXPECT_TRUE(s.bodies.empty());
  EXPECT_EQ(s.emitters.size(), 1u);
  EXPECT_EQ(s.emitters[0].direction, Vec3(1, 0, 0));
}

TEST(SceneParse, UnknownKindListsTheRegisteredKinds) {
  const json j = json::parse(R"({"solver": {"steps": 1}, "domain": {"min": [0,0,0], "max": [1,1,1]},
    "materials": {"rubber": {"kind": "fluids"}}})");
  EXPECT_EQ(error_of([&] { parse_scene(j, "s.json", test_kinds()); }),
            "s.json: materials.rubber.kind: unknown material kind 'fluids'; registered kinds: 'fluid'; did you mean "
            "'fluid'?");
}

TEST(SceneParse, SyntaxErrorsGiveLineAndColumn) {
  EXPECT_EQ(error_of([] { parse_json_text("{\n  \"a\": 1,\n  \"b\" 2\n}", "x.json"); }).substr(0, 31),
            "x.json: line 3, column 7: JSON ");
  EXPECT_EQ(error_of([] { parse_json_text("{\"a\": 1,}", "x.json"); }).substr(0, 25), "x.json: line 1, column 9:");
  EXPECT_EQ(error_of([] { parse_json_text("", "x.json"); }).substr(0, 25), "x.json: line 1, column 1:");
  EXPECT_NE(error_of([] { read_json_file("/no/such/scene.json"); }).find("cannot open scene file"), std::string::npos);
}

TEST(SceneParse, TheDocumentedExampleIsValid) {
  std::ifstream doc(fs::path(SPH_SOURCE_DIR) / "docs" / "scene-format.md");
  ASSERT_TRUE(doc);
  std::stringstream ss;
  ss << doc.rdbuf();
  const std::string text = ss.str();
  const auto start = text.find("```json\n{", text.find("## Example"));
  ASSERT_NE(start, std::string::npos);
  const auto end = text.find("```", start + 7);
  const Scene s = parse_scene(parse_json_text(text.substr(start + 7, end - start - 7), "example"),
                              (fs::path(SPH_SOURCE_DIR) / "docs" / "example.json").string(), test_kinds());
  EXPECT_EQ(s.name, "example");
  EXPECT_EQ(s.bodies.size(), 2u);
  EXPECT_EQ(s.materials.size(), 2u);
}

// --- --set ---

json set_base() {
  return json::parse(R"({"solver": {"dt": 0.001, "steps": 10}, "domain": {"min": [0,0,0], "max": [1,1,1]},
    "materials": {"water": {"kind": "fluid"}},
    "bodies": [{"material": "water", "shape": {"type": "box", "min": [0.1,0.1,0.1], "max": [0.5,0.5,0.5]}, "spacing": 0.05}]})");
}

TEST(SetOverride, NestedKeysIndicesAndNewKnownKeys) {
  json j = set_base();
  apply_set(j, "solver.dt=0.002", "s.json");
  apply_set(j, "bodies.0.spacing=0.025", "s.json");
  apply_set(j, "bodies.0.shape.max.2=0.4", "s.json");
  apply_set(j, "solver.gravity=[0, -9.8, 0]", "s.json");
  apply_set(j, "materials.water.viscosity=0.5", "s.json");  // absent but known to the kind
  apply_set(j, "output={\"format\": \"ply\"}", "s.json");
  apply_set(j, "output.every=5", "s.json");
  EXPECT_EQ(j["solver"]["dt"], 0.002);
  EXPECT_EQ(j["bodies"][0]["spacing"], 0.025);
  EXPECT_EQ(j["bodies"][0]["shape"]["max"], json::array({0.5, 0.5, 0.4}));
  const Scene s = parse_scene(j, "s.json", test_kinds());
  EXPECT_EQ(s.solver.gravity, Vec3(0, -9.8, 0));
  EXPECT_EQ(s.materials[0].params["viscosity"], 0.5);
  EXPECT_EQ(s.output.format, "ply");
  EXPECT_EQ(s.output.every, 5);
  EXPECT_EQ(s.bodies[0].shape->max, Vec3(0.5, 0.5, 0.4));
}

TEST(SetOverride, BareWordsAreStringsAndQuotedStringsWork) {
  json j = set_base();
  apply_set(j, "output.format=both", "s.json");
  apply_set(j, "name=\"my run\"", "s.json");
  apply_set(j, "bodies.0.material=water", "s.json");
  EXPECT_EQ(j["output"]["format"], "both");
  EXPECT_EQ(j["name"], "my run");
  apply_set(j, "solver.dt=nan", "s.json");  // a bare word: a string, which validation refuses
  EXPECT_EQ(error_of([&] { parse_scene(j, "s.json", test_kinds()); }),
            "s.json: solver.dt: expected number > 0, got string \"nan\"");
}

TEST(SetOverride, ErrorsNameThePath) {
  json j = set_base();
  EXPECT_EQ(error_of([&] { apply_set(j, "bodies.3.spacing=0.5", "s.json"); }),
            "s.json: bodies.3: index 3 is past the end of 'bodies' (1 elements) (--set bodies.3.spacing=0.5)");
  EXPECT_EQ(error_of([&] { apply_set(j, "bodies.first.spacing=0.5", "s.json"); }),
            "s.json: bodies.first: expected an array index into 'bodies', got 'first' (--set bodies.first.spacing=0.5)");
  EXPECT_EQ(error_of([&] { apply_set(j, "probes.0.name=tip", "s.json"); }),
            "s.json: probes.0: index 0 into an array that does not exist (--set probes.0.name=tip)");
  EXPECT_EQ(error_of([&] { apply_set(j, "solver.dt.value=2", "s.json"); }),
            "s.json: solver.dt.value: 'solver.dt' is number 0.001, which has no member 'value' (--set solver.dt.value=2)");
  EXPECT_NE(error_of([&] { apply_set(j, "solver.gravity=[0, 0", "s.json"); })
                .find("solver.gravity: --set value '[0, 0' is not a JSON literal"),
            std::string::npos);
  EXPECT_NE(error_of([&] { apply_set(j, "bodies.0.spacing=0.5.1", "s.json"); }).find("bodies.0.spacing: --set value"),
            std::string::npos);
  EXPECT_NE(error_of([&] { apply_set(j, "solver.dt", "s.json"); }).find("expected KEY=VALUE"), std::string::npos);
  EXPECT_NE(error_of([&] { apply_set(j, "solver..dt=1", "s.json"); }).find("expected a dotted path"), std::string::npos);
  EXPECT_EQ(j, set_base());  // failed overrides change nothing

  // A new key the schema lacks is created, then refused by validation with its path.
  apply_set(j, "solver.dtt=0.5", "s.json");
  EXPECT_EQ(error_of([&] { parse_scene(j, "s.json", test_kinds()); }), "s.json: solver.dtt: unknown key; did you mean 'dt'?");
  json k = set_base();
  apply_set(k, "solvr.point_gravity.strength=2", "s.json");
  EXPECT_EQ(error_of([&] { parse_scene(k, "s.json", test_kinds()); }),
            "s.json: solvr: unknown key; did you mean 'solver'?");
}

TEST(SetOverride, AbsentKnownSectionsAreCreated) {
  json j = set_base();
  apply_set(j, "solver.point_gravity.strength=2", "s.json");
  apply_set(j, "output.format=ply", "s.json");
  EXPECT_EQ(j["solver"]["point_gravity"], (json{{"strength", 2}}));
  const Scene s = parse_scene(j, "s.json", test_kinds());
  ASSERT_TRUE(s.solver.point_gravity.has_value());
  EXPECT_EQ(s.solver.point_gravity->strength, 2);
  EXPECT_EQ(s.solver.point_gravity->center, Vec3::Zero());
  EXPECT_EQ(s.output.format, "ply");
}

TEST(SetOverride, LoadSceneAppliesOverridesBeforeValidation) {
  TempDir dir("set");
  json j = set_base();
  j["solver"]["dt"] = -1;  // invalid as written, fixed by --set
  const std::string file = dir.write("s.json", j.dump());
  EXPECT_NE(error_of([&] { load_scene(file, test_kinds()); }).find("solver.dt: expected number > 0"), std::string::npos);
  const Scene s = load_scene(file, test_kinds(), {"solver.dt=0.002", "solver.steps=20"});
  EXPECT_EQ(s.solver.dt, 0.002);
  EXPECT_EQ(s.solver.steps, 20);
  EXPECT_EQ(s.resolved["solver"]["dt"], 0.002);
  EXPECT_EQ(error_of([&] { load_scene(file, test_kinds(), {"bodies.1.spacing=1"}); }).rfind(file + ": bodies.1: ", 0), 0u);
}

// --- the malformed scenes of tests/scenes/bad ---

TEST(BadScenes, EachIsRejectedWithItsFileAndPath) {
  const fs::path dir = fs::path(SPH_SOURCE_DIR) / "tests" / "scenes" / "bad";
  std::ifstream list(dir / "expected.txt");
  ASSERT_TRUE(list) << "missing " << (dir / "expected.txt");
  std::string line;
  int checked = 0, builder = 0;
  std::set<std::string> listed;
  while (std::getline(list, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto gap = line.find("  ");
    ASSERT_NE(gap, std::string::npos) << line;
    const std::string name = line.substr(0, gap);
    std::string expect = line.substr(line.find_first_not_of(' ', gap));
    listed.insert(name);
    ASSERT_TRUE(fs::exists(dir / name)) << name;
    const auto mark = expect.find("  # builder");
    if (mark != std::string::npos) {  // caught when the system is built, not by load_scene
      ++builder;
      EXPECT_NO_THROW(load_scene((dir / name).string(), test_kinds())) << name;
      continue;
    }
    const std::string msg = error_of([&] { load_scene((dir / name).string(), test_kinds()); });
    EXPECT_NE(msg, "") << name << " was accepted";
    EXPECT_NE(msg.find(name), std::string::npos) << name << ": the message does not name the file: " << msg;
    EXPECT_NE(msg.find(expect), std::string::npos) << name << ": expected \"" << expect << "\" in: " << msg;
    ++checked;
  }
  EXPECT_GE(checked + builder, 22);
  // Every scene in the folder is listed.
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".json") {
      EXPECT_TRUE(listed.count(e.path().filename().string())) << e.path();
    }
  }
}

}  // namespace
}  // namespace sph
