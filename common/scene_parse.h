// Reading scene files (JSON, docs/scene-format.md) into a validated sph::Scene.
// Every problem is an InputError naming the file and the JSON path in --set syntax
// ("bodies.0.spacing: expected number > 0, got number -0.01").
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/scene.h"
#include "common/schema.h"
#include "common/shapes.h"

namespace sph {

// Reads `path`, applies the --set overrides in order (before validation), validates, and
// resolves relative file paths against the scene file's folder.
Scene load_scene(const std::string& path, const MaterialRegistry& kinds,
                 const std::vector<std::string>& set_overrides = {});

// Validates a scene already in memory. Relative file paths are resolved against the folder
// of `file` (the current folder when `file` is empty); `file` also prefixes every message.
// Scene::resolved is `j` with every default filled in and file paths made absolute, so
// parse_scene(scene.resolved, ...) gives the same scene again.
Scene parse_scene(const nlohmann::json& j, const std::string& file, const MaterialRegistry& kinds);

// Applies one "--set KEY=VALUE": KEY a dotted path with numeric array indices
// ("bodies.0.spacing"), VALUE a JSON literal (0.5, [0,0,-9.8], true, "text"). A bare word
// that is not JSON (ply, fluid, meshes/bunny.obj: a letter or '_' first, then letters,
// digits and _ . - / +) is taken as a string, so shells need no nested quotes; anything
// else that is not JSON is an error. An array index must be inside the array (elements are
// never created). Absent object keys on the path are created (objects, the last one the
// value), and validation then rejects any the schema lacks, with the same path: so an
// override can set a known optional key but never smuggle in an unknown one. Errors name
// the path; a failing override leaves `j` unchanged.
void apply_set(nlohmann::json& j, const std::string& key_equals_value, const std::string& file);

// Parses JSON text; a syntax error becomes InputError("FILE:LINE:COLUMN", ...).
nlohmann::json parse_json_text(const std::string& text, const std::string& file);
// Reads and parses a JSON file (InputError if it cannot be read).
nlohmann::json read_json_file(const std::string& path);

// Validates one shape object (box, sphere, cylinder, capsule, mesh; docs/scene-format.md)
// at `path` and builds it; a mesh file is resolved against `base_dir` and loaded. When
// `resolved` is given it receives the shape's JSON with defaults and the absolute path.
Shape parse_shape(const nlohmann::json& in, const std::string& file, const std::string& path,
                  const std::string& base_dir, nlohmann::json* resolved = nullptr);

// The schema of the generic top level (sections whose layout depends on a "type" or a
// material kind are checked by the parser itself). For documentation and tools.
const Schema& scene_schema();

}  // namespace sph
