#include "common/schema.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace sph {

using nlohmann::json;

namespace {

std::string type_name(FieldType t) {
  switch (t) {
    case FieldType::Number: return "number";
    case FieldType::Integer: return "integer";
    case FieldType::Boolean: return "boolean";
    case FieldType::String: return "string";
    case FieldType::Vec3: return "array of 3 numbers";
    case FieldType::Object: return "object";
    case FieldType::Array: return "array";
    case FieldType::Any: return "any value";
  }
  return "?";
}

// Shortest text that reads back as the same double (for "got -1", "> 0").
std::string number_text(double x) { return format_number(x); }

std::string range_text(const FieldSpec& f) {
  if (!f.min && !f.max) return "";
  if (f.min && f.max) {
    return std::string(" in ") + (f.min_exclusive ? "(" : "[") + number_text(*f.min) + ", " +
           number_text(*f.max) + (f.max_exclusive ? ")" : "]");
  }
  if (f.min) return std::string(f.min_exclusive ? " > " : " >= ") + number_text(*f.min);
  return std::string(f.max_exclusive ? " < " : " <= ") + number_text(*f.max);
}

bool in_range(const FieldSpec& f, double x) {
  if (f.min && (f.min_exclusive ? !(x > *f.min) : !(x >= *f.min))) return false;
  if (f.max && (f.max_exclusive ? !(x < *f.max) : !(x <= *f.max))) return false;
  return true;
}

[[noreturn]] void fail(const std::string& file, const std::string& path, const std::string& what) {
  throw InputError(file, path + ": " + what);
}

[[noreturn]] void fail_expected(const std::string& file, const std::string& path,
                                const std::string& expected, const json& got) {
  fail(file, path, "expected " + expected + ", got " + describe_json(got));
}

// Checks one present value against its spec; returns the normalised value.
json check_value(const FieldSpec& f, const json& v, const std::string& file, const std::string& path) {
  switch (f.type) {
    case FieldType::Number: {
      if (!v.is_number()) fail_expected(file, path, "number" + range_text(f), v);
      const double x = v.get<double>();
      if (!std::isfinite(x) || !in_range(f, x)) fail_expected(file, path, "number" + range_text(f), v);
      return v;
    }
    case FieldType::Integer: {
      const std::string want = "integer" + range_text(f);
      if (v.is_number_unsigned()) {
        // nlohmann stores every non-negative integer literal as unsigned.
        if (!in_range(f, v.get<double>())) fail_expected(file, path, want, v);
        return v;
      }
      if (v.is_number_integer()) {
        if (!in_range(f, static_cast<double>(v.get<std::int64_t>()))) fail_expected(file, path, want, v);
        return v;
      }
      if (v.is_number_float()) {
        const double x = v.get<double>();
        // 1e6 or 100.0 are integers written as floating literals: accept them exactly.
        if (std::isfinite(x) && x == std::floor(x) && std::fabs(x) < 9.0e15 && in_range(f, x))
          return json(static_cast<std::int64_t>(x));
      }
      fail_expected(file, path, want, v);
    }
    case FieldType::Boolean:
      if (!v.is_boolean()) fail_expected(file, path, "boolean (true or false)", v);
      return v;
    case FieldType::String: {
      if (!v.is_string()) fail_expected(file, path, "string", v);
      if (!f.choices.empty() &&
          std::find(f.choices.begin(), f.choices.end(), v.get<std::string>()) == f.choices.end()) {
        std::string list;
        for (const auto& c : f.choices) list += (list.empty() ? "'" : ", '") + c + "'";
        std::string msg = "expected one of " + list + ", got " + describe_json(v);
        const std::string near = closest_name(v.get<std::string>(), f.choices);
        if (!near.empty()) msg += "; did you mean '" + near + "'?";
        fail(file, path, msg);
      }
      return v;
    }
    case FieldType::Vec3: {
      const std::string want = "array of 3 numbers" + (range_text(f).empty() ? "" : " each" + range_text(f));
      if (!v.is_array() || v.size() != 3) fail_expected(file, path, want, v);
      for (std::size_t i = 0; i < 3; ++i) {
        if (!v[i].is_number() || !std::isfinite(v[i].get<double>()) || !in_range(f, v[i].get<double>()))
          fail_expected(file, json_path(path, i), "number" + range_text(f), v[i]);
      }
      return v;
    }
    case FieldType::Object:
      if (!v.is_object()) fail_expected(file, path, "object", v);
      return f.schema ? f.schema->validate(v, file, path) : v;
    case FieldType::Array: {
      if (!v.is_array()) fail_expected(file, path, "array", v);
      if (!f.schema) return v;
      json out = json::array();
      for (std::size_t i = 0; i < v.size(); ++i) {
        const std::string p = json_path(path, i);
        if (!v[i].is_object()) fail_expected(file, p, "object", v[i]);
        out.push_back(f.schema->validate(v[i], file, p));
      }
      return out;
    }
    case FieldType::Any:
      return v;
  }
  return v;
}

}  // namespace

Schema& Schema::field(FieldSpec spec) {
  fields_.push_back(std::move(spec));
  return *this;
}

const FieldSpec* Schema::find(const std::string& name) const {
  for (const auto& f : fields_)
    if (f.name == name) return &f;
  return nullptr;
}

