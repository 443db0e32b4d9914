#include "common/frame_io.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace sph::io {

static_assert(std::endian::native == std::endian::little,
              "frame files are little-endian and written straight from memory");

namespace {

// ---------------------------------------------------------------------------------------
// Small shared helpers

std::string shortest(double v) {  // shortest decimal that reads back to the same double
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

bool parse_double(std::string_view s, double& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && !s.empty();
}

bool parse_int(std::string_view s, std::int64_t& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && !s.empty();
}

std::string read_whole_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path, "read error");
  return std::move(ss).str();
}

void append_raw(std::string& out, const void* data, std::size_t bytes) {
  out.append(static_cast<const char*>(data), bytes);
}

std::string xml_escape(const std::string& s) {
  std::string r;
  for (char c : s) {
    switch (c) {
      case '&': r += "&amp;"; break;
      case '<': r += "&lt;"; break;
      case '>': r += "&gt;"; break;
      case '"': r += "&quot;"; break;
      default: r += c;
    }
  }
  return r;
}

// ---------------------------------------------------------------------------------------
// A minimal XML reader for the headers we write: elements, attributes, comments and the
// <?xml?> declaration; text content is ignored.

struct XmlElement {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::vector<XmlElement> children;

  const std::string* attribute(const std::string& key) const {
    auto it = attributes.find(key);
    return it == attributes.end() ? nullptr : &it->second;
  }
  std::vector<const XmlElement*> all(const std::string& child_name) const {
    std::vector<const XmlElement*> r;
    for (const auto& c : children)
      if (c.name == child_name) r.push_back(&c);
    return r;
  }
};

class XmlParser {
 public:
  XmlParser(const std::string& path, std::string_view text) : path_(path), s_(text) {}

  // Parses the document's root element. If `stop_at` is non-empty, parsing stops right after
  // the start tag of the first element with that name (its position is stop_pos()).
  XmlElement parse_root(const std::string& stop_at = "") {
    stop_at_ = stop_at;
    skip_misc();
    if (!starts_with("<")) fail("expected the root element");
    XmlElement root;
    parse_element(root);
    if (!stopped_) {
      skip_misc();
      if (pos_ != s_.size()) fail("content after the root element");
    }
    return root;
  }
  // True if the text is exactly these end tags, separated by whitespace.
  bool only_end_tags(std::initializer_list<const char*> names) {
    for (const char* n : names) {
      skip_ws();
      const std::string t = std::string("</") + n;
      if (!starts_with(t)) return false;
      pos_ += t.size();
      skip_ws();
      if (!starts_with(">")) return false;
      ++pos_;
    }
    skip_ws();
    return pos_ == s_.size();
  }
  bool stopped() const { return stopped_; }
  std::size_t stop_pos() const { return stop_pos_; }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(path_, "malformed XML at byte " + std::to_string(pos_) + ": " + what);
  }
  bool starts_with(std::string_view p) const { return s_.substr(pos_, p.size()) == p; }
  void skip_ws() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  void skip_past(std::string_view end) {
    const auto e = s_.find(end, pos_);
    if (e == std::string_view::npos) fail("unterminated '" + std::string(end) + "'");
    pos_ = e + end.size();
  }
  // Whitespace, comments and processing instructions between elements.
  void skip_misc() {
    for (;;) {
      skip_ws();
      if (starts_with("<?")) skip_past("?>");
      else if (starts_with("<!--")) skip_past("-->");
      else return;
    }
  }
  std::string parse_name() {
    const std::size_t b = pos_;
    while (pos_ < s_.size()) {
      const char c = s_[pos_];
      if (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' || c == ':') ++pos_;
      else break;
    }
    if (pos_ == b) fail("expected a name");
    return std::string(s_.substr(b, pos_ - b));
  }
  std::string unescape(std::string_view v) {
    std::string r;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i] != '&') { r += v[i]; continue; }
      const auto semi = v.find(';', i);
      if (semi == std::string_view::npos) fail("bad entity");
      const auto ent = v.substr(i + 1, semi - i - 1);
      if (ent == "amp") r += '&';
      else if (ent == "lt") r += '<';
      else if (ent == "gt") r += '>';
      else if (ent == "quot") r += '"';
      else if (ent == "apos") r += '\'';
      else fail("unknown entity &" + std::string(ent) + ";");
      i = semi;
    }
    return r;
  }
  void parse_element(XmlElement& e) {
    ++pos_;  // '<'
    e.name = parse_name();
    for (;;) {
      skip_ws();
      if (pos_ >= s_.size()) fail("unterminated tag <" + e.name + ">");
      if (starts_with("/>")) { pos_ += 2; return; }
      if (s_[pos_] == '>') { ++pos_; break; }
      const std::string key = parse_name();
      skip_ws();
      if (!starts_with("=")) fail("expected '=' after attribute " + key);
      ++pos_;
      skip_ws();
      if (pos_ >= s_.size() || (s_[pos_] != '"' && s_[pos_] != '\'')) fail("expected a quoted value for " + key);
      const char q = s_[pos_++];
      const auto end = s_.find(q, pos_);
      if (end == std::string_view::npos) fail("unterminated attribute value");
      if (!e.attributes.emplace(key, unescape(s_.substr(pos_, end - pos_))).second)
        fail("duplicate attribute " + key);
      pos_ = end + 1;
    }
    if (!stop_at_.empty() && e.name == stop_at_) {
      stopped_ = true;
      stop_pos_ = pos_;
      return;
    }
    // Content: children and (ignored) text, up to the matching end tag.
    for (;;) {
      const auto lt = s_.find('<', pos_);
      if (lt == std::string_view::npos) fail("missing </" + e.name + ">");
      pos_ = lt;
      if (starts_with("<!--")) { skip_past("-->"); continue; }
      if (starts_with("<?")) { skip_past("?>"); continue; }
      if (starts_with("</")) {
        pos_ += 2;
        const std::string n = parse_name();
        if (n != e.name) fail("</" + n + "> closes <" + e.name + ">");
        skip_ws();
        if (!starts_with(">")) fail("expected '>'");
        ++pos_;
        return;
      }
      e.children.emplace_back();
      parse_element(e.children.back());
      if (stopped_) return;
    }
  }

  std::string path_;
  std::string_view s_;
  std::size_t pos_ = 0;
  std::string stop_at_;
  bool stopped_ = false;
  std::size_t stop_pos_ = 0;
};

