#include "common/scene_parse.h"

#include <algorithm>
#include <cmath>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "common/quality.h"

namespace sph {

using nlohmann::json;
namespace fs = std::filesystem;

int Scene::material_index(const std::string& name) const {
  for (std::size_t i = 0; i < materials.size(); ++i)
    if (materials[i].name == name) return static_cast<int>(i);
  return -1;
}

namespace {

using Ptr = std::shared_ptr<const Schema>;

[[noreturn]] void fail(const std::string& file, const std::string& path, const std::string& what) {
  throw InputError(file, path + ": " + what);
}

// --- field builders: keep the schema tables below readable ---

FieldSpec number(std::string name, json def, std::string unit, std::string desc) {
  FieldSpec f;
  f.name = std::move(name), f.type = FieldType::Number, f.default_value = std::move(def);
  f.unit = std::move(unit), f.description = std::move(desc);
  return f;
}
FieldSpec positive(std::string name, json def, std::string unit, std::string desc) {
  FieldSpec f = number(std::move(name), std::move(def), std::move(unit), std::move(desc));
  f.min = 0, f.min_exclusive = true;
  return f;
}
FieldSpec non_negative(std::string name, json def, std::string unit, std::string desc) {
  FieldSpec f = number(std::move(name), std::move(def), std::move(unit), std::move(desc));
  f.min = 0;
  return f;
}
FieldSpec typed(std::string name, FieldType t, json def, std::string unit, std::string desc) {
  FieldSpec f = number(std::move(name), std::move(def), std::move(unit), std::move(desc));
  f.type = t;
  return f;
}
FieldSpec choice(std::string name, std::vector<std::string> choices, json def, std::string desc) {
  FieldSpec f = typed(std::move(name), FieldType::String, std::move(def), "", std::move(desc));
  f.choices = std::move(choices);
  return f;
}
FieldSpec opt(FieldSpec f) {
  f.optional = true;
  return f;
}
FieldSpec nested(std::string name, FieldType t, json def, Ptr schema, std::string desc) {
  FieldSpec f = typed(std::move(name), t, std::move(def), "", std::move(desc));
  f.schema = std::move(schema);
  return f;
}
Ptr make(std::initializer_list<FieldSpec> fields) {
  auto s = std::make_shared<Schema>();
  for (const auto& f : fields) s->field(f);
  return s;
}

// --- shapes and colliders: one schema per "type" ---

struct TypedSchemas {
  std::vector<std::pair<std::string, Ptr>> by_type;
  const Schema* find(const std::string& t) const {
    for (const auto& [name, s] : by_type)
      if (name == t) return s.get();
    return nullptr;
  }
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& [name, s] : by_type) out.push_back(name);
    return out;
  }
};

const TypedSchemas& shape_schemas() {
  static const TypedSchemas s = [] {
    auto tag = [](const std::string& t) { return choice("type", {t}, nullptr, "shape type"); };
    TypedSchemas out;
    out.by_type = {
        {"box", make({tag("box"), typed("min", FieldType::Vec3, nullptr, "scene", "lower corner"),
                      typed("max", FieldType::Vec3, nullptr, "scene", "upper corner")})},
        {"sphere", make({tag("sphere"), typed("center", FieldType::Vec3, nullptr, "scene", "centre"),
                         positive("radius", nullptr, "scene", "radius")})},
        {"cylinder", make({tag("cylinder"), typed("a", FieldType::Vec3, nullptr, "scene", "centre of one end"),
                           typed("b", FieldType::Vec3, nullptr, "scene", "centre of the other end"),
                           positive("radius", nullptr, "scene", "radius")})},
        {"capsule", make({tag("capsule"), typed("a", FieldType::Vec3, nullptr, "scene", "one end of the axis"),
                          typed("b", FieldType::Vec3, nullptr, "scene", "other end of the axis"),
                          positive("radius", nullptr, "scene", "radius")})},
        {"mesh", make({tag("mesh"), typed("file", FieldType::String, nullptr, "", "closed OBJ mesh, relative to the scene file"),
                       positive("scale", 1.0, "", "scale applied to the OBJ coordinates"),
                       typed("offset", FieldType::Vec3, json::array({0, 0, 0}), "scene", "added after scaling")})},
    };
    return out;
  }();
  return s;
}

const TypedSchemas& collider_schemas() {
  static const TypedSchemas s = [] {
    auto common = [](const std::string& t, std::initializer_list<FieldSpec> own) {
      auto sc = std::make_shared<Schema>();
      sc->field(choice("type", {t}, nullptr, "collider type"));
      sc->field(opt(typed("name", FieldType::String, nullptr, "",
                          "name (default collider<index>): its load is NAME_fx, NAME_fy, NAME_fz in stats.csv")));
      for (const auto& f : own) sc->field(f);
      sc->field(non_negative("friction", 0.0, "", "Coulomb friction coefficient"));
      sc->field(non_negative("roughness", 0.0, "scene",
                             "asperity height: solids rest this far off the surface, fluid flows beneath them"));
      sc->field(opt(non_negative("stiffness", nullptr, "1/s^2", "penalty stiffness (default: domain.wall_stiffness)")));
      sc->field(opt(non_negative("damping", nullptr, "1/s", "penalty damping (default: domain.wall_damping)")));
      return Ptr(sc);
    };
    TypedSchemas out;
    out.by_type = {
        {"plane", common("plane", {typed("point", FieldType::Vec3, nullptr, "scene", "a point on the plane"),
                                   typed("normal", FieldType::Vec3, nullptr, "", "particles stay on this side")})},
        {"box", common("box", {typed("min", FieldType::Vec3, nullptr, "scene", "lower corner"),
                               typed("max", FieldType::Vec3, nullptr, "scene", "upper corner")})},
        {"sphere", common("sphere", {typed("center", FieldType::Vec3, nullptr, "scene", "centre"),
                                     positive("radius", nullptr, "scene", "radius")})},
        {"capsule", common("capsule", {typed("a", FieldType::Vec3, nullptr, "scene", "one end of the axis"),
                                       typed("b", FieldType::Vec3, nullptr, "scene", "other end of the axis"),
                                       positive("radius", nullptr, "scene", "radius")})},
    };
    return out;
  }();
  return s;
}

