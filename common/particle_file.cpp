#include "common/particle_file.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/frame_io.h"

namespace sph::io {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split_commas(std::string_view line) {
  std::vector<std::string_view> r;
  for (;;) {
    const auto c = line.find(',');
    r.push_back(trim(line.substr(0, c)));
    if (c == std::string_view::npos) return r;
    line.remove_prefix(c + 1);
  }
}

}  // namespace

ParticleFileData read_particle_csv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open particle file");

  ParticleFileData out;
  std::vector<std::string> names;  // header, per column
  int ix = -1, iy = -1, iz = -1, imat = -1;
  std::vector<std::vector<double>*> attr;  // per column: attribute storage or nullptr
  std::string raw;
  long line_no = 0;
  auto where = [&](std::size_t col) {
    return "line " + std::to_string(line_no) + ", column " + std::to_string(col + 1) + " (" + names[col] + ")";
  };

  while (std::getline(in, raw)) {
    ++line_no;
    std::string_view line = raw;
    if (line_no == 1 && line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);  // UTF-8 BOM
    const std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    const auto fields = split_commas(t);

    if (names.empty()) {  // the header row
      for (std::size_t c = 0; c < fields.size(); ++c) {
        const std::string name(fields[c]);
        if (name.empty())
          throw InputError(path, "line " + std::to_string(line_no) + ", column " + std::to_string(c + 1) +
                                     ": empty column name");
        if (std::find(names.begin(), names.end(), name) != names.end())
          throw InputError(path, "line " + std::to_string(line_no) + ", column " + std::to_string(c + 1) +
                                     ": duplicate column \"" + name + "\"");
        names.push_back(name);
        const int ci = static_cast<int>(c);
        if (name == "x") ix = ci;
        else if (name == "y") iy = ci;
        else if (name == "z") iz = ci;
        else if (name == "material") imat = ci;
      }
      for (const char* need : {"x", "y", "z"})
        if (std::find(names.begin(), names.end(), need) == names.end())
          throw InputError(path, "line " + std::to_string(line_no) + ": header lacks the \"" + need +
                                     "\" column (columns x, y, z are required)");
      attr.assign(names.size(), nullptr);
      for (std::size_t c = 0; c < names.size(); ++c)
        if (static_cast<int>(c) != ix && static_cast<int>(c) != iy && static_cast<int>(c) != iz &&
            static_cast<int>(c) != imat)
          attr[c] = &out.attributes[names[c]];
      continue;
    }

    if (fields.size() != names.size())
      throw InputError(path, "line " + std::to_string(line_no) + ": " + std::to_string(fields.size()) +
                                 " columns, the header has " + std::to_string(names.size()));
    Vec3 p = Vec3::Zero();
    for (std::size_t c = 0; c < fields.size(); ++c) {
      const std::string_view f = fields[c];
      if (static_cast<int>(c) == imat) {
        if (f.empty()) throw InputError(path, where(c) + ": empty material name");
        out.material.emplace_back(f);
        continue;
      }
      std::string_view num = f;
      if (!num.empty() && num.front() == '+') num.remove_prefix(1);
      double v = 0;
      const auto r = std::from_chars(num.data(), num.data() + num.size(), v);
      if (num.empty() || r.ec == std::errc::invalid_argument || r.ptr != num.data() + num.size())
        throw InputError(path, where(c) + ": '" + std::string(f) + "' is not a number");
      if (r.ec == std::errc::result_out_of_range)
        throw InputError(path, where(c) + ": '" + std::string(f) + "' is out of range");
      if (!std::isfinite(v))
        throw InputError(path, where(c) + ": '" + std::string(f) + "' is not finite (NaN and infinity are rejected)");
      if (static_cast<int>(c) == ix) p.x() = v;
      else if (static_cast<int>(c) == iy) p.y() = v;
      else if (static_cast<int>(c) == iz) p.z() = v;
      else attr[c]->push_back(v);
    }
    out.positions.push_back(p);
  }
  if (in.bad()) throw InputError(path, "read error");
  if (names.empty()) throw InputError(path, "empty particle file: a header row with x, y, z is required");
  return out;
}

ParticleFileData read_particle_ply(const std::string& path) {
  const PlyVertices v = read_ply_vertices(path);
  ParticleFileData out;
  const PlyColumn* axis[3] = {v.find("x"), v.find("y"), v.find("z")};
  for (int a = 0; a < 3; ++a)
    if (!axis[a]) throw InputError(path, std::string("vertex element lacks property ") + "xyz"[a]);
  auto value = [&](const PlyColumn& c, std::size_t i) {
    const double d = c.integer ? static_cast<double>(c.ints[i]) : c.reals[i];
    if (!std::isfinite(d))
      throw InputError(path, "vertex " + std::to_string(i) + ", property " + c.name +
                                 ": not finite (NaN and infinity are rejected)");
    return d;
  };
  out.positions.resize(v.count);
  for (std::size_t i = 0; i < v.count; ++i)
    out.positions[i] = Vec3(value(*axis[0], i), value(*axis[1], i), value(*axis[2], i));
  for (const auto& c : v.columns) {
    if (c.name == "x" || c.name == "y" || c.name == "z") continue;
    auto& dst = out.attributes[c.name];
    dst.resize(v.count);
    for (std::size_t i = 0; i < v.count; ++i) dst[i] = value(c, i);
  }
  return out;
}

ParticleFileData read_particle_file(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".csv") return read_particle_csv(path);
  if (ext == ".ply") return read_particle_ply(path);
  throw InputError(path, "particle files must end in .csv or .ply");
}

}  // namespace sph::io