// ---------------------------------------------------------------------------------------
// VTP writing

struct AppendedWriter {
  std::string data;  // the appended section (after '_')
  // Adds one block and returns its offset.
  std::size_t add(const void* bytes, std::size_t n) {
    const std::size_t offset = data.size();
    const std::uint64_t count = n;
    append_raw(data, &count, sizeof count);
    if (n) append_raw(data, bytes, n);
    return offset;
  }
};

std::string data_array_tag(const std::string& type, const std::string& name, int components,
                           std::size_t offset) {
  std::string t = "<DataArray type=\"" + type + "\" Name=\"" + xml_escape(name) + "\"";
  if (components != 1) t += " NumberOfComponents=\"" + std::to_string(components) + "\"";
  t += " format=\"appended\" offset=\"" + std::to_string(offset) + "\"/>\n";
  return t;
}

// ---------------------------------------------------------------------------------------
// VTP reading

struct VtkType {
  int size = 0;
  bool integer = false, is_signed = true;
};

VtkType vtk_type(const std::string& path, const std::string& t) {
  static const std::map<std::string, VtkType> types = {
      {"Int8", {1, true, true}},    {"UInt8", {1, true, false}},  {"Int16", {2, true, true}},
      {"UInt16", {2, true, false}}, {"Int32", {4, true, true}},   {"UInt32", {4, true, false}},
      {"Int64", {8, true, true}},   {"UInt64", {8, true, false}}, {"Float32", {4, false, true}},
      {"Float64", {8, false, true}}};
  auto it = types.find(t);
  if (it == types.end()) throw InputError(path, "unsupported DataArray type \"" + t + "\"");
  return it->second;
}