// Validates an object whose fields depend on its "type".
json validate_typed(const json& in, const std::string& file, const std::string& path, const TypedSchemas& types,
                    std::string* type_out) {
  if (!in.is_object()) fail(file, path, "expected object, got " + describe_json(in));
  std::string list;
  for (const auto& n : types.names()) list += (list.empty() ? "'" : ", '") + n + "'";
  const std::string tpath = json_path(path, "type");
  auto it = in.find("type");
  if (it == in.end()) fail(file, tpath, "required field missing (expected one of " + list + ")");
  if (!it->is_string()) fail(file, tpath, "expected one of " + list + ", got " + describe_json(*it));
  const std::string t = it->get<std::string>();
  const Schema* schema = types.find(t);
  if (!schema) {
    std::string msg = "expected one of " + list + ", got " + describe_json(*it);
    const std::string near = closest_name(t, types.names());
    if (!near.empty()) msg += "; did you mean '" + near + "'?";
    fail(file, tpath, msg);
  }
  if (type_out) *type_out = t;
  return schema->validate(in, file, path);
}

std::string axis_name(int i) { return std::string(1, "xyz"[i]); }

void check_min_below_max(const Vec3& lo, const Vec3& hi, const std::string& file, const std::string& path) {
  for (int i = 0; i < 3; ++i) {
    if (!(lo[i] < hi[i])) {
      std::ostringstream os;
      os << "expected min < max on every axis, got min " << format_number(lo[i]) << " >= max " << format_number(hi[i])
         << " on " << axis_name(i) << " (an empty box)";
      fail(file, path, os.str());
    }
  }
}

std::string absolute_path(const std::string& p, const std::string& base_dir) {
  fs::path q(p);
  if (q.is_relative()) q = fs::path(base_dir) / q;
  return q.lexically_normal().string();
}

// Names that appear in --set paths and stats.csv column names.
void check_name(const std::string& name, const std::string& file, const std::string& path) {
  if (name.empty()) fail(file, path, "expected a non-empty name");
  for (char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'))
      fail(file, path, "expected a name of letters, digits, '_' and '-', got \"" + name + "\"");
  }
}

void check_material(const Scene& s, const std::string& name, const std::string& file, const std::string& path) {
  if (s.material_index(name) >= 0) return;
  std::vector<std::string> names;
  std::string list;
  for (const auto& m : s.materials) names.push_back(m.name), list += (list.empty() ? "'" : ", '") + m.name + "'";
  std::string msg = "unknown material '" + name + "'; ";
  msg += names.empty() ? "the scene defines no materials" : "defined materials: " + list;
  const std::string near = closest_name(name, names);
  if (!near.empty()) msg += "; did you mean '" + near + "'?";
  fail(file, path, msg);
}

bool inside_domain(const Aabb& box, const DomainSettings& d) {
  return (box.lo.array() >= d.min.array()).all() && (box.hi.array() <= d.max.array()).all();
}

std::string vec_text(const Vec3& v) {
  // Appended piece by piece: GCC 12 at -O3 warns (-Wrestrict, a false positive) on the chain of operator+.
  std::string out = "[";
  out += format_number(v.x());
  out += ", ";
  out += format_number(v.y());
  out += ", ";
  out += format_number(v.z());
  out += "]";
  return out;
}

void check_inside_domain(const Aabb& box, const Scene& s, const std::string& file, const std::string& path,
                         const std::string& what) {
  if (inside_domain(box, s.domain)) return;
  const std::string got = box.lo == box.hi ? vec_text(box.lo) : "bounds [" + vec_text(box.lo) + ", " + vec_text(box.hi) + "]";
  fail(file, path,
       "expected " + what + " inside the domain [" + vec_text(s.domain.min) + ", " + vec_text(s.domain.max) +
           "], got " + got);
}

// --- top-level schema ---

Ptr units_schema() {
  return make({typed("length", FieldType::String, "m", "", "name of the scene's length unit (for the record)"),
               positive("sim_scale", 1.0, "m per scene unit", "physics distance = scene distance * sim_scale")});
}

Ptr solver_schema() {
  FieldSpec steps = opt(typed("steps", FieldType::Integer, nullptr, "", "number of steps (exactly one of steps, duration)"));
  steps.min = 0;
  FieldSpec seed = typed("seed", FieldType::Integer, 1, "", "seed of the jitter and emitter random numbers");
  seed.min = 0;
  FieldSpec courant = number("courant", 0.4, "", "C of the adaptive step: the fraction of the explicit stability limit taken");
  courant.min = 0, courant.min_exclusive = true, courant.max = 1;
  return make({
      positive("dt", 0.001, "s", "time step"),
      typed("gravity", FieldType::Vec3, json::array({0, 0, -9.8}), "m/s^2", "uniform gravity"),
      positive("smoothing_radius", 0.01, "m", "kernel support h"),
      positive("particle_radius", 0.004, "m", "walls and colliders push within 2 radii"),
      steps,
      opt(non_negative("duration", nullptr, "s", "simulated time (exactly one of steps, duration)")),
      non_negative("acceleration_limit", 0.0, "m/s^2", "cap on the SPH acceleration; 0 = none"),
      opt(nested("point_gravity", FieldType::Object, nullptr,
             make({typed("center", FieldType::Vec3, json::array({0, 0, 0}), "scene", "attracting point"),
                   number("strength", nullptr, "m/s^2", "acceleration toward the centre")}),
             "FLUIDS-style central gravity")),
      seed,
      choice("dt_policy", {"fixed", "adaptive"}, "fixed",
             "fixed: every step takes dt; adaptive: min(dt, courant * the stable step of the present state)"),
      courant,
      opt(positive("dt_min", nullptr, "s",
                   "an adaptive step below this stops the run as unstable (default dt / 1000)")),
      typed("spatial_sort", FieldType::Boolean, true, "",
            "renumber particles in spatial order now and then (memory locality; results follow ids)"),
      typed("pressure_gradient_correction", FieldType::Boolean, false, "",
            "renormalised kernel gradients in the SPH pressure force: a linear pressure field pushes with its full gradient (one more neighbour sweep a step)"),
      choice("fluid_precision", {"double", "single"}, "double",
             "arithmetic of the SPH force sum's pair terms: single is about 1.4x faster there, to about 7 digits (each "
             "particle's total stays double; applies where every material takes part in pressure with one viscosity)"),
      positive("spacing_scale", 1.0, "",
               "every body's and emitter's spacing, smoothing_radius and particle_radius times this (quality presets)"),
  });
}

