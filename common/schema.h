// A small typed schema for JSON objects: field types, ranges, choices, defaults and units.
// common/ validates the generic scene parts with it; each material kind registers one for
// its own parameters (MaterialRegistry), so common/ stays material-free.
//
// Paths in messages use the `--set` syntax: dotted, with numeric array indices
// ("bodies.0.spacing", "materials.water.rest_density").
#pragma once

#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/types.h"

namespace sph {

enum class FieldType { Number, Integer, Boolean, String, Vec3, Object, Array, Any };

class Schema;

struct FieldSpec {
  std::string name;
  FieldType type = FieldType::Number;
  nlohmann::json default_value = nullptr;  // null: required (unless `optional`)
  std::optional<double> min, max;          // Number, Integer, and each Vec3 component
  bool min_exclusive = false, max_exclusive = false;
  std::vector<std::string> choices;        // for strings
  std::string unit, description;
  // Added beyond the minimal spec:
  bool optional = false;                   // absent and no default: stays absent
  std::shared_ptr<const Schema> schema;    // Object: its fields; Array: each element's fields
};

class Schema {
 public:
  Schema& field(FieldSpec spec);

  // Returns `in` with defaults filled in (Integer fields given as 3.0 become 3). Throws
  // sph::InputError(file, "<path>.<field>: expected ..., got ..."). Unknown keys are
  // rejected with the closest valid name: "materials.water.viscosty: unknown key; did you
  // mean 'viscosity'?". `path` is the path of `in` itself ("" for the top level).
  nlohmann::json validate(const nlohmann::json& in, const std::string& file,
                          const std::string& path) const;

  const std::vector<FieldSpec>& fields() const { return fields_; }
  const FieldSpec* find(const std::string& name) const;

 private:
  std::vector<FieldSpec> fields_;
};

// Material kind -> the schema of its parameters (the "kind" key itself is handled by the
// scene parser and is not part of the schema).
class MaterialRegistry {
 public:
  void add(const std::string& kind, Schema schema);
  const Schema* find(const std::string& kind) const;
  std::vector<std::string> kinds() const;  // sorted
  // Adds a field to a registered kind: a module above the kind's own (the tearing
  // subsystem's "tearing" block on elastic materials) extends its schema.
  void add_field(const std::string& kind, FieldSpec spec);

  // Named materials a scene starts from with {"preset": NAME, ...overrides}: a material
  // object (kind and fields) that the scene's own fields are merged over (JSON merge patch)
  // before validation. Registered by the layer that knows all their fields.
  struct Preset {
    std::string name, summary;
    nlohmann::json material;
  };
  void add_preset(Preset preset);
  const Preset* find_preset(const std::string& name) const;  // nullptr: none of that name
  const std::vector<Preset>& presets() const { return presets_; }

  // What a scene's "quality" level (common/quality.h) means for a kind's own parameters:
  // fields merged into each material of that kind that leaves them out.
  void add_quality_defaults(const std::string& kind, const std::string& level, nlohmann::json fields);
  const nlohmann::json* quality_defaults(const std::string& kind, const std::string& level) const;

 private:
  std::map<std::string, Schema> kinds_;
  std::vector<Preset> presets_;
  std::map<std::pair<std::string, std::string>, nlohmann::json> quality_defaults_;
};

// --- helpers shared by the scene parser and the material kinds ---

// "a.b" joined with the --set syntax; an empty parent gives just the child.
std::string json_path(const std::string& parent, const std::string& child);
std::string json_path(const std::string& parent, std::size_t index);

// Short description of a JSON value for messages: `string "abc"`, `number -1`, `array of 2`.
std::string describe_json(const nlohmann::json& v);

// Shortest text that reads back as the same double: 0, 0.25, 1e-05.
std::string format_number(double x);

// Optimal string alignment distance (Levenshtein plus adjacent transpositions).
std::size_t edit_distance(const std::string& a, const std::string& b);

// The candidate closest to `word` if it is close enough to be a plausible typo, else "".
std::string closest_name(const std::string& word, const std::vector<std::string>& candidates);

// A validated Vec3 field (an array of three numbers) as a vector.
Vec3 json_to_vec3(const nlohmann::json& v);

// Markdown table of a schema's fields (name, type, unit, default, range, meaning), for docs.
std::string schema_markdown(const Schema& schema);

}  // namespace sph
