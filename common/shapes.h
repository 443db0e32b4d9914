// Geometric shapes used by bodies (fill), regions, fixed sets, handles and drains.
// All coordinates in scene units.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "common/types.h"

namespace sph {

struct Aabb {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Zero();
  bool contains(const Vec3& p) const {
    return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  }
};

// A closed triangle mesh (from OBJ), with an inside test.
struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;
  Aabb bounds;
  bool contains(const Vec3& p) const;  // generalised winding number > 1/2
};

struct Shape {
  enum class Type { Box, Sphere, Cylinder, Capsule, Mesh };
  Type type = Type::Box;
  Vec3 min = Vec3::Zero(), max = Vec3::Zero();  // box
  Vec3 center = Vec3::Zero();                   // sphere
  Vec3 a = Vec3::Zero(), b = Vec3::Zero();      // cylinder / capsule axis end points
  Real radius = 0;                              // sphere, cylinder, capsule
  std::string mesh_path;                        // mesh: resolved path of the OBJ file
  std::shared_ptr<const TriangleMesh> mesh;     // mesh: loaded, placed (scale, offset) geometry

  bool contains(const Vec3& p) const;  // boundary counts as inside
  Aabb bounds() const;
};

const char* shape_type_name(Shape::Type t);

// Loads a Wavefront OBJ file (tinyobjloader), places it (p * scale + offset), welds
// vertices at identical positions, and checks that it is closed and consistently oriented
// (every edge shared by exactly two triangles, traversed once in each direction); an
// inward-facing mesh is flipped. Throws InputError(path, ...) for a missing, empty or open mesh.
std::shared_ptr<TriangleMesh> load_obj_mesh(const std::string& path, Real scale, const Vec3& offset);

}  // namespace sph