Ptr domain_schema() {
  FieldSpec motion = nested(
      "wall_motion", FieldType::Object, nullptr,
      make({choice("axis", {"x", "y", "z"}, nullptr, "axis the moving wall is normal to"),
            choice("side", {"min", "max"}, "min", "which wall of that axis moves"),
            non_negative("amplitude", nullptr, "scene", "amplitude of the sinusoidal motion"),
            non_negative("frequency", nullptr, "Hz", "frequency of the motion"),
            non_negative("start_time", 0.0, "s", "time the motion starts")}),
      "one oscillating wall (FLUIDS wave pool)");
  motion.optional = true;
  return make({typed("min", FieldType::Vec3, nullptr, "scene", "lower corner of the box"),
               typed("max", FieldType::Vec3, nullptr, "scene", "upper corner of the box"),
               non_negative("wall_stiffness", 20000.0, "1/s^2", "wall penalty acceleration per metre of penetration"),
               non_negative("wall_damping", 256.0, "1/s", "wall damping"),
               number("floor_slope", 0.0, "", "floor z = min.z + slope (x - min.x) (FLUIDS tumbler)"), motion,
               FieldSpec{.name = "mirror", .type = FieldType::Boolean, .default_value = true,
                         .description = "mirror boundary: particles near a wall also sum over their neighbours' "
                                        "mirror images (full kernel support at walls)"}});
}

Ptr body_schema() {
  FieldSpec jitter = non_negative("jitter", 0.0, "spacing", "lattice jitter, uniform in [-j/2, j/2) spacing per axis");
  jitter.max = 1, jitter.max_exclusive = true;
  return make({opt(typed("name", FieldType::String, nullptr, "", "name (default body<index>)")),
               typed("material", FieldType::String, nullptr, "", "material name (default for particle files)"),
               opt(typed("shape", FieldType::Object, nullptr, "", "shape to fill (exactly one of shape, particle_file)")),
               opt(typed("particle_file", FieldType::String, nullptr, "", "CSV or PLY file of particles")),
               positive("spacing", nullptr, "scene", "lattice spacing; sets the particle mass"), jitter,
               typed("velocity", FieldType::Vec3, json::array({0, 0, 0}), "m/s", "initial velocity")});
}

Ptr emitter_schema() {
  FieldSpec spread = non_negative("spread", 0.0, "degrees", "half-angle of the emission cone");
  spread.max = 180;
  return make({typed("material", FieldType::String, nullptr, "", "material of the emitted particles"),
               typed("position", FieldType::Vec3, nullptr, "scene", "where particles appear"),
               typed("direction", FieldType::Vec3, json::array({1, 0, 0}), "", "emission direction (normalised)"),
               spread, positive("rate", nullptr, "1/s", "particles per second"),
               non_negative("speed", nullptr, "m/s", "emission speed"),
               positive("spacing", nullptr, "scene", "particle spacing: sets the mass of emitted particles"),
               non_negative("radius", 0.0, "scene",
                            "particles leave from a disk of this radius across the direction (0: one spacing)"),
               non_negative("start", 0.0, "s", "emission starts"),
               opt(non_negative("stop", nullptr, "s", "emission stops (default: never)"))});
}

FieldSpec unit_interval(std::string name, json def, std::string desc) {
  FieldSpec f = number(std::move(name), std::move(def), "", std::move(desc));
  f.min = 0, f.max = 1;
  return f;
}

Ptr output_schema() {
  FieldSpec every = typed("every", FieldType::Integer, 10, "steps", "steps between frames");
  every.min = 1, every.max = 2147483647;
  // How `sph render` and `sph run --render` draw the run, and how `sph surface` meshes it
  // (apps/render, apps/surface); command-line flags override these.
  FieldSpec width = typed("width", FieldType::Integer, 960, "pixels", "image width");
  width.min = 1, width.max = 16384;
  FieldSpec height = typed("height", FieldType::Integer, 540, "pixels", "image height");
  height.min = 1, height.max = 16384;
  const Ptr render = make(
      {choice("colour", {"material", "speed", "pressure", "stress", "damage", "piece"}, "material", "what colour shows"),
       width, height,
       nested("camera", FieldType::Object, json::object(),
              make({opt(typed("eye", FieldType::Vec3, nullptr, "scene", "camera position (default: fitted)")),
                    opt(typed("target", FieldType::Vec3, nullptr, "scene", "point looked at (default: the particles' centre)"))}),
              "camera"),
       typed("box", FieldType::Boolean, true, "", "draw the domain's box"),
       typed("surface", FieldType::Boolean, false, "", "draw the particles' surface instead of the particles")});
  FieldSpec voxel = positive("voxel", 1.0 / 3, "spacings", "voxel size of the level set");
  voxel.min = 0.05, voxel.max = 2;
  FieldSpec sphere_radius = positive("sphere_radius", 1.0, "spacings", "radius of each particle's sphere");
  sphere_radius.min = 0.5, sphere_radius.max = 4;
  FieldSpec smoothing = typed("smoothing", FieldType::Integer, 1, "passes", "Gaussian filter passes over the level set");
  smoothing.min = 0, smoothing.max = 20;
  const Ptr surface = make({voxel, sphere_radius, smoothing,
                            unit_interval("adaptivity", 0.0, "mesh adaptivity: 0 uniform, 1 fewest polygons"),
                            choice("format", {"obj", "ply"}, "obj", "surface file format")});
  return make({every, choice("format", {"vtp", "ply", "both"}, "vtp", "frame file format"),
               nested("render", FieldType::Object, json::object(), render, "pictures of the run (sph render)"),
               nested("surface", FieldType::Object, json::object(), surface, "surfaces of the run (sph surface)")});
}

const FieldSpec shape_field = typed("shape", FieldType::Object, nullptr, "", "shape");

FieldSpec growth_steps_field() {
  FieldSpec f = typed("growth_steps", FieldType::Integer, 6, "steps",
                      "steps over which the disk grows from 0.25 to 1 of its radius (paper: 4 to 10)");
  f.min = 1, f.max = 100;
  return f;
}