// Reads one little-endian value of type `t` at p as double or int64.
template <class T>
T load(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

std::int64_t load_int(const char* p, const VtkType& t, bool& overflow) {
  overflow = false;
  switch (t.size) {
    case 1: return t.is_signed ? std::int64_t{load<std::int8_t>(p)} : std::int64_t{load<std::uint8_t>(p)};
    case 2: return t.is_signed ? std::int64_t{load<std::int16_t>(p)} : std::int64_t{load<std::uint16_t>(p)};
    case 4: return t.is_signed ? std::int64_t{load<std::int32_t>(p)} : std::int64_t{load<std::uint32_t>(p)};
    default: {
      if (t.is_signed) return load<std::int64_t>(p);
      const auto u = load<std::uint64_t>(p);
      overflow = u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
      return static_cast<std::int64_t>(u);
    }
  }
}

double load_real(const char* p, const VtkType& t) {
  return t.size == 4 ? static_cast<double>(load<float>(p)) : load<double>(p);
}

struct VtpReader {
  std::string path;
  std::string file;
  std::size_t binary_start = 0;  // first byte after '_'
  int header_bytes = 8;          // UInt64 or UInt32 block headers

  // Decodes an appended DataArray of `tuples` tuples into an array.
  FrameArray read_array(const XmlElement& e, std::size_t tuples) const {
    FrameArray a;
    const std::string* name = e.attribute("Name");
    const std::string* type = e.attribute("type");
    const std::string* format = e.attribute("format");
    const std::string* offset_s = e.attribute("offset");
    if (!name || !type) throw InputError(path, "DataArray without Name or type");
    const std::string where = "DataArray \"" + *name + "\": ";
    if (!format || *format != "appended" || !offset_s)
      throw InputError(path, where + "only format=\"appended\" with an offset is supported");
    a.name = *name;
    const VtkType t = vtk_type(path, *type);
    a.integer = t.integer;
    std::int64_t comps = 1;
    if (const std::string* c = e.attribute("NumberOfComponents"))
      if (!parse_int(*c, comps) || comps < 1 || comps > 1024)
        throw InputError(path, where + "bad NumberOfComponents \"" + *c + "\"");
    a.components = static_cast<int>(comps);
    std::int64_t offset = 0;
    if (!parse_int(*offset_s, offset) || offset < 0) throw InputError(path, where + "bad offset");

    const std::size_t available = file.size() - binary_start;
    if (static_cast<std::uint64_t>(offset) + header_bytes > available)
      throw InputError(path, where + "offset " + *offset_s + " is past the end of the file");
    const char* p = file.data() + binary_start + offset;
    const std::uint64_t bytes = header_bytes == 8 ? load<std::uint64_t>(p) : load<std::uint32_t>(p);
    const std::uint64_t values = static_cast<std::uint64_t>(tuples) * a.components;
    if (bytes != values * t.size)
      throw InputError(path, where + "block holds " + std::to_string(bytes) + " bytes, expected " +
                                 std::to_string(values * t.size));
    if (static_cast<std::uint64_t>(offset) + header_bytes + bytes > available)
      throw InputError(path, where + "data runs past the end of the file");
    p += header_bytes;
    if (t.integer) {
      a.ints.resize(values);
      for (std::size_t i = 0; i < values; ++i) {
        bool overflow;
        a.ints[i] = load_int(p + i * t.size, t, overflow);
        if (overflow) throw InputError(path, where + "UInt64 value too large for Int64");
      }
    } else {
      a.reals.resize(values);
      // (memcpy of zero bytes from an empty vector's null data() is still undefined.)
      if (t.size == 8) {
        if (values > 0) std::memcpy(a.reals.data(), p, values * 8);
      } else {
        for (std::size_t i = 0; i < values; ++i) a.reals[i] = load_real(p + i * 4, t);
      }
    }
    return a;
  }
};

const XmlElement& only_child(const std::string& path, const XmlElement& parent, const std::string& name) {
  auto v = parent.all(name);
  if (v.size() != 1)
    throw InputError(path, "<" + parent.name + "> must hold exactly one <" + name + ">, found " +
                               std::to_string(v.size()));
  return *v.front();
}

// ---------------------------------------------------------------------------------------
// PLY reading

struct PlyType {
  int size = 0;
  bool integer = false, is_signed = true;
};

bool ply_type(const std::string& t, PlyType& out) {
  static const std::map<std::string, PlyType> types = {
      {"char", {1, true, true}},     {"int8", {1, true, true}},     {"uchar", {1, true, false}},
      {"uint8", {1, true, false}},   {"short", {2, true, true}},    {"int16", {2, true, true}},
      {"ushort", {2, true, false}},  {"uint16", {2, true, false}},  {"int", {4, true, true}},
      {"int32", {4, true, true}},    {"uint", {4, true, false}},    {"uint32", {4, true, false}},
      {"float", {4, false, true}},   {"float32", {4, false, true}}, {"double", {8, false, true}},
      {"float64", {8, false, true}}, {"int64", {8, true, true}},    {"uint64", {8, true, false}}};
  auto it = types.find(t);
  if (it == types.end()) return false;
  out = it->second;
  return true;
}

struct PlyProperty {
  std::string name;
  PlyType type;
  bool list = false;
  PlyType count_type;  // list only
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

std::vector<std::string_view> split_ws(std::string_view line) {
  std::vector<std::string_view> r;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    const std::size_t b = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > b) r.push_back(line.substr(b, i - b));
  }
  return r;
}

// Reads binary or ascii values one at a time, with bounds checks.
class PlyBody {
 public:
  PlyBody(const std::string& path, std::string_view data, bool ascii, bool big_endian)
      : path_(path), d_(data), ascii_(ascii), big_(big_endian) {}

