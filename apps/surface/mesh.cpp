#include "surface/mesh.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "common/frame_io.h"

namespace sph::surface {

void TriangleMesh::append(const TriangleMesh& other) {
  const auto base = static_cast<std::uint32_t>(vertex_count());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  vertex_particle.insert(vertex_particle.end(), other.vertex_particle.begin(), other.vertex_particle.end());
  for (const std::uint32_t t : other.triangles) triangles.push_back(base + t);
}

double mesh_volume(const TriangleMesh& mesh) {
  double six_v = 0;
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const Vec3 a = mesh.vertex(mesh.triangles[3 * t]), b = mesh.vertex(mesh.triangles[3 * t + 1]),
               c = mesh.vertex(mesh.triangles[3 * t + 2]);
    six_v += a.dot(b.cross(c));
  }
  return six_v / 6;
}

std::size_t mesh_components(const TriangleMesh& mesh, std::vector<std::uint32_t>* vertex_component) {
  const std::size_t n = mesh.vertex_count();
  std::vector<std::uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  auto root = [&](std::uint32_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  std::vector<char> used(n, 0);
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const std::uint32_t* tri = &mesh.triangles[3 * t];
    for (int k = 0; k < 3; ++k) used[tri[k]] = 1;
    parent[root(tri[1])] = root(tri[0]);
    parent[root(tri[2])] = root(tri[0]);
  }
  std::vector<std::uint32_t> label(n, 0);
  std::unordered_map<std::uint32_t, std::uint32_t> number;
  for (std::uint32_t v = 0; v < n; ++v) {
    if (!used[v]) continue;
    const auto [it, fresh] = number.emplace(root(v), static_cast<std::uint32_t>(number.size()));
    label[v] = it->second;
  }
  if (vertex_component) *vertex_component = std::move(label);
  return number.size();
}

bool mesh_closed(const TriangleMesh& mesh) {
  // Each directed edge (a, b) must occur once, and (b, a) once.
  std::unordered_map<std::uint64_t, int> directed;
  directed.reserve(3 * mesh.triangle_count());
  auto key = [](std::uint64_t a, std::uint64_t b) { return (a << 32) | b; };
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = mesh.triangles[3 * t + k], b = mesh.triangles[3 * t + (k + 1) % 3];
      if (a == b || ++directed[key(a, b)] > 1) return false;
    }
  for (const auto& [edge, count] : directed)
    if (!directed.count(key(edge & 0xffffffffu, edge >> 32))) return false;
  return !mesh.triangles.empty();
}

std::vector<float> vertex_normals(const TriangleMesh& mesh) {
  std::vector<Vec3> sum(mesh.vertex_count(), Vec3::Zero());
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const std::uint32_t* tri = &mesh.triangles[3 * t];
    const Vec3 area2 = (mesh.vertex(tri[1]) - mesh.vertex(tri[0])).cross(mesh.vertex(tri[2]) - mesh.vertex(tri[0]));
    for (int k = 0; k < 3; ++k) sum[tri[k]] += area2;
  }
  std::vector<float> out(3 * sum.size(), 0.0f);
  for (std::size_t v = 0; v < sum.size(); ++v) {
    const double len = sum[v].norm();
    if (len > 0)
      for (int c = 0; c < 3; ++c) out[3 * v + c] = static_cast<float>(sum[v][c] / len);
  }
  return out;
}

void write_obj(const std::string& path, const TriangleMesh& mesh) {
  std::ostringstream out;
  out.precision(9);
  out << "# surface from sph: " << mesh.vertex_count() << " vertices, " << mesh.triangle_count() << " triangles\n";
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
    out << "v " << mesh.vertices[3 * v] << ' ' << mesh.vertices[3 * v + 1] << ' ' << mesh.vertices[3 * v + 2] << '\n';
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t)
    out << "f " << mesh.triangles[3 * t] + 1 << ' ' << mesh.triangles[3 * t + 1] + 1 << ' ' << mesh.triangles[3 * t + 2] + 1
        << '\n';
  io::write_file_atomically(path, out.str());
}

void write_ply_mesh(const std::string& path, const TriangleMesh& mesh) {
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment surface from sph\n"
         << "element vertex " << mesh.vertex_count() << "\nproperty float x\nproperty float y\nproperty float z\n"
         << "property int particle\n"
         << "element face " << mesh.triangle_count() << "\nproperty list uchar int vertex_indices\nend_header\n";
  std::string bytes = header.str();
  auto put = [&bytes](const void* p, std::size_t size) { bytes.append(static_cast<const char*>(p), size); };
  static_assert(sizeof(float) == 4, "PLY float is 4 bytes");
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    put(&mesh.vertices[3 * v], 3 * sizeof(float));
    const std::int32_t particle =
        v < mesh.vertex_particle.size() ? static_cast<std::int32_t>(mesh.vertex_particle[v]) : -1;
    put(&particle, 4);
  }
  for (std::size_t t = 0; t < mesh.triangle_count(); ++t) {
    const unsigned char three = 3;
    put(&three, 1);
    for (int k = 0; k < 3; ++k) {
      const auto index = static_cast<std::int32_t>(mesh.triangles[3 * t + k]);
      put(&index, 4);
    }
  }
  io::write_file_atomically(path, bytes);
}

void write_mesh(const std::string& path, const TriangleMesh& mesh) {
  const auto dot = path.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : path.substr(dot);
  if (ext == ".obj") write_obj(path, mesh);
  else if (ext == ".ply") write_ply_mesh(path, mesh);
  else throw std::invalid_argument(path + ": a surface is written as .obj or .ply");
}

TriangleMesh read_obj(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "cannot open");
  TriangleMesh mesh;
  std::string line;
  for (long number = 1; std::getline(in, line); ++number) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    const std::string where = path + ":" + std::to_string(number);
    if (tag == "v") {
      double x, y, z;
      if (!(s >> x >> y >> z)) throw InputError(where, "expected three coordinates after 'v'");
      for (const double c : {x, y, z}) mesh.vertices.push_back(static_cast<float>(c));
      mesh.vertex_particle.push_back(-1);
    } else if (tag == "f") {
      std::vector<std::uint32_t> corner;
      for (std::string word; s >> word;) {
        // "i", "i/t", "i//n" or "i/t/n"; negative indices count back from the last vertex.
        long index = 0;
        try {
          index = std::stol(word.substr(0, word.find('/')));
        } catch (const std::exception&) {
          throw InputError(where, "bad face corner '" + word + "'");
        }
        const long count = static_cast<long>(mesh.vertex_count());
        if (index < 0) index += count + 1;
        if (index < 1 || index > count) throw InputError(where, "face refers to vertex " + word + " of " + std::to_string(count));
        corner.push_back(static_cast<std::uint32_t>(index - 1));
      }
      if (corner.size() < 3) throw InputError(where, "a face needs at least three corners");
      for (std::size_t k = 1; k + 1 < corner.size(); ++k)
        mesh.triangles.insert(mesh.triangles.end(), {corner[0], corner[k], corner[k + 1]});
    }
  }
  return mesh;
}

}  // namespace sph::surface
