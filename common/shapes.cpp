#include "common/shapes.h"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>

namespace sph {

const char* shape_type_name(Shape::Type t) {
  switch (t) {
    case Shape::Type::Box: return "box";
    case Shape::Type::Sphere: return "sphere";
    case Shape::Type::Cylinder: return "cylinder";
    case Shape::Type::Capsule: return "capsule";
    case Shape::Type::Mesh: return "mesh";
  }
  return "?";
}

namespace {

// Parameter t of the point on segment ab closest to p, unclamped.
Real segment_parameter(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const Real len2 = d.squaredNorm();
  return len2 > 0 ? (p - a).dot(d) / len2 : 0;
}

}  // namespace

bool Shape::contains(const Vec3& p) const {
  switch (type) {
    case Type::Box:
      return (p.array() >= min.array()).all() && (p.array() <= max.array()).all();
    case Type::Sphere:
      return (p - center).squaredNorm() <= radius * radius;
    case Type::Cylinder: {
      const Real t = segment_parameter(p, a, b);
      if (t < 0 || t > 1) return false;
      return (p - (a + t * (b - a))).squaredNorm() <= radius * radius;
    }
    case Type::Capsule: {
      const Real t = std::clamp(segment_parameter(p, a, b), Real(0), Real(1));
      return (p - (a + t * (b - a))).squaredNorm() <= radius * radius;
    }
    case Type::Mesh:
      return mesh && mesh->bounds.contains(p) && mesh->contains(p);
  }
  return false;
}

Aabb Shape::bounds() const {
  switch (type) {
    case Type::Box:
      return {min, max};
    case Type::Sphere:
      return {center.array() - radius, center.array() + radius};
    case Type::Cylinder: {
      // The end discs are circles of radius r in the plane normal to the axis d; along axis
      // i such a circle reaches r * sqrt(1 - d_i^2 / |d|^2) from its centre.
      const Vec3 d = b - a;
      const Real len2 = d.squaredNorm();
      Vec3 e;
      for (int i = 0; i < 3; ++i)
        e[i] = len2 > 0 ? radius * std::sqrt(std::max(Real(0), 1 - d[i] * d[i] / len2)) : radius;
      return {a.cwiseMin(b) - e, a.cwiseMax(b) + e};
    }
    case Type::Capsule:
      return {a.cwiseMin(b).array() - radius, a.cwiseMax(b).array() + radius};
    case Type::Mesh:
      return mesh ? mesh->bounds : Aabb{};
  }
  return {};
}

// Generalised winding number (Jacobson et al. 2013, "Robust inside-outside segmentation
// using generalized winding numbers"): the sum of the triangles' signed solid angles seen
// from p, over 4 pi; 1 inside a closed outward-oriented mesh, 0 outside. Each solid angle
// is from Van Oosterom & Strackee 1983: tan(omega/2) = det[a b c] / (|a||b||c| + (a.b)|c|
// + (b.c)|a| + (c.a)|b|). Cost: one pass over the triangles per query.
bool TriangleMesh::contains(const Vec3& p) const {
  Real total = 0;
  for (const auto& t : triangles) {
    const Vec3 a = vertices[t[0]] - p, b = vertices[t[1]] - p, c = vertices[t[2]] - p;
    const Real la = a.norm(), lb = b.norm(), lc = c.norm();
    if (la == 0 || lb == 0 || lc == 0) return true;  // on a vertex: boundary counts as inside
    const Real det = a.dot(b.cross(c));
    const Real den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    // In the triangle's plane and inside its corner angles: p is on the triangle.
    if (std::fabs(det) <= 1e-12 * la * lb * lc && den < 0) return true;
    total += 2 * std::atan2(det, den);
  }
  return total > 2 * std::numbers::pi;  // winding number > 1/2
}

std::shared_ptr<TriangleMesh> load_obj_mesh(const std::string& path, Real scale, const Vec3& offset) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path, "cannot open mesh file (not found)");

  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path, config)) {
    throw InputError(path, "cannot read OBJ mesh: " + (reader.Error().empty() ? "unknown error" : reader.Error()));
  }
  const auto& xyz = reader.GetAttrib().vertices;

  auto mesh = std::make_shared<TriangleMesh>();
  // Weld vertices at identical positions: OBJ exporters often split them at seams, which
  // would make a closed surface look open.
  std::map<std::array<double, 3>, int> welded;
  std::vector<int> remap(xyz.size() / 3);
  std::vector<int> obj_number;  // welded vertex -> its first 1-based number in the file, for messages
  for (std::size_t i = 0; i < remap.size(); ++i) {
    const std::array<double, 3> key{xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]};
    auto [it, fresh] = welded.emplace(key, static_cast<int>(mesh->vertices.size()));
    if (fresh) {
      mesh->vertices.push_back(Vec3(key[0], key[1], key[2]) * scale + offset);
      obj_number.push_back(static_cast<int>(i) + 1);
    }
    remap[i] = it->second;
  }
  for (const auto& shape : reader.GetShapes()) {
    const auto& idx = shape.mesh.indices;
    std::size_t start = 0;
    for (const auto nv : shape.mesh.num_face_vertices) {
      if (nv != 3) throw InputError(path, "face with " + std::to_string(nv) + " vertices after triangulation");
      std::array<int, 3> t;
      for (int k = 0; k < 3; ++k) {
        const int vi = idx[start + k].vertex_index;
        if (vi < 0 || static_cast<std::size_t>(vi) >= remap.size()) throw InputError(path, "face refers to a missing vertex");
        t[k] = remap[vi];
      }
      start += 3;
      if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) continue;  // degenerate: no area, no edges
      mesh->triangles.push_back(t);
    }
  }
  if (mesh->triangles.empty()) throw InputError(path, "mesh has no triangles");

  // Closed and consistently oriented: each directed edge once, and its reverse once.
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : mesh->triangles)
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  for (const auto& [e, n] : directed) {
    auto rev = directed.find({e.second, e.first});
    const int back = rev == directed.end() ? 0 : rev->second;
    if (n + back != 2) {
      throw InputError(path, "mesh is not closed: the edge between vertices " + std::to_string(obj_number[e.first]) +
                                 " and " + std::to_string(obj_number[e.second]) + " is shared by " +
                                 std::to_string(n + back) + " triangle(s); a closed mesh shares every edge by exactly 2");
    }
    if (n != 1) {
      throw InputError(path, "mesh triangles are not consistently oriented at the edge between vertices " +
                                 std::to_string(obj_number[e.first]) + " and " + std::to_string(obj_number[e.second]));
    }
  }

  // Signed volume (divergence theorem): negative means the triangles face inward.
  Real volume = 0;
  for (const auto& t : mesh->triangles)
    volume += mesh->vertices[t[0]].dot(mesh->vertices[t[1]].cross(mesh->vertices[t[2]])) / 6;
  if (volume == 0) throw InputError(path, "mesh encloses no volume");
  if (volume < 0)
    for (auto& t : mesh->triangles) std::swap(t[1], t[2]);

  // Bounds of the vertices the triangles use (stray unused vertices do not count).
  const Vec3& first = mesh->vertices[mesh->triangles[0][0]];
  mesh->bounds = {first, first};
  for (const auto& t : mesh->triangles) {
    for (int k = 0; k < 3; ++k) {
      mesh->bounds.lo = mesh->bounds.lo.cwiseMin(mesh->vertices[t[k]]);
      mesh->bounds.hi = mesh->bounds.hi.cwiseMax(mesh->vertices[t[k]]);
    }
  }
  return mesh;
}

}  // namespace sph