  // Reads one value; integer types give `i`, float types `r`.
  void value(const PlyType& t, std::int64_t& i, double& r, const std::string& where) {
    if (ascii_) {
      const std::string_view tok = token(where);
      if (t.integer) {
        if (!parse_int(tok, i)) fail(where, "'" + std::string(tok) + "' is not an integer");
      } else if (!parse_double(tok, r)) {
        fail(where, "'" + std::string(tok) + "' is not a number");
      }
      return;
    }
    if (pos_ + t.size > d_.size()) fail(where, "file ends early");
    char b[8] = {};
    const char* src = d_.data() + pos_;
    for (int k = 0; k < t.size && k < 8; ++k) b[k] = big_ ? src[t.size - 1 - k] : src[k];
    pos_ += t.size;
    if (t.integer) {
      switch (t.size) {
        case 1: i = t.is_signed ? std::int64_t{load<std::int8_t>(b)} : std::int64_t{load<std::uint8_t>(b)}; break;
        case 2: i = t.is_signed ? std::int64_t{load<std::int16_t>(b)} : std::int64_t{load<std::uint16_t>(b)}; break;
        case 4: i = t.is_signed ? std::int64_t{load<std::int32_t>(b)} : std::int64_t{load<std::uint32_t>(b)}; break;
        default:
          if (t.is_signed) i = load<std::int64_t>(b);
          else {
            const auto u = load<std::uint64_t>(b);
            if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
              fail(where, "uint64 value too large");
            i = static_cast<std::int64_t>(u);
          }
      }
    } else {
      r = t.size == 4 ? static_cast<double>(load<float>(b)) : load<double>(b);
    }
  }

  void skip_list(const PlyProperty& p, const std::string& where) {
    std::int64_t n = 0;
    double unused;
    value(p.count_type, n, unused, where);
    if (n < 0) fail(where, "negative list length");
    for (std::int64_t k = 0; k < n; ++k) {
      std::int64_t i;
      double r;
      value(p.type, i, r, where);
    }
  }

  // Ascii: each element's values are on their own line; check nothing is left over.
  void end_line(const std::string& where) {
    if (!ascii_) return;
    while (pos_ < d_.size() && d_[pos_] != '\n') {
      if (!std::isspace(static_cast<unsigned char>(d_[pos_]))) fail(where, "too many values on the line");
      ++pos_;
    }
    if (pos_ < d_.size()) ++pos_;
  }

 private:
  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw InputError(path_, where + ": " + what);
  }
  std::string_view token(const std::string& where) {
    while (pos_ < d_.size() && (d_[pos_] == ' ' || d_[pos_] == '\t' || d_[pos_] == '\r')) ++pos_;
    if (pos_ >= d_.size() || d_[pos_] == '\n') fail(where, "too few values on the line");
    const std::size_t b = pos_;
    while (pos_ < d_.size() && !std::isspace(static_cast<unsigned char>(d_[pos_]))) ++pos_;
    return d_.substr(b, pos_ - b);
  }

  std::string path_;
  std::string_view d_;
  bool ascii_, big_;
  std::size_t pos_ = 0;
};

}  // namespace

// -----------------------------------------------------------------------------------------
// Frame

const FrameArray* Frame::find(const std::string& name) const {
  for (const auto& a : arrays)
    if (a.name == name) return &a;
  return nullptr;
}

void Frame::check() const {
  if (points.size() % 3 != 0) throw std::invalid_argument("frame points: size is not a multiple of 3");
  for (const auto& a : arrays) {
    if (a.name.empty()) throw std::invalid_argument("frame array without a name");
    if (a.components != 1 && a.components != 3)
      throw std::invalid_argument("frame array " + a.name + ": components must be 1 or 3");
    if (a.value_count() != size() * a.components || (a.integer ? !a.reals.empty() : !a.ints.empty()))
      throw std::invalid_argument("frame array " + a.name + ": holds " + std::to_string(a.value_count()) +
                                  " values for " + std::to_string(size()) + " particles");
  }
}

// -----------------------------------------------------------------------------------------
// Atomic files

void write_file_atomically(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot create " + tmp + ": " + std::strerror(errno));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw std::runtime_error(path + ": write failed");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw std::runtime_error(path + ": cannot rename " + tmp + ": " + ec.message());
  }
}

// -----------------------------------------------------------------------------------------
// VTP