// A particle's kernel support may reach at most this many spacings: each particle would
// then have some 4,000 neighbours (4/3 pi 10^3), far past any useful resolution. Beyond it
// the lattice mass sum alone, over (2 h / spacing)^3 offsets, would not finish.
constexpr double kMaxSupportInSpacings = 10;
void check_support(const Scene& s, double spacing, const std::string& file, const std::string& path) {
  const double support = s.solver.smoothing_radius / (spacing * s.units.sim_scale);
  if (support > kMaxSupportInSpacings) {
    char text[256];
    std::snprintf(text, sizeof text,
                  "the smoothing radius (solver.smoothing_radius, %g m) is %.4g spacings of %g scene units; at most %g",
                  s.solver.smoothing_radius, support, spacing, kMaxSupportInSpacings);
    fail(file, path, text);
  }
}

}  // namespace

const Schema& scene_schema() {
  static const Schema s = [] {
    Schema t;
    std::vector<std::string> levels;
    for (const auto& l : quality_levels()) levels.push_back(l.name);
    t.field(opt(typed("name", FieldType::String, nullptr, "", "scene name (default: the file name without .json)")))
        .field(opt(choice("quality", levels, nullptr, "a quality preset: spacing scale, step policy, fluid precision, elastic neighbour cap")))
        .field(opt(typed("description", FieldType::String, nullptr, "", "free text")))
        .field(nested("units", FieldType::Object, json::object(), units_schema(), "units"))
        .field(nested("solver", FieldType::Object, nullptr, solver_schema(), "solver settings"))
        .field(nested("domain", FieldType::Object, nullptr, domain_schema(), "domain box"))
        .field(typed("materials", FieldType::Object, json::object(), "", "named materials: NAME -> {kind, ...}"))
        .field(nested("bodies", FieldType::Array, json::array(), body_schema(), "particle bodies"))
        .field(nested("regions", FieldType::Array, json::array(),
                      make({shape_field, opt(typed("material", FieldType::String, nullptr, "", "material assigned inside")),
                            opt(typed("attributes", FieldType::Object, nullptr, "",
                                      "per-particle attributes set inside: NAME -> number (e.g. rigidity, "
                                      "tear_threshold)"))}),
                      "material reassignment and attribute maps, in order"))
        .field(nested("fixed", FieldType::Array, json::array(), make({shape_field}), "fixed particle sets"))
        .field(nested("handles", FieldType::Array, json::array(),
                      make({opt(typed("name", FieldType::String, nullptr, "", "name (default handle<index>)")), shape_field,
                            nested("path", FieldType::Array, nullptr,
                                   make({non_negative("time", nullptr, "s", "keyframe time"),
                                         typed("offset", FieldType::Vec3, nullptr, "scene", "displacement from the start")}),
                                   "keyframes, times increasing")}),
                      "kinematic handles"))
        .field(typed("colliders", FieldType::Array, json::array(), "", "static colliders"))
        .field(nested("emitters", FieldType::Array, json::array(), emitter_schema(), "particle emitters"))
        .field(nested("drains", FieldType::Array, json::array(), make({shape_field}), "particles inside are removed"))
        .field(nested("probes", FieldType::Array, json::array(),
                      make({typed("name", FieldType::String, nullptr, "", "column prefix in stats.csv"),
                            typed("point", FieldType::Vec3, nullptr, "scene", "the particle nearest it is tracked")}),
                      "tracked points"))
        .field(nested("cuts", FieldType::Array, json::array(),
                      make({opt(typed("name", FieldType::String, nullptr, "", "name (default cut<index>)")),
                            non_negative("time", nullptr, "s", "when the cut is made"),
                            typed("center", FieldType::Vec3, nullptr, "scene", "centre of the cut disk"),
                            typed("axis", FieldType::Vec3, nullptr, "", "normal of the cut plane (nonzero)"),
                            positive("radius", nullptr, "scene", "disk radius k"),
                            unit_interval("rigidity", 1.0, "gamma: opaque core share of the radius (1: clean)"),
                            growth_steps_field()}),
                      "scheduled cuts (fracture disks)"))
        .field(nested("cut_paths", FieldType::Array, json::array(),
                      make({opt(typed("name", FieldType::String, nullptr, "", "name (default path<index>)")),
                            non_negative("start", nullptr, "s", "time the blade starts along the path"),
                            positive("end", nullptr, "s", "time it reaches the last point"),
                            typed("points", FieldType::Array, nullptr, "scene", "polyline, at least two points"),
                            typed("depth", FieldType::Vec3, json::array({0, 0, -1}), "",
                                  "direction the blade goes into the body (not along the path)"),
                            positive("radius", nullptr, "scene", "radius of each disk"),
                            unit_interval("rigidity", 1.0, "gamma of each disk"),
                            non_negative("spacing", 0.0, "scene", "arc length between disks (0: radius / 2)"),
                            growth_steps_field()}),
                      "cut paths: a blade swept along a polyline over time"))
        .field(nested("output", FieldType::Object, json::object(), output_schema(), "frame output"));
    return t;
  }();
  return s;
}

Shape parse_shape(const json& in, const std::string& file, const std::string& path, const std::string& base_dir,
                  json* resolved) {
  std::string type;
  json v = validate_typed(in, file, path, shape_schemas(), &type);
  Shape s;
  if (type == "box") {
    s.type = Shape::Type::Box;
    s.min = json_to_vec3(v["min"]), s.max = json_to_vec3(v["max"]);
    check_min_below_max(s.min, s.max, file, json_path(path, "max"));
  } else if (type == "sphere") {
    s.type = Shape::Type::Sphere;
    s.center = json_to_vec3(v["center"]), s.radius = v["radius"].get<double>();
  } else if (type == "cylinder" || type == "capsule") {
    s.type = type == "cylinder" ? Shape::Type::Cylinder : Shape::Type::Capsule;
    s.a = json_to_vec3(v["a"]), s.b = json_to_vec3(v["b"]), s.radius = v["radius"].get<double>();
    if (type == "cylinder" && s.a == s.b) fail(file, json_path(path, "b"), "expected an end point different from 'a'");
  } else {
    s.type = Shape::Type::Mesh;
    s.mesh_path = absolute_path(v["file"].get<std::string>(), base_dir);
    v["file"] = s.mesh_path;
    try {
      s.mesh = load_obj_mesh(s.mesh_path, v["scale"].get<double>(), json_to_vec3(v["offset"]));
    } catch (const InputError& e) {
      fail(file, json_path(path, "file"), e.what());
    }
  }
  if (resolved) *resolved = v;
  return s;
}

