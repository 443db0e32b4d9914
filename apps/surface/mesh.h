// A closed triangle surface made from particles (apps/surface/particle_surface.h): its
// vertices, triangles, and for each vertex the particle it lies nearest to, so a surface can
// be coloured as the particles are. Volume, connected components and closedness, and the OBJ
// and PLY files it is written as.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/types.h"

namespace sph::surface {

struct TriangleMesh {
  std::vector<float> vertices;          // 3 per vertex, scene units
  std::vector<std::uint32_t> triangles; // 3 per triangle, counter-clockwise seen from outside
  std::vector<std::int64_t> vertex_particle;  // per vertex: index in the frame (-1: none)

  std::size_t vertex_count() const { return vertices.size() / 3; }
  std::size_t triangle_count() const { return triangles.size() / 3; }
  Vec3 vertex(std::size_t v) const { return Vec3(vertices[3 * v], vertices[3 * v + 1], vertices[3 * v + 2]); }
  // Appends `other`, renumbering its triangles.
  void append(const TriangleMesh& other);
};

// Enclosed volume by the divergence theorem, sum over triangles of a . (b x c) / 6: positive
// for an outward-facing closed surface.
double mesh_volume(const TriangleMesh& mesh);

// Pieces joined through shared vertices: the number of them, and (optional) each vertex's.
std::size_t mesh_components(const TriangleMesh& mesh, std::vector<std::uint32_t>* vertex_component = nullptr);

// True when every edge is used by exactly two triangles, once in each direction: the surface
// has no holes and a consistent inside and outside.
bool mesh_closed(const TriangleMesh& mesh);

// Area-weighted vertex normals (unit; zero for an unused vertex), 3 floats per vertex.
std::vector<float> vertex_normals(const TriangleMesh& mesh);

// Wavefront OBJ (v and f lines, 1-based) and binary little-endian PLY (float x y z, int
// particle; faces as uchar-counted int lists). Both are written to PATH.tmp and renamed.
void write_obj(const std::string& path, const TriangleMesh& mesh);
void write_ply_mesh(const std::string& path, const TriangleMesh& mesh);
// By extension, ".obj" or ".ply".
void write_mesh(const std::string& path, const TriangleMesh& mesh);
// Reads the v and f lines of an OBJ file (polygons are fanned into triangles); throws
// sph::InputError naming the line for anything malformed.
TriangleMesh read_obj(const std::string& path);

}  // namespace sph::surface