void write_vtp(const std::string& path, const Frame& f) {
  f.check();
  const std::size_t n = f.size();
  AppendedWriter app;
  std::string field, point_data, points, verts;

  field = data_array_tag("Float64", "TimeValue", 1, app.add(&f.time, sizeof f.time));
  // NumberOfTuples is required on FieldData arrays.
  field.insert(field.find(" format="), " NumberOfTuples=\"1\"");

  for (const auto& a : f.arrays) {
    const std::size_t off = a.integer ? app.add(a.ints.data(), a.ints.size() * 8)
                                      : app.add(a.reals.data(), a.reals.size() * 8);
    point_data += "        " + data_array_tag(a.integer ? "Int64" : "Float64", a.name, a.components, off);
  }
  points = "        " + data_array_tag("Float64", "Points", 3, app.add(f.points.data(), f.points.size() * 8));

  std::vector<std::int64_t> conn(n), offs(n);
  for (std::size_t i = 0; i < n; ++i) {
    conn[i] = static_cast<std::int64_t>(i);
    offs[i] = static_cast<std::int64_t>(i + 1);
  }
  verts = "        " + data_array_tag("Int64", "connectivity", 1, app.add(conn.data(), n * 8));
  verts += "        " + data_array_tag("Int64", "offsets", 1, app.add(offs.data(), n * 8));

  std::string out;
  out.reserve(app.data.size() + 4096);
  out += "<?xml version=\"1.0\"?>\n";
  out += "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n";
  out += "  <PolyData>\n";
  out += "    <FieldData>\n      " + field + "    </FieldData>\n";
  const std::string ns = std::to_string(n);
  out += "    <Piece NumberOfPoints=\"" + ns + "\" NumberOfVerts=\"" + ns +
         "\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n";
  out += "      <PointData>\n" + point_data + "      </PointData>\n";
  out += "      <Points>\n" + points + "      </Points>\n";
  out += "      <Verts>\n" + verts + "      </Verts>\n";
  out += "    </Piece>\n  </PolyData>\n";
  out += "  <AppendedData encoding=\"raw\">\n   _";
  out += app.data;
  out += "\n  </AppendedData>\n</VTKFile>\n";
  write_file_atomically(path, out);
}

Frame read_vtp(const std::string& path) {
  VtpReader r;
  r.path = path;
  r.file = read_whole_file(path);

  // The XML header ends at <AppendedData ...>; the raw bytes follow its '_' marker.
  XmlParser parser(path, r.file);
  const XmlElement root = parser.parse_root("AppendedData");
  if (root.name != "VTKFile") throw InputError(path, "root element is <" + root.name + ">, expected <VTKFile>");
  auto attr_is = [&](const char* key, const char* want, bool required) {
    const std::string* v = root.attribute(key);
    if (!v) {
      if (required) throw InputError(path, std::string("<VTKFile> lacks ") + key);
      return;
    }
    if (*v != want) throw InputError(path, std::string("<VTKFile> ") + key + "=\"" + *v + "\", expected \"" + want + "\"");
  };
  attr_is("type", "PolyData", true);
  attr_is("byte_order", "LittleEndian", true);
  if (const std::string* h = root.attribute("header_type")) {
    if (*h == "UInt32") r.header_bytes = 4;
    else if (*h != "UInt64") throw InputError(path, "unsupported header_type \"" + *h + "\"");
  } else {
    r.header_bytes = 4;  // the VTK default
  }
  if (root.attribute("compressor")) throw InputError(path, "compressed VTP files are not supported");

  const XmlElement& poly = only_child(path, root, "PolyData");
  const auto appended = root.all("AppendedData");
  if (!parser.stopped() || appended.size() != 1)
    throw InputError(path, "no <AppendedData> section");
  const std::string* enc = appended.front()->attribute("encoding");
  if (!enc || *enc != "raw") throw InputError(path, "<AppendedData> must have encoding=\"raw\"");
  std::size_t p = parser.stop_pos();
  while (p < r.file.size() && std::isspace(static_cast<unsigned char>(r.file[p]))) ++p;
  if (p >= r.file.size() || r.file[p] != '_') throw InputError(path, "<AppendedData> lacks the '_' marker");
  r.binary_start = p + 1;

  // Every appended block must lie inside the file, and the file must end right after the
  // last one with </AppendedData></VTKFile>: this catches truncation anywhere.
  std::uint64_t data_end = 0;
  const std::size_t available = r.file.size() - r.binary_start;
  std::function<void(const XmlElement&)> visit = [&](const XmlElement& e) {
    for (const auto& c : e.children) visit(c);
    if (e.name != "DataArray") return;
    const std::string* off = e.attribute("offset");
    std::int64_t o = 0;
    if (!off || !parse_int(*off, o) || o < 0 || static_cast<std::uint64_t>(o) + r.header_bytes > available)
      throw InputError(path, "DataArray with a missing or out-of-range offset");
    const char* h = r.file.data() + r.binary_start + o;
    const std::uint64_t bytes = r.header_bytes == 8 ? load<std::uint64_t>(h) : load<std::uint32_t>(h);
    const std::uint64_t end = static_cast<std::uint64_t>(o) + r.header_bytes + bytes;
    if (bytes > available || end > available) throw InputError(path, "appended data runs past the end of the file");
    data_end = std::max(data_end, end);
  };
  visit(poly);
  {
    XmlParser tail(path, std::string_view(r.file).substr(r.binary_start + data_end));
    if (!tail.only_end_tags({"AppendedData", "VTKFile"}))
      throw InputError(path, "file does not end with </AppendedData></VTKFile> after the data (truncated?)");
  }

  Frame f;
  for (const XmlElement* fd : poly.all("FieldData"))
    for (const XmlElement* e : fd->all("DataArray")) {
      const std::string* name = e->attribute("Name");
      if (!name || *name != "TimeValue") continue;
      const FrameArray t = r.read_array(*e, 1);
      if (t.integer || t.components != 1) throw InputError(path, "TimeValue must be one real");
      f.time = t.reals[0];
    }

  const XmlElement& piece = only_child(path, poly, "Piece");
  const std::string* np = piece.attribute("NumberOfPoints");
  std::int64_t n = 0;
  if (!np || !parse_int(*np, n) || n < 0) throw InputError(path, "<Piece> lacks a valid NumberOfPoints");
  // Each point takes at least 24 bytes: reject absurd counts before allocating.
  if (static_cast<std::uint64_t>(n) > r.file.size() / 24 + 1)
    throw InputError(path, "NumberOfPoints " + *np + " does not fit in the file");

  const XmlElement& pts = only_child(path, piece, "Points");
  const XmlElement& pts_array = only_child(path, pts, "DataArray");
  FrameArray points = r.read_array(pts_array, static_cast<std::size_t>(n));
  if (points.components != 3 || points.integer) throw InputError(path, "Points must be 3-component reals");
  f.points = std::move(points.reals);

  for (const XmlElement* pd : piece.all("PointData"))
    for (const XmlElement* e : pd->all("DataArray")) {
      FrameArray a = r.read_array(*e, static_cast<std::size_t>(n));
      if (a.components != 1 && a.components != 3)
        throw InputError(path, "DataArray \"" + a.name + "\": components must be 1 or 3");
      if (f.find(a.name)) throw InputError(path, "two point arrays named \"" + a.name + "\"");
      f.arrays.push_back(std::move(a));
    }
  return f;
}

