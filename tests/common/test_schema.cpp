#include <gtest/gtest.h>

#include "common/schema.h"

namespace sph {
namespace {

using nlohmann::json;

// The message of the InputError `f` throws ("" if it throws nothing).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

FieldSpec spec(const std::string& name, FieldType t, json def = nullptr) {
  FieldSpec f;
  f.name = name, f.type = t, f.default_value = std::move(def);
  return f;
}

Schema water_schema() {
  FieldSpec rho = spec("rest_density", FieldType::Number, 1000.0);
  rho.min = 0, rho.min_exclusive = true;
  FieldSpec visc = spec("viscosity", FieldType::Number, 0.2);
  visc.min = 0;
  FieldSpec stiff = spec("stiffness", FieldType::Number);  // required
  stiff.min = 0, stiff.min_exclusive = true;
  Schema s;
  s.field(rho).field(visc).field(stiff);
  return s;
}

TEST(Schema, FillsDefaultsAndKeepsGivenValues) {
  const json out = water_schema().validate(json{{"stiffness", 3}}, "f.json", "materials.water");
  EXPECT_EQ(out, (json{{"rest_density", 1000.0}, {"viscosity", 0.2}, {"stiffness", 3}}));
  const json out2 = water_schema().validate(json{{"stiffness", 3}, {"viscosity", 0.0}}, "f.json", "m");
  EXPECT_EQ(out2["viscosity"], 0.0);  // an inclusive minimum admits the bound
}

TEST(Schema, RequiredFieldMissingNamesThePath) {
  EXPECT_EQ(error_of([] { water_schema().validate(json::object(), "f.json", "materials.water"); }),
            "f.json: materials.water.stiffness: required field missing (expected number > 0)");
}

TEST(Schema, UnknownKeySuggestsTheClosestName) {
  EXPECT_EQ(error_of([] {
              water_schema().validate(json{{"stiffness", 3}, {"viscosty", 1}}, "f.json", "materials.water");
            }),
            "f.json: materials.water.viscosty: unknown key; did you mean 'viscosity'?");
  // Nothing close: the valid keys are listed instead.
  EXPECT_EQ(error_of([] { water_schema().validate(json{{"stiffness", 3}, {"colour", 1}}, "f.json", "m"); }),
            "f.json: m.colour: unknown key; valid keys: rest_density, viscosity, stiffness");
}

TEST(Schema, RangesAreCheckedWithTheirBoundsInTheMessage) {
  EXPECT_EQ(error_of([] { water_schema().validate(json{{"stiffness", -1}}, "f.json", "w"); }),
            "f.json: w.stiffness: expected number > 0, got number -1");
  EXPECT_EQ(error_of([] { water_schema().validate(json{{"stiffness", 0}}, "f.json", "w"); }),
            "f.json: w.stiffness: expected number > 0, got number 0");
  FieldSpec j = spec("jitter", FieldType::Number, 0.0);
  j.min = 0, j.max = 1, j.max_exclusive = true;
  Schema s;
  s.field(j);
  EXPECT_EQ(error_of([&] { s.validate(json{{"jitter", 1}}, "f.json", "bodies.0"); }),
            "f.json: bodies.0.jitter: expected number in [0, 1), got number 1");
  EXPECT_EQ(s.validate(json{{"jitter", 0.999}}, "f.json", "")["jitter"], 0.999);
  EXPECT_NE(error_of([&] { s.validate(json{{"jitter", -0.5}}, "f.json", ""); }), "");
}

TEST(Schema, TypesAreChecked) {
  Schema s;
  FieldSpec n = spec("n", FieldType::Integer, 1);
  n.min = 0;
  FieldSpec fmt = spec("format", FieldType::String, "vtp");
  fmt.choices = {"vtp", "ply", "both"};
  s.field(spec("x", FieldType::Number, 0.0))
      .field(n)
      .field(spec("on", FieldType::Boolean, false))
      .field(fmt)
      .field(spec("g", FieldType::Vec3, json::array({0, 0, -9.8})))
      .field(spec("any", FieldType::Any, 0));
  EXPECT_EQ(error_of([&] { s.validate(json{{"x", "fast"}}, "f", "p"); }), "f: p.x: expected number, got string \"fast\"");
  EXPECT_EQ(error_of([&] { s.validate(json{{"x", true}}, "f", "p"); }), "f: p.x: expected number, got boolean true");
  EXPECT_EQ(error_of([&] { s.validate(json{{"n", 1.5}}, "f", "p"); }), "f: p.n: expected integer >= 0, got number 1.5");
  EXPECT_EQ(error_of([&] { s.validate(json{{"n", -2}}, "f", "p"); }), "f: p.n: expected integer >= 0, got number -2");
  EXPECT_EQ(error_of([&] { s.validate(json{{"on", 1}}, "f", "p"); }),
            "f: p.on: expected boolean (true or false), got number 1");
  EXPECT_EQ(error_of([&] { s.validate(json{{"format", "vtk"}}, "f", "output"); }),
            "f: output.format: expected one of 'vtp', 'ply', 'both', got string \"vtk\"; did you mean 'vtp'?");
  EXPECT_EQ(error_of([&] { s.validate(json{{"g", json::array({0, -9.8})}}, "f", "solver"); }),
            "f: solver.g: expected array of 3 numbers, got array of 2 [0,-9.8]");
  EXPECT_EQ(error_of([&] { s.validate(json{{"g", json::array({0, "a", 1})}}, "f", "solver"); }),
            "f: solver.g.1: expected number, got string \"a\"");
  EXPECT_EQ(error_of([&] { s.validate(json::array({1}), "f", ""); }),
            "f: (top level): expected object, got array of 1 [1]");
  // An integral floating literal is an integer, stored as one.
  const json out = s.validate(json{{"n", 1e3}, {"any", json::array({"x"})}}, "f", "");
  EXPECT_TRUE(out["n"].is_number_integer());
  EXPECT_EQ(out["n"], 1000);
  EXPECT_EQ(out["any"], json::array({"x"}));
}

TEST(Schema, NestedObjectsAndArraysReportFullPaths) {
  auto point = std::make_shared<Schema>();
  FieldSpec r = spec("radius", FieldType::Number, 1.0);
  r.min = 0, r.min_exclusive = true;
  point->field(spec("name", FieldType::String)).field(r);
  FieldSpec list = spec("items", FieldType::Array, json::array());
  list.schema = point;
  FieldSpec inner = spec("inner", FieldType::Object, json::object());
  inner.schema = point;
  Schema s;
  s.field(list).field(inner);
  EXPECT_EQ(error_of([&] {
              s.validate(json{{"items", json::array({json{{"name", "a"}}, json{{"name", "b"}, {"radius", -1}}})}}, "f",
                         "top");
            }),
            "f: top.items.1.radius: expected number > 0, got number -1");
  // The default of a nested object is validated too: its own defaults are filled in, and
  // here its required "name" is missing.
  EXPECT_EQ(error_of([&] { s.validate(json::object(), "f", ""); }), "f: inner.name: required field missing (expected string)");
  const json out = s.validate(json{{"inner", json{{"name", "c"}}}, {"items", json::array({json{{"name", "a"}}})}}, "f", "");
  EXPECT_EQ(out["inner"], (json{{"name", "c"}, {"radius", 1.0}}));
  EXPECT_EQ(out["items"][0], (json{{"name", "a"}, {"radius", 1.0}}));
}

TEST(Schema, OptionalFieldsWithoutDefaultStayAbsent) {
  FieldSpec steps = spec("steps", FieldType::Integer);
  steps.optional = true;
  Schema s;
  s.field(steps);
  EXPECT_FALSE(s.validate(json::object(), "f", "").contains("steps"));
  EXPECT_EQ(s.validate(json{{"steps", 5}}, "f", "")["steps"], 5);
}

TEST(Schema, EditDistanceAndClosestName) {
  EXPECT_EQ(edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(edit_distance("viscosty", "viscosity"), 1u);
  EXPECT_EQ(edit_distance("ab", "ba"), 1u);  // transposition
  EXPECT_EQ(edit_distance("", "abc"), 3u);
  EXPECT_EQ(closest_name("smoothing_raduis", {"dt", "smoothing_radius", "particle_radius"}), "smoothing_radius");
  EXPECT_EQ(closest_name("colour", {"dt", "steps"}), "");
}

TEST(Schema, MaterialRegistry) {
  MaterialRegistry reg;
  reg.add("fluid", water_schema());
  reg.add("elastic", Schema{});
  EXPECT_EQ(reg.kinds(), (std::vector<std::string>{"elastic", "fluid"}));
  ASSERT_NE(reg.find("fluid"), nullptr);
  EXPECT_EQ(reg.find("fluid")->fields().size(), 3u);
  EXPECT_EQ(reg.find("plasma"), nullptr);
}

TEST(Schema, MarkdownTableListsEveryField) {
  const std::string md = schema_markdown(water_schema());
  EXPECT_NE(md.find("| `rest_density` | number |  | `1000.0` | > 0 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| `stiffness` | number |  | required | > 0 |"), std::string::npos) << md;
}

}  // namespace
}  // namespace sph