Scene parse_scene(const json& j, const std::string& file, const MaterialRegistry& kinds) {
  const std::string base_dir =
      file.empty() ? fs::current_path().string() : fs::absolute(fs::path(file)).parent_path().string();
  // A quality preset fills the solver fields the scene leaves out (and, below, each
  // material's); the choice itself is checked by the schema.
  const QualityLevel* quality = nullptr;
  json with_quality = j;
  if (j.is_object() && j.contains("quality") && j["quality"].is_string()) {
    quality = find_quality_level(j["quality"].get<std::string>());
    if (quality && with_quality.contains("solver")) apply_quality_to_solver(*quality, with_quality["solver"]);
  }
  json r = scene_schema().validate(with_quality, file, "");
  Scene s;
  s.source_path = file;

  // name
  if (!r.contains("name")) {
    std::string stem = file.empty() ? "scene" : fs::path(file).stem().string();
    r["name"] = stem.empty() ? "scene" : stem;
  }
  s.name = r["name"].get<std::string>();
  if (s.name.empty() || s.name.find_first_of("/\\") != std::string::npos || s.name == "." || s.name == "..")
    fail(file, "name", "expected a non-empty name usable as a folder name, got \"" + s.name + "\"");

  // units
  s.units.length = r["units"]["length"].get<std::string>();
  s.units.sim_scale = r["units"]["sim_scale"].get<double>();

  // solver
  {
    const json& v = r["solver"];
    auto& o = s.solver;
    o.dt = v["dt"].get<double>();
    o.gravity = json_to_vec3(v["gravity"]);
    o.smoothing_radius = v["smoothing_radius"].get<double>();
    o.particle_radius = v["particle_radius"].get<double>();
    const bool has_steps = v.contains("steps"), has_duration = v.contains("duration");
    if (has_steps == has_duration)
      fail(file, "solver",
           std::string("expected exactly one of 'steps' and 'duration', got ") + (has_steps ? "both" : "neither"));
    if (has_steps) o.steps = v["steps"].get<long>();
    if (has_duration) o.duration = v["duration"].get<double>();
    o.acceleration_limit = v["acceleration_limit"].get<double>();
    if (v.contains("point_gravity"))
      o.point_gravity = PointGravity{json_to_vec3(v["point_gravity"]["center"]), v["point_gravity"]["strength"].get<double>()};
    o.seed = v["seed"].get<std::uint64_t>();
    o.adaptive_dt = v["dt_policy"].get<std::string>() == "adaptive";
    o.courant = v["courant"].get<double>();
    o.dt_min = v.contains("dt_min") ? v["dt_min"].get<double>() : o.dt / 1000;
    // The spacing scale (quality presets): h and the contact radius follow the lattice.
    o.spacing_scale = v["spacing_scale"].get<double>();
    o.spatial_sort = v["spatial_sort"].get<bool>();
    o.pressure_gradient_correction = v["pressure_gradient_correction"].get<bool>();
    o.single_precision_forces = v["fluid_precision"].get<std::string>() == "single";
    o.smoothing_radius *= o.spacing_scale;
    o.particle_radius *= o.spacing_scale;
    if (o.dt_min > o.dt)
      fail(file, "solver.dt_min", "expected at most solver.dt (" + std::to_string(o.dt) + " s), got " +
                                      std::to_string(o.dt_min) + " s");
  }

  // domain
  {
    const json& v = r["domain"];
    auto& d = s.domain;
    d.min = json_to_vec3(v["min"]), d.max = json_to_vec3(v["max"]);
    check_min_below_max(d.min, d.max, file, "domain.max");
    d.wall_stiffness = v["wall_stiffness"].get<double>();
    d.wall_damping = v["wall_damping"].get<double>();
    d.floor_slope = v["floor_slope"].get<double>();
    d.mirror = v["mirror"].get<bool>();
    if (v.contains("wall_motion")) {
      const json& w = v["wall_motion"];
      WallMotion m;
      const std::string axis = w["axis"].get<std::string>();
      m.axis = axis == "x" ? 0 : axis == "y" ? 1 : 2;
      m.max_side = w["side"].get<std::string>() == "max";
      m.amplitude = w["amplitude"].get<double>();
      m.frequency = w["frequency"].get<double>();
      m.start_time = w["start_time"].get<double>();
      d.wall_motion = m;
    }
  }

  // materials (sorted by name: nlohmann::json objects keep keys in order)
  {
    json out = json::object();
    for (auto it = r["materials"].begin(); it != r["materials"].end(); ++it) {
      const std::string path = json_path("materials", it.key());
      check_name(it.key(), file, path);
      json m = it.value();
      if (!m.is_object()) fail(file, path, "expected object {\"kind\": ..., ...}, got " + describe_json(m));
      if (const auto pr = m.find("preset"); pr != m.end()) {
        // The preset's material, with the scene's own fields merged over it.
        const std::string ppath = json_path(path, "preset");
        std::string names;
        std::vector<std::string> known;
        for (const auto& p : kinds.presets()) names += (names.empty() ? "'" : ", '") + p.name + "'", known.push_back(p.name);
        if (!pr->is_string()) fail(file, ppath, "expected string (one of " + names + "), got " + describe_json(*pr));
        const auto* preset = kinds.find_preset(pr->get<std::string>());
        if (!preset) {
          std::string msg = "unknown preset '" + pr->get<std::string>() + "'; presets: " + (names.empty() ? "(none)" : names);
          const std::string near = closest_name(pr->get<std::string>(), known);
          if (!near.empty()) msg += "; did you mean '" + near + "'?";
          fail(file, ppath, msg);
        }
        json overrides = m;
        overrides.erase("preset");
        m = preset->material;
        m.merge_patch(overrides);
      }
      auto k = m.find("kind");
      std::string list;
      for (const auto& n : kinds.kinds()) list += (list.empty() ? "'" : ", '") + n + "'";
      if (k == m.end()) fail(file, json_path(path, "kind"), "required field missing (expected one of " + list + ")");
      if (!k->is_string()) fail(file, json_path(path, "kind"), "expected string, got " + describe_json(*k));
      const std::string kind = k->get<std::string>();
      const Schema* schema = kinds.find(kind);
      if (!schema) {
        std::string msg = "unknown material kind '" + kind + "'; registered kinds: " + (list.empty() ? "(none)" : list);
        const std::string near = closest_name(kind, kinds.kinds());
        if (!near.empty()) msg += "; did you mean '" + near + "'?";
        fail(file, json_path(path, "kind"), msg);
      }
      json params = m;
      params.erase("kind");
      if (quality)
        if (const json* defaults = kinds.quality_defaults(kind, quality->name))
          for (auto d = defaults->begin(); d != defaults->end(); ++d)
            if (!params.contains(d.key())) params[d.key()] = d.value();
      params = schema->validate(params, file, path);
      s.materials.push_back(MaterialDesc{it.key(), kind, params});
      json full = params;
      full["kind"] = kind;
      out[it.key()] = full;
    }
    r["materials"] = out;
  }

  // bodies
  {
    std::set<std::string> names;
    for (std::size_t i = 0; i < r["bodies"].size(); ++i) {
      json& v = r["bodies"][i];
      const std::string path = json_path("bodies", i);
      BodyDesc b;
      if (!v.contains("name")) v["name"] = "body" + std::to_string(i);
      b.name = v["name"].get<std::string>();
      check_name(b.name, file, json_path(path, "name"));
      if (!names.insert(b.name).second)
        fail(file, json_path(path, "name"), "duplicate body name '" + b.name + "' (names must be unique)");
      b.material = v["material"].get<std::string>();
      check_material(s, b.material, file, json_path(path, "material"));
      const bool has_shape = v.contains("shape"), has_file = v.contains("particle_file");
      if (has_shape == has_file)
        fail(file, path, std::string("expected exactly one of 'shape' and 'particle_file', got ") +
                             (has_shape ? "both" : "neither"));
      if (has_shape) {
        json shape_json;
        b.shape = parse_shape(v["shape"], file, json_path(path, "shape"), base_dir, &shape_json);
        v["shape"] = shape_json;
        check_inside_domain(b.shape->bounds(), s, file, path, "the body's shape");
      } else {
        const std::string fpath = json_path(path, "particle_file");
        b.particle_file = absolute_path(v["particle_file"].get<std::string>(), base_dir);
        v["particle_file"] = b.particle_file;
        std::string ext = fs::path(b.particle_file).extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
        if (ext != ".csv" && ext != ".ply")
          fail(file, fpath, "expected a .csv or .ply file, got \"" + b.particle_file + "\"");
        std::error_code ec;
        if (!fs::is_regular_file(b.particle_file, ec))
          fail(file, fpath, "particle file not found: \"" + b.particle_file + "\"");
      }
      b.spacing = v["spacing"].get<double>() * s.solver.spacing_scale;
      if (!b.shape && s.solver.spacing_scale != 1)
        fail(file, "solver.spacing_scale",
             "expected 1 with a particle-file body (" + path + ": its particles' positions are fixed), got " +
                 std::to_string(s.solver.spacing_scale));
      check_support(s, b.spacing, file, json_path(path, "spacing"));
      b.jitter = v["jitter"].get<double>();
      b.velocity = json_to_vec3(v["velocity"]);
      s.bodies.push_back(std::move(b));
    }
  }

  // regions, fixed sets, drains: a shape each
  auto shapes_of = [&](const char* section, auto&& add) {
    for (std::size_t i = 0; i < r[section].size(); ++i) {
      json& v = r[section][i];
      const std::string path = json_path(section, i);
      json shape_json;
      Shape sh = parse_shape(v["shape"], file, json_path(path, "shape"), base_dir, &shape_json);
      v["shape"] = shape_json;
      add(v, path, std::move(sh));
    }
  };
  shapes_of("regions", [&](const json& v, const std::string& path, Shape sh) {
    RegionDesc d{std::move(sh), v.value("material", std::string()), {}};
    if (!v.contains("material") && !v.contains("attributes"))
      fail(file, path, "expected 'material', 'attributes' or both");
    if (!d.material.empty()) check_material(s, d.material, file, json_path(path, "material"));
    if (v.contains("attributes"))
      for (const auto& [key, value] : v["attributes"].items()) {
        const std::string apath = json_path(json_path(path, "attributes"), key);
        if (!value.is_number() || !std::isfinite(value.get<double>()))
          fail(file, apath, "expected a number, got " + describe_json(value));
        d.attributes.emplace_back(key, value.get<double>());
      }
    s.regions.push_back(std::move(d));
  });
  shapes_of("fixed", [&](const json&, const std::string&, Shape sh) { s.fixed.push_back(FixedDesc{std::move(sh)}); });
  shapes_of("drains", [&](const json&, const std::string&, Shape sh) { s.drains.push_back(DrainDesc{std::move(sh)}); });

  // handles
  {
    std::set<std::string> names;
    for (std::size_t i = 0; i < r["handles"].size(); ++i) {
      json& v = r["handles"][i];
      const std::string path = json_path("handles", i);
      HandleDesc h;
      if (!v.contains("name")) v["name"] = "handle" + std::to_string(i);
      h.name = v["name"].get<std::string>();
      check_name(h.name, file, json_path(path, "name"));
      if (!names.insert(h.name).second)
        fail(file, json_path(path, "name"), "duplicate handle name '" + h.name + "' (names must be unique)");
      json shape_json;
      h.shape = parse_shape(v["shape"], file, json_path(path, "shape"), base_dir, &shape_json);
      v["shape"] = shape_json;
      const json& p = v["path"];
      if (p.empty()) fail(file, json_path(path, "path"), "expected at least one keyframe, got an empty array");
      for (std::size_t k = 0; k < p.size(); ++k) {
        Keyframe f{p[k]["time"].get<double>(), json_to_vec3(p[k]["offset"])};
        if (k > 0 && !(f.time > h.path.back().time)) {
          fail(file, json_path(json_path(json_path(path, "path"), k), "time"),
               "expected a time > " + format_number(h.path.back().time) + " (keyframe times must increase), got " +
                   format_number(f.time));
        }
        h.path.push_back(f);
      }
      s.handles.push_back(std::move(h));
    }
  }

  // colliders
  {
    json out = json::array();
    for (std::size_t i = 0; i < r["colliders"].size(); ++i) {
      const std::string path = json_path("colliders", i);
      std::string type;
      json v = validate_typed(r["colliders"][i], file, path, collider_schemas(), &type);
      ColliderDesc c;
      if (!v.contains("name")) v["name"] = "collider" + std::to_string(i);
      c.name = v["name"].get<std::string>();
      for (const auto& other : s.colliders)
        if (other.name == c.name)
          fail(file, json_path(path, "name"), "duplicate collider name '" + c.name + "' (names must be unique)");
      if (type == "plane") {
        c.type = ColliderDesc::Type::Plane;
        c.point = json_to_vec3(v["point"]);
        const Vec3 n = json_to_vec3(v["normal"]);
        if (!(n.norm() > 0)) fail(file, json_path(path, "normal"), "expected a nonzero vector, got [0,0,0]");
        c.normal = n.normalized();
      } else if (type == "box") {
        c.type = ColliderDesc::Type::Box;
        c.min = json_to_vec3(v["min"]), c.max = json_to_vec3(v["max"]);
        check_min_below_max(c.min, c.max, file, json_path(path, "max"));
      } else if (type == "sphere") {
        c.type = ColliderDesc::Type::Sphere;
        c.center = json_to_vec3(v["center"]), c.radius = v["radius"].get<double>();
      } else {
        c.type = ColliderDesc::Type::Capsule;
        c.a = json_to_vec3(v["a"]), c.b = json_to_vec3(v["b"]), c.radius = v["radius"].get<double>();
      }
      c.friction = v["friction"].get<double>();
      c.roughness = v["roughness"].get<double>();
      if (v.contains("stiffness")) c.stiffness = v["stiffness"].get<double>();
      if (v.contains("damping")) c.damping = v["damping"].get<double>();
      s.colliders.push_back(c);
      out.push_back(v);
    }
    r["colliders"] = out;
  }

  // emitters
  for (std::size_t i = 0; i < r["emitters"].size(); ++i) {
    const json& v = r["emitters"][i];
    const std::string path = json_path("emitters", i);
    EmitterDesc e;
    e.material = v["material"].get<std::string>();
    check_material(s, e.material, file, json_path(path, "material"));
    e.position = json_to_vec3(v["position"]);
    check_inside_domain(Aabb{e.position, e.position}, s, file, json_path(path, "position"), "the position");
    const Vec3 dir = json_to_vec3(v["direction"]);
    if (!(dir.norm() > 0)) fail(file, json_path(path, "direction"), "expected a nonzero vector, got [0,0,0]");
    e.direction = dir.normalized();
    e.spread = v["spread"].get<double>();
    e.rate = v["rate"].get<double>();
    e.speed = v["speed"].get<double>();
    e.spacing = v["spacing"].get<double>() * s.solver.spacing_scale;
    check_support(s, e.spacing, file, json_path(path, "spacing"));
    e.radius = v["radius"].get<double>();
    e.start = v["start"].get<double>();
    if (v.contains("stop")) {
      e.stop = v["stop"].get<double>();
      if (!(*e.stop > e.start))
        fail(file, json_path(path, "stop"),
             "expected a time > start (" + format_number(e.start) + "), got " + format_number(*e.stop));
    }
    s.emitters.push_back(e);
  }

  // probes
  {
    std::set<std::string> names;
    for (std::size_t i = 0; i < r["probes"].size(); ++i) {
      const json& v = r["probes"][i];
      const std::string path = json_path("probes", i);
      ProbeDesc p{v["name"].get<std::string>(), json_to_vec3(v["point"])};
      check_name(p.name, file, json_path(path, "name"));
      if (!names.insert(p.name).second)
        fail(file, json_path(path, "name"), "duplicate probe name '" + p.name + "' (names must be unique)");
      check_inside_domain(Aabb{p.point, p.point}, s, file, json_path(path, "point"), "the point");
      s.probes.push_back(p);
    }
  }

  // cuts and cut paths
  {
    std::set<std::string> names;
    auto unique_name = [&](json& v, const std::string& path, const std::string& fallback) {
      if (!v.contains("name")) v["name"] = fallback;
      const std::string name = v["name"].get<std::string>();
      check_name(name, file, json_path(path, "name"));
      if (!names.insert(name).second)
        fail(file, json_path(path, "name"), "duplicate cut name '" + name + "' (names must be unique)");
      return name;
    };
    for (std::size_t i = 0; i < r["cuts"].size(); ++i) {
      json& v = r["cuts"][i];
      const std::string path = json_path("cuts", i);
      CutDesc c;
      c.name = unique_name(v, path, "cut" + std::to_string(i));
      c.time = v["time"].get<double>();
      c.center = json_to_vec3(v["center"]);
      const Vec3 axis = json_to_vec3(v["axis"]);
      if (!(axis.norm() > 0)) fail(file, json_path(path, "axis"), "expected a nonzero vector, got [0,0,0]");
      c.axis = axis.normalized();
      c.radius = v["radius"].get<double>();
      c.rigidity = v["rigidity"].get<double>();
      c.growth_steps = v["growth_steps"].get<int>();
      s.cuts.push_back(c);
    }
    for (std::size_t i = 0; i < r["cut_paths"].size(); ++i) {
      json& v = r["cut_paths"][i];
      const std::string path = json_path("cut_paths", i);
      CutPathDesc c;
      c.name = unique_name(v, path, "path" + std::to_string(i));
      c.start = v["start"].get<double>();
      c.end = v["end"].get<double>();
      if (!(c.end > c.start))
        fail(file, json_path(path, "end"),
             "expected a time > start (" + format_number(c.start) + "), got " + format_number(c.end));
      const json& pts = v["points"];
      if (pts.size() < 2) fail(file, json_path(path, "points"), "expected at least two points, got " + describe_json(pts));
      const Vec3 depth = json_to_vec3(v["depth"]);
      if (!(depth.norm() > 0)) fail(file, json_path(path, "depth"), "expected a nonzero vector, got [0,0,0]");
      c.depth = depth.normalized();
      for (std::size_t k = 0; k < pts.size(); ++k) {
        const std::string ppath = json_path(json_path(path, "points"), k);
        const json& q = pts[k];
        if (!q.is_array() || q.size() != 3 || !std::all_of(q.begin(), q.end(), [](const json& x) {
              return x.is_number() && std::isfinite(x.get<double>());
            }))
          fail(file, ppath, "expected an array of 3 numbers, got " + describe_json(q));
        c.points.push_back(json_to_vec3(q));
        if (k > 0) {
          const Vec3 t = c.points[k] - c.points[k - 1];
          if (!(t.norm() > 0)) fail(file, ppath, "repeats the previous point");
          if (t.normalized().cross(c.depth).norm() < 1e-6)
            fail(file, ppath, "this segment runs along 'depth': the cut plane would be undefined");
        }
      }
      c.radius = v["radius"].get<double>();
      c.rigidity = v["rigidity"].get<double>();
      c.spacing = v["spacing"].get<double>();
      if (c.spacing == 0) c.spacing = c.radius / 2;
      c.growth_steps = v["growth_steps"].get<int>();
      s.cut_paths.push_back(c);
    }
  }

  s.output.every = r["output"]["every"].get<int>();
  s.output.format = r["output"]["format"].get<std::string>();
  s.resolved = std::move(r);
  return s;
}