// -----------------------------------------------------------------------------------------
// PLY

void write_ply(const std::string& path, const Frame& f) {
  f.check();
  const std::size_t n = f.size();
  constexpr std::int64_t kExact = std::int64_t{1} << 53;  // doubles hold integers up to 2^53 exactly
  static const char* kSuffix[3] = {"_x", "_y", "_z"};

  std::string header = "ply\nformat binary_little_endian 1.0\n";
  header += "comment TimeValue " + shortest(f.time) + "\n";
  for (const auto& a : f.arrays) {
    for (char c : a.name)
      if (std::isspace(static_cast<unsigned char>(c)))
        throw std::invalid_argument("PLY property names cannot contain spaces: \"" + a.name + "\"");
    if (a.integer) header += "comment sph_integer " + a.name + "\n";
  }
  header += "element vertex " + std::to_string(n) + "\n";
  header += "property double x\nproperty double y\nproperty double z\n";
  for (const auto& a : f.arrays) {
    if (a.integer)
      for (std::int64_t v : a.ints)
        if (v > kExact || v < -kExact)
          throw std::invalid_argument("PLY: integer " + std::to_string(v) + " in array " + a.name +
                                      " exceeds 2^53 and cannot be stored exactly");
    if (a.components == 1) header += "property double " + a.name + "\n";
    else
      for (int c = 0; c < 3; ++c) header += "property double " + a.name + kSuffix[c] + "\n";
  }
  header += "end_header\n";

  // Row-major body: one vertex after another, every property as a double.
  const std::size_t row_values = 3 + [&] {
    std::size_t k = 0;
    for (const auto& a : f.arrays) k += a.components;
    return k;
  }();
  std::vector<double> body(n * row_values);
  for (std::size_t i = 0; i < n; ++i) {
    double* row = body.data() + i * row_values;
    for (int c = 0; c < 3; ++c) *row++ = f.points[3 * i + c];
    for (const auto& a : f.arrays)
      for (int c = 0; c < a.components; ++c) {
        const std::size_t k = i * a.components + c;
        *row++ = a.integer ? static_cast<double>(a.ints[k]) : a.reals[k];
      }
  }
  std::string out = std::move(header);
  append_raw(out, body.data(), body.size() * sizeof(double));
  write_file_atomically(path, out);
}

