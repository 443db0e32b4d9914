#include "surface/particle_surface.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/LevelSetFilter.h>
#include <openvdb/tools/ParticlesToLevelSet.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>
#include <unordered_map>

namespace sph::surface {

namespace {

// The particle list OpenVDB's rasteriser reads: positions of one group, one radius.
struct GroupParticles {
  using PosType = openvdb::Vec3R;
  const std::vector<double>& points;
  const std::vector<std::size_t>& members;
  double radius;
  std::size_t size() const { return members.size(); }
  void getPos(std::size_t n, openvdb::Vec3R& xyz) const {
    const double* p = &points[3 * members[n]];
    xyz = openvdb::Vec3R(p[0], p[1], p[2]);
  }
  void getPosRad(std::size_t n, openvdb::Vec3R& xyz, openvdb::Real& r) const {
    getPos(n, xyz);
    r = radius;
  }
};

// Nearest member of a group to a point, through a hash of cells one spacing wide.
class NearestParticle {
 public:
  NearestParticle(const std::vector<double>& points, const std::vector<std::size_t>& members, double cell)
      : points_(points), members_(members), cell_(cell) {
    for (std::size_t k = 0; k < members.size(); ++k) cells_[key(cell_of(&points[3 * members[k]]))].push_back(k);
  }
  std::int64_t operator()(const float* x) const {
    const double p[3] = {x[0], x[1], x[2]};
    const auto c = cell_of(p);
    double best = INFINITY;
    std::int64_t found = -1;
    // The surface lies within about a spacing of its particles: rings 1, then 2, 3 if empty.
    for (int ring = 1; ring <= 3 && found < 0; ++ring)
      for (int i = -ring; i <= ring; ++i)
        for (int j = -ring; j <= ring; ++j)
          for (int k = -ring; k <= ring; ++k) {
            const auto it = cells_.find(key({c[0] + i, c[1] + j, c[2] + k}));
            if (it == cells_.end()) continue;
            for (const std::size_t m : it->second) {
              const double* q = &points_[3 * members_[m]];
              const double d = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]);
              if (d < best) best = d, found = static_cast<std::int64_t>(members_[m]);
            }
          }
    return found;
  }

 private:
  std::array<long, 3> cell_of(const double* p) const {
    return {std::lround(std::floor(p[0] / cell_)), std::lround(std::floor(p[1] / cell_)),
            std::lround(std::floor(p[2] / cell_))};
  }
  static std::uint64_t key(const std::array<long, 3>& c) {
    return (static_cast<std::uint64_t>(c[0] & 0x1fffff) << 42) | (static_cast<std::uint64_t>(c[1] & 0x1fffff) << 21) |
           static_cast<std::uint64_t>(c[2] & 0x1fffff);
  }
  const std::vector<double>& points_;
  const std::vector<std::size_t>& members_;
  double cell_;
  std::unordered_map<std::uint64_t, std::vector<std::size_t>> cells_;
};

// The mean height, in spacings, of the union of spheres of radius rho (spacings) over a flat
// face of a cubic lattice: the mean of sqrt(rho^2 - x^2 - y^2) over the face's cell around one
// particle, |x|, |y| <= 1/2 (a midpoint sum). About 0.91 for rho = 1.
double mean_face_height(double rho) {
  const int n = 32;
  double sum = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = (i + 0.5) / n - 0.5, y = (j + 0.5) / n - 0.5;
      sum += std::sqrt(std::max(rho * rho - x * x - y * y, 0.0));
    }
  return sum / (n * n);
}