// --- reading and --set ---

json parse_json_text(const std::string& text, const std::string& file) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    // e.byte counts the characters read, up to the last one (1-based). After a number or a
    // literal that last one is the whitespace that ended the token: step back onto the token.
    std::size_t end = std::min<std::size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    while (end > 0 && (end == text.size() || std::isspace(static_cast<unsigned char>(text[end])))) --end;
    std::size_t line = 1, col = 1;
    for (std::size_t i = 0; i < end; ++i) {
      if (text[i] == '\n') ++line, col = 1;
      else ++col;
    }
    // Keep nlohmann's description, without its "[json.exception...] parse error at ...:" prefix.
    std::string what = e.what();
    const auto cut = what.find(": ", what.find("parse error"));
    if (cut != std::string::npos) what = what.substr(cut + 2);
    throw InputError(file, "line " + std::to_string(line) + ", column " + std::to_string(col) + ": JSON " + what);
  }
}

json read_json_file(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(path, "cannot read scene file: it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open scene file (not found or not readable)");
  std::ostringstream os;
  os << in.rdbuf();
  return parse_json_text(os.str(), path);
}

namespace {

bool is_bare_word(const std::string& s) {
  if (s.empty() || !(std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) return false;
  for (char c : s) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-' || c == '/' || c == '+'))
      return false;
  }
  return true;
}

}  // namespace