PlyVertices read_ply_vertices(const std::string& path) {
  const std::string file = read_whole_file(path);
  std::size_t pos = 0;
  int line_no = 0;
  auto next_line = [&](std::string_view& line) {
    if (pos >= file.size()) return false;
    auto e = file.find('\n', pos);
    if (e == std::string::npos) e = file.size();
    line = std::string_view(file).substr(pos, e - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = std::min(e + 1, file.size());
    ++line_no;
    return true;
  };
  auto fail = [&](const std::string& what) -> void {
    throw InputError(path, "line " + std::to_string(line_no) + ": " + what);
  };

  std::string_view line;
  if (!next_line(line) || line != "ply") throw InputError(path, "not a PLY file (first line is not 'ply')");
  PlyVertices out;
  std::vector<PlyElement> elements;
  bool ascii = false, big = false, have_format = false, ended = false;
  while (next_line(line)) {
    const auto tok = split_ws(line);
    if (tok.empty()) continue;
    if (tok[0] == "comment") {
      auto rest = line.substr(std::min(line.size(), line.find("comment") + 7));
      if (!rest.empty() && (rest.front() == ' ' || rest.front() == '\t')) rest.remove_prefix(1);
      out.comments.emplace_back(rest);
    } else if (tok[0] == "obj_info") {
    } else if (tok[0] == "format") {
      if (tok.size() != 3) fail("bad format line");
      if (tok[1] == "ascii") ascii = true;
      else if (tok[1] == "binary_big_endian") big = true;
      else if (tok[1] != "binary_little_endian") fail("unknown format '" + std::string(tok[1]) + "'");
      have_format = true;
    } else if (tok[0] == "element") {
      std::int64_t count = 0;
      if (tok.size() != 3 || !parse_int(tok[2], count) || count < 0) fail("bad element line");
      for (const auto& e : elements)
        if (e.name == tok[1]) fail("two elements named " + std::string(tok[1]));
      // Every element read before the vertices is walked instance by instance, even one
      // without properties: a count beyond the file's bytes is refused before that walk.
      if (static_cast<std::uint64_t>(count) > file.size()) fail("element count does not fit in the file");
      elements.push_back({std::string(tok[1]), static_cast<std::uint64_t>(count), {}});
    } else if (tok[0] == "property") {
      if (elements.empty()) fail("property before any element");
      PlyProperty p;
      if (tok.size() == 5 && tok[1] == "list") {
        p.list = true;
        if (!ply_type(std::string(tok[2]), p.count_type) || !p.count_type.integer ||
            !ply_type(std::string(tok[3]), p.type))
          fail("bad list property types");
        p.name = tok[4];
      } else if (tok.size() == 3) {
        if (!ply_type(std::string(tok[1]), p.type)) fail("unknown property type '" + std::string(tok[1]) + "'");
        p.name = tok[2];
      } else {
        fail("bad property line");
      }
      elements.back().properties.push_back(p);
    } else if (tok[0] == "end_header") {
      ended = true;
      break;
    } else {
      fail("unexpected header line '" + std::string(line) + "'");
    }
  }
  if (!ended) throw InputError(path, "PLY header has no end_header");
  if (!have_format) throw InputError(path, "PLY header has no format line");

  const PlyElement* vertex = nullptr;
  for (const auto& e : elements)
    if (e.name == "vertex") vertex = &e;
  if (!vertex) throw InputError(path, "PLY file has no vertex element");
  // Each vertex takes at least one byte: reject absurd counts before allocating.
  if (vertex->count > file.size()) throw InputError(path, "vertex count does not fit in the file");

  PlyBody body(path, std::string_view(file).substr(pos), ascii, big);
  for (const auto& e : elements) {
    const bool is_vertex = &e == vertex;
    std::vector<PlyColumn*> cols(e.properties.size(), nullptr);  // where each property goes
    if (is_vertex) {
      out.count = e.count;
      for (const auto& p : e.properties) {
        if (p.list) continue;
        if (out.find(p.name)) throw InputError(path, "two vertex properties named " + p.name);
        out.columns.push_back({p.name, p.type.integer, {}, {}});
      }
      std::size_t k = 0;
      for (std::size_t j = 0; j < e.properties.size(); ++j)
        if (!e.properties[j].list) cols[j] = &out.columns[k++];
      for (auto& c : out.columns) {
        if (c.integer) c.ints.reserve(e.count);
        else c.reals.reserve(e.count);
      }
    }
    for (std::uint64_t i = 0; i < e.count; ++i) {
      const std::string where = e.name + " " + std::to_string(i);
      for (std::size_t k = 0; k < e.properties.size(); ++k) {
        const PlyProperty& p = e.properties[k];
        if (p.list) { body.skip_list(p, where); continue; }
        std::int64_t iv = 0;
        double rv = 0;
        body.value(p.type, iv, rv, where + ", property " + p.name);
        if (PlyColumn* c = cols[k]) {
          if (c->integer) c->ints.push_back(iv);
          else c->reals.push_back(rv);
        }
      }
      body.end_line(where);
    }
    if (is_vertex) break;  // later elements (faces, ...) are not needed
  }
  return out;
}

const PlyColumn* PlyVertices::find(const std::string& name) const {
  for (const auto& c : columns)
    if (c.name == name) return &c;
  return nullptr;
}

Frame read_ply(const std::string& path) {
  PlyVertices v = read_ply_vertices(path);
  Frame f;
  std::vector<std::string> integer_names;
  for (const auto& c : v.comments) {
    const auto tok = split_ws(c);
    if (tok.size() == 2 && tok[0] == "TimeValue") {
      if (!parse_double(tok[1], f.time)) throw InputError(path, "bad TimeValue comment '" + c + "'");
    } else if (tok.size() == 2 && tok[0] == "sph_integer") {
      integer_names.emplace_back(tok[1]);
    }
  }
  const std::size_t n = v.count;
  const char* axes[3] = {"x", "y", "z"};
  f.points.resize(3 * n);
  for (int a = 0; a < 3; ++a) {
    const PlyColumn* c = v.find(axes[a]);
    if (!c) throw InputError(path, std::string("vertex element lacks property ") + axes[a]);
    for (std::size_t i = 0; i < n; ++i)
      f.points[3 * i + a] = c->integer ? static_cast<double>(c->ints[i]) : c->reals[i];
  }
  // A column marked sph_integer but stored as a float type comes back as integers.
  for (auto& c : v.columns) {
    if (c.integer || std::find(integer_names.begin(), integer_names.end(), c.name) == integer_names.end())
      continue;
    c.ints.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double d = c.reals[i];
      if (!(std::abs(d) <= 9007199254740992.0) || d != std::trunc(d))
        throw InputError(path, "vertex " + std::to_string(i) + ", property " + c.name + ": " + shortest(d) +
                                   " is not an integer");
      c.ints[i] = static_cast<std::int64_t>(d);
    }
    c.reals.clear();
    c.integer = true;
  }
  auto strip = [](const std::string& s, const char* suffix) -> std::string {
    const std::size_t k = std::strlen(suffix);
    if (s.size() > k && s.compare(s.size() - k, k, suffix) == 0) return s.substr(0, s.size() - k);
    return "";
  };
  for (std::size_t k = 0; k < v.columns.size(); ++k) {
    const PlyColumn& c = v.columns[k];
    if (c.name == "x" || c.name == "y" || c.name == "z") continue;
    FrameArray a;
    a.integer = c.integer;
    const std::string base = strip(c.name, "_x");
    if (!base.empty() && k + 2 < v.columns.size() && v.columns[k + 1].name == base + "_y" &&
        v.columns[k + 2].name == base + "_z" && v.columns[k + 1].integer == c.integer &&
        v.columns[k + 2].integer == c.integer) {
      a.name = base;
      a.components = 3;
      for (std::size_t i = 0; i < n; ++i)
        for (int d = 0; d < 3; ++d) {
          const PlyColumn& cd = v.columns[k + d];
          if (a.integer) a.ints.push_back(cd.ints[i]);
          else a.reals.push_back(cd.reals[i]);
        }
      k += 2;
    } else {
      a.name = c.name;
      a.ints = c.ints;
      a.reals = c.reals;
    }
    if (f.find(a.name)) throw InputError(path, "two arrays named " + a.name);
    f.arrays.push_back(std::move(a));
  }
  return f;
}