TriangleMesh surface_of_group(const std::vector<double>& points, const std::vector<std::size_t>& members,
                              const SurfaceOptions& o) {
  static std::once_flag vdb_ready;
  std::call_once(vdb_ready, [] { openvdb::initialize(); });
  const double s = o.spacing, voxel = o.voxel * s, radius = o.sphere_radius * s;
  // OpenVDB's usual narrow band, 3 voxels each side: room for the offset below (1.2 voxels).
  openvdb::FloatGrid::Ptr grid = openvdb::createLevelSet<openvdb::FloatGrid>(voxel, 3.0f);
  openvdb::tools::ParticlesToLevelSet<openvdb::FloatGrid> raster(*grid);
  raster.setRmin(0);  // keep every sphere however small against the voxel
  raster.rasterizeSpheres(GroupParticles{points, members, radius});
  raster.finalize(true);
  openvdb::tools::LevelSetFilter<openvdb::FloatGrid> filter(*grid);
  // The union of spheres is no distance field inside (it is only 0.13 spacings deep between
  // eight particles), so each filter pass renormalises it; one renormalisation sweep instead of
  // three costs 1 to 3% of a small body's volume and saves a third of the time.
  filter.setNormCount(1);
  for (int k = 0; k < o.smoothing; ++k) filter.gaussian(1);
  // Smoothed, the union of spheres stands mean_face_height past a face's outer particles; the
  // body ends half a spacing past them. A positive offset moves the zero level inward.
  filter.offset(static_cast<float>((mean_face_height(o.sphere_radius) - 0.5) * s));

  std::vector<openvdb::Vec3s> vertices;
  std::vector<openvdb::Vec3I> triangles;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*grid, vertices, triangles, quads, 0.0, o.adaptivity);

  TriangleMesh mesh;
  mesh.vertices.reserve(3 * vertices.size());
  for (const auto& v : vertices) mesh.vertices.insert(mesh.vertices.end(), {v.x(), v.y(), v.z()});
  for (const auto& t : triangles) mesh.triangles.insert(mesh.triangles.end(), {t[0], t[1], t[2]});
  for (const auto& q : quads) mesh.triangles.insert(mesh.triangles.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
  // Wind the triangles counter-clockwise seen from outside (a positive enclosed volume),
  // whichever way the mesher turned them.
  if (mesh_volume(mesh) < 0)
    for (std::size_t t = 0; t < mesh.triangle_count(); ++t) std::swap(mesh.triangles[3 * t + 1], mesh.triangles[3 * t + 2]);
  const NearestParticle nearest(points, members, s);
  mesh.vertex_particle.resize(vertices.size());
  for (std::size_t v = 0; v < vertices.size(); ++v) mesh.vertex_particle[v] = nearest(&mesh.vertices[3 * v]);
  return mesh;
}

}  // namespace

void check(const SurfaceOptions& o) {
  if (!(o.spacing > 0) || !std::isfinite(o.spacing)) throw std::invalid_argument("surface: the spacing must be positive");
  if (!(o.voxel >= 0.05 && o.voxel <= 2)) throw std::invalid_argument("surface: voxel must be 0.05 to 2 spacings");
  if (!(o.sphere_radius >= 0.5 && o.sphere_radius <= 4))
    throw std::invalid_argument("surface: sphere_radius must be 0.5 to 4 spacings");
  if (o.smoothing < 0 || o.smoothing > 20) throw std::invalid_argument("surface: smoothing must be 0 to 20 passes");
  if (!(o.adaptivity >= 0 && o.adaptivity <= 1)) throw std::invalid_argument("surface: adaptivity must be 0 to 1");
}

TriangleMesh surface_of_points(const std::vector<double>& points, const SurfaceOptions& options) {
  check(options);
  std::vector<std::size_t> members;
  for (std::size_t i = 0; i < points.size() / 3; ++i)
    if (std::isfinite(points[3 * i]) && std::isfinite(points[3 * i + 1]) && std::isfinite(points[3 * i + 2]))
      members.push_back(i);
  if (members.empty()) return {};
  return surface_of_group(points, members, options);
}

TriangleMesh surface_of_frame(const io::Frame& frame, const SurfaceOptions& options, SurfaceStats* stats) {
  check(options);
  const io::FrameArray* piece = frame.find("piece");
  const io::FrameArray* material = frame.find("material");
  // Group key: (0, piece) for a piece, (1, material) for the rest.
  std::map<std::pair<int, std::int64_t>, std::vector<std::size_t>> groups;
  for (std::size_t i = 0; i < frame.size(); ++i) {
    const double* p = &frame.points[3 * i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
    const double piece_id = piece && !piece->integer ? piece->reals[i] : -1;
    if (piece_id >= 0) groups[{0, static_cast<std::int64_t>(piece_id)}].push_back(i);
    else groups[{1, material && material->integer ? material->ints[i] : 0}].push_back(i);
  }
  TriangleMesh mesh;
  for (const auto& [key, members] : groups) mesh.append(surface_of_group(frame.points, members, options));
  if (stats) {
    stats->groups = groups.size();
    stats->components = mesh_components(mesh);
    stats->closed = mesh_closed(mesh);
  }
  return mesh;
}

}  // namespace sph::surface