json Schema::validate(const json& in, const std::string& file, const std::string& path) const {
  if (!in.is_object()) fail(file, path.empty() ? "(top level)" : path, "expected object, got " + describe_json(in));

  // Unknown keys first: a misspelt key usually explains a "required field missing" below.
  std::vector<std::string> names;
  for (const auto& f : fields_) names.push_back(f.name);
  for (auto it = in.begin(); it != in.end(); ++it) {
    if (find(it.key())) continue;
    std::string msg = "unknown key";
    const std::string near = closest_name(it.key(), names);
    if (!near.empty()) {
      msg += "; did you mean '" + near + "'?";
    } else {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      msg += names.empty() ? "; no keys are allowed here" : "; valid keys: " + list;
    }
    fail(file, json_path(path, it.key()), msg);
  }

  json out = json::object();
  for (const auto& f : fields_) {
    const std::string p = json_path(path, f.name);
    auto it = in.find(f.name);
    if (it == in.end() || (it->is_null() && !f.default_value.is_null())) {
      // Absent (or null where a default exists): the default, itself checked, so nested
      // object defaults get their own defaults filled in.
      if (!f.default_value.is_null()) {
        out[f.name] = check_value(f, f.default_value, file, p);
      } else if (!f.optional) {
        fail(file, p, "required field missing (expected " + type_name(f.type) + range_text(f) + ")");
      }
      continue;
    }
    if (it->is_null() && f.optional) continue;  // explicit null = absent
    out[f.name] = check_value(f, *it, file, p);
  }
  return out;
}

void MaterialRegistry::add(const std::string& kind, Schema schema) { kinds_[kind] = std::move(schema); }

void MaterialRegistry::add_field(const std::string& kind, FieldSpec spec) {
  const auto it = kinds_.find(kind);
  if (it == kinds_.end()) throw std::logic_error("add_field: no material kind '" + kind + "'");
  it->second.field(std::move(spec));
}

void MaterialRegistry::add_preset(Preset preset) {
  if (find_preset(preset.name)) throw std::logic_error("add_preset: preset '" + preset.name + "' twice");
  presets_.push_back(std::move(preset));
}

void MaterialRegistry::add_quality_defaults(const std::string& kind, const std::string& level, nlohmann::json fields) {
  if (!find(kind)) throw std::logic_error("add_quality_defaults: no kind '" + kind + "'");
  quality_defaults_[{kind, level}] = std::move(fields);
}

const nlohmann::json* MaterialRegistry::quality_defaults(const std::string& kind, const std::string& level) const {
  const auto it = quality_defaults_.find({kind, level});
  return it == quality_defaults_.end() ? nullptr : &it->second;
}

const MaterialRegistry::Preset* MaterialRegistry::find_preset(const std::string& name) const {
  for (const auto& p : presets_)
    if (p.name == name) return &p;
  return nullptr;
}

const Schema* MaterialRegistry::find(const std::string& kind) const {
  auto it = kinds_.find(kind);
  return it == kinds_.end() ? nullptr : &it->second;
}

std::vector<std::string> MaterialRegistry::kinds() const {
  std::vector<std::string> out;
  for (const auto& [k, s] : kinds_) out.push_back(k);
  return out;
}

std::string format_number(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::string json_path(const std::string& parent, const std::string& child) {
  return parent.empty() ? child : parent + "." + child;
}

std::string json_path(const std::string& parent, std::size_t index) {
  return json_path(parent, std::to_string(index));
}

std::string describe_json(const json& v) {
  auto clip = [](std::string s) { return s.size() > 40 ? s.substr(0, 37) + "..." : s; };
  switch (v.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return std::string("boolean ") + (v.get<bool>() ? "true" : "false");
    case json::value_t::string: return "string " + clip(v.dump());
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float: return "number " + number_text(v.get<double>());
    case json::value_t::object: return "object " + clip(v.dump());
    case json::value_t::array: return "array of " + std::to_string(v.size()) + " " + clip(v.dump());
    default: return clip(v.dump());
  }
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

std::string closest_name(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_d = static_cast<std::size_t>(-1);
  for (const auto& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (d < best_d) best_d = d, best = c;  // first of equals wins: schema order
  }
  // A typo changes a few characters; beyond a third of the word it is another word.
  const std::size_t limit = std::max<std::size_t>(1, std::max(word.size(), best.size()) / 3);
  return best_d <= limit ? best : "";
}

Vec3 json_to_vec3(const json& v) { return Vec3(v.at(0).get<double>(), v.at(1).get<double>(), v.at(2).get<double>()); }

std::string schema_markdown(const Schema& schema) {
  std::ostringstream os;
  os << "| field | type | unit | default | range | meaning |\n|---|---|---|---|---|---|\n";
  for (const auto& f : schema.fields()) {
    std::string range = range_text(f);
    if (!range.empty()) range = range.substr(1);
    if (!f.choices.empty()) {
      for (const auto& c : f.choices) range += (range.empty() ? "`" : ", `") + c + "`";
    }
    std::string def = "required";
    if (!f.default_value.is_null()) {
      def = "`";
      def += f.default_value.dump();
      def += "`";
    } else if (f.optional) {
      def = "(absent)";
    }
    os << "| `" << f.name << "` | " << type_name(f.type) << " | " << f.unit << " | " << def << " | "
       << range << " | " << f.description << " |\n";
  }
  return os.str();
}

}  // namespace sph