// -----------------------------------------------------------------------------------------
// Dispatch by extension

namespace {
std::string extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}
}  // namespace

void write_frame(const std::string& path, const Frame& f) {
  const std::string e = extension(path);
  if (e == ".vtp") write_vtp(path, f);
  else if (e == ".ply") write_ply(path, f);
  else throw std::invalid_argument(path + ": frame files must end in .vtp or .ply");
}

Frame read_frame(const std::string& path) {
  const std::string e = extension(path);
  if (e == ".vtp") return read_vtp(path);
  if (e == ".ply") return read_ply(path);
  throw InputError(path, "frame files must end in .vtp or .ply");
}

// -----------------------------------------------------------------------------------------
// PVD

void write_pvd(const std::string& path, const std::vector<std::pair<double, std::string>>& time_and_file) {
  std::string out = "<?xml version=\"1.0\"?>\n";
  out += "<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <Collection>\n";
  for (const auto& [t, file] : time_and_file)
    out += "    <DataSet timestep=\"" + shortest(t) + "\" group=\"\" part=\"0\" file=\"" + xml_escape(file) + "\"/>\n";
  out += "  </Collection>\n</VTKFile>\n";
  write_file_atomically(path, out);
}

std::vector<std::pair<double, std::string>> read_pvd(const std::string& path) {
  const std::string file = read_whole_file(path);
  XmlParser parser(path, file);
  const XmlElement root = parser.parse_root();
  const std::string* type = root.attribute("type");
  if (root.name != "VTKFile" || !type || *type != "Collection")
    throw InputError(path, "not a VTK Collection file");
  std::vector<std::pair<double, std::string>> r;
  for (const XmlElement* c : root.all("Collection"))
    for (const XmlElement* d : c->all("DataSet")) {
      const std::string* t = d->attribute("timestep");
      const std::string* f = d->attribute("file");
      double time = 0;
      if (!f) throw InputError(path, "DataSet without a file");
      if (t && !parse_double(*t, time)) throw InputError(path, "bad timestep \"" + *t + "\"");
      r.emplace_back(time, *f);
    }
  return r;
}

}  // namespace sph::io