void apply_set(json& j, const std::string& kv, const std::string& file) {
  const std::string where = "--set " + kv;
  const auto eq = kv.find('=');
  if (eq == std::string::npos) throw InputError(file, where + ": expected KEY=VALUE (e.g. bodies.0.spacing=0.5)");
  const std::string key = kv.substr(0, eq), text = kv.substr(eq + 1);

  std::vector<std::string> segments;
  for (std::size_t start = 0;;) {
    const auto dot = key.find('.', start);
    segments.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  for (const auto& seg : segments)
    if (seg.empty()) throw InputError(file, where + ": expected a dotted path like bodies.0.spacing, got '" + key + "'");

  json value;
  try {
    value = json::parse(text);
  } catch (const json::parse_error&) {
    if (!is_bare_word(text)) {
      throw InputError(file, key + ": --set value '" + text +
                                 "' is not a JSON literal (numbers, true/false, null, [..], {..}, \"text\"; a bare "
                                 "word starting with a letter is taken as a string)");
    }
    value = text;
  }

  // Walk without changing anything, so a failing override leaves `j` as it was.
  json* node = &j;
  std::string path;
  std::size_t missing = segments.size();  // first segment whose key is absent
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const std::string& seg = segments[i];
    const std::string parent = path.empty() ? "the scene" : "'" + path + "'";
    path = json_path(path, seg);
    if (node->is_object()) {
      auto it = node->find(seg);
      if (it == node->end()) {
        missing = i;
        break;
      }
      node = &*it;
    } else if (node->is_array()) {
      if (seg.find_first_not_of("0123456789") != std::string::npos || seg.size() > 9)
        throw InputError(file, path + ": expected an array index into " + parent + ", got '" + seg + "' (" + where + ")");
      const std::size_t idx = std::stoul(seg);
      if (idx >= node->size())
        throw InputError(file, path + ": index " + seg + " is past the end of " + parent + " (" +
                                   std::to_string(node->size()) + " elements) (" + where + ")");
      node = &(*node)[idx];
    } else {
      throw InputError(file, path + ": " + parent + " is " + describe_json(*node) + ", which has no member '" + seg +
                                 "' (" + where + ")");
    }
  }
  if (missing == segments.size()) {
    *node = value;
    return;
  }
  // Absent keys become objects (the last one the value); validation then rejects any the
  // schema lacks, with this same path. Array elements are never created.
  for (std::size_t i = missing + 1; i < segments.size(); ++i) {
    if (segments[i].find_first_not_of("0123456789") == std::string::npos) {
      std::string p;
      for (std::size_t k = 0; k <= i; ++k) p = json_path(p, segments[k]);
      throw InputError(file, p + ": index " + segments[i] + " into an array that does not exist (" + where + ")");
    }
  }
  for (std::size_t i = missing; i + 1 < segments.size(); ++i) node = &((*node)[segments[i]] = json::object());
  (*node)[segments.back()] = value;
}

Scene load_scene(const std::string& path, const MaterialRegistry& kinds, const std::vector<std::string>& set_overrides) {
  json j = read_json_file(path);
  if (!set_overrides.empty() && !j.is_object())
    throw InputError(path, "(top level): expected object, got " + describe_json(j));
  for (const auto& kv : set_overrides) apply_set(j, kv, path);
  return parse_scene(j, path, kinds);
}

}  // namespace sph
