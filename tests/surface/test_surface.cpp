// Particle surfaces (apps/surface): a sphere of particles gives one closed surface enclosing the
// sphere's volume; torn pieces give one closed surface each; the files read back.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "surface/mesh.h"
#include "surface/particle_surface.h"
#include "surface/surface_run.h"
#include "../apps/cli_helpers.h"

namespace sph::surface {
namespace {

namespace fs = std::filesystem;

// Lattice points (spacing s, cell-centred about the origin) inside a sphere of radius r.
std::vector<double> lattice_ball(double r, double s, const Vec3& centre = Vec3::Zero()) {
  std::vector<double> p;
  const int n = static_cast<int>(std::ceil(r / s)) + 1;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -n; k <= n; ++k) {
        const Vec3 x = s * Vec3(i + 0.5, j + 0.5, k + 0.5);
        if (x.norm() <= r) p.insert(p.end(), {centre.x() + x.x(), centre.y() + x.y(), centre.z() + x.z()});
      }
  return p;
}

// Lattice points filling the box [lo, lo + n s) cell by cell.
std::vector<double> lattice_box(const Vec3& lo, int nx, int ny, int nz, double s) {
  std::vector<double> p;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k) {
        const Vec3 x = lo + s * Vec3(i + 0.5, j + 0.5, k + 0.5);
        p.insert(p.end(), {x.x(), x.y(), x.z()});
      }
  return p;
}

TEST(Surface, SphereOfParticlesIsOneClosedSurfaceOfItsVolume) {
  const double s = 0.01;
  for (const double r : {0.06, 0.1, 0.15}) {
    SurfaceOptions o;
    o.spacing = s;
    const TriangleMesh mesh = surface_of_points(lattice_ball(r, s), o);
    const double sphere = 4.0 / 3.0 * M_PI * r * r * r;
    std::printf("r = %.2f: %zu triangles, volume %.4g of the sphere's\n", r, mesh.triangle_count(), mesh_volume(mesh) / sphere);
    EXPECT_TRUE(mesh_closed(mesh));
    EXPECT_EQ(mesh_components(mesh), 1u);
    EXPECT_NEAR(mesh_volume(mesh) / sphere, 1.0, 0.10) << "r = " << r;
  }
}

TEST(Surface, BoxOfParticlesEnclosesItsCells) {
  const double s = 0.01;
  SurfaceOptions o;
  o.spacing = s;
  const TriangleMesh mesh = surface_of_points(lattice_box(Vec3::Zero(), 20, 12, 8, s), o);
  const double cells = 20 * 12 * 8 * s * s * s;
  std::printf("box: volume %.4g of its cells'\n", mesh_volume(mesh) / cells);
  EXPECT_TRUE(mesh_closed(mesh));
  EXPECT_NEAR(mesh_volume(mesh) / cells, 1.0, 0.10);
}

// Two blocks in contact (no gap between their outer particles' cells): as one group they make
// one surface; labelled as two torn pieces they make two closed ones, each of its block's volume.
TEST(Surface, PiecesAreMeshedApartEvenWhenTouching) {
  const double s = 0.01;
  io::Frame frame;
  frame.points = lattice_box(Vec3::Zero(), 10, 10, 10, s);
  const std::vector<double> right = lattice_box(Vec3(0.1, 0, 0), 10, 10, 10, s);
  frame.points.insert(frame.points.end(), right.begin(), right.end());
  const std::size_t n = frame.size();
  frame.arrays.push_back({"material", 1, true, {}, std::vector<std::int64_t>(n, 0)});
  SurfaceOptions o;
  o.spacing = s;
  SurfaceStats stats;
  EXPECT_EQ(mesh_components(surface_of_frame(frame, o, &stats)), 1u);
  EXPECT_EQ(stats.groups, 1u);

  io::FrameArray piece{"piece", 1, false, std::vector<double>(n, 0.0), {}};
  for (std::size_t i = n / 2; i < n; ++i) piece.reals[i] = 1;
  frame.arrays.push_back(piece);
  const TriangleMesh mesh = surface_of_frame(frame, o, &stats);
  EXPECT_EQ(stats.groups, 2u);
  EXPECT_EQ(stats.components, 2u);
  EXPECT_TRUE(stats.closed);
  // Each closed component encloses about one block; vertices lie near their own piece.
  std::vector<std::uint32_t> component;
  ASSERT_EQ(mesh_components(mesh, &component), 2u);
  for (std::uint32_t c = 0; c < 2; ++c) {
    TriangleMesh part;
    part.vertices = mesh.vertices;
    for (std::size_t t = 0; t < mesh.triangle_count(); ++t)
      if (component[mesh.triangles[3 * t]] == c)
        part.triangles.insert(part.triangles.end(), &mesh.triangles[3 * t], &mesh.triangles[3 * t] + 3);
    EXPECT_TRUE(mesh_closed(part));
    EXPECT_NEAR(mesh_volume(part) / (1000 * s * s * s), 1.0, 0.10);
  }
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const std::int64_t p = mesh.vertex_particle[v];
    ASSERT_GE(p, 0);
    EXPECT_EQ(piece.reals[p] == 1, mesh.vertices[3 * v] > 0.1f) << "vertex " << v;
  }
}

TEST(Surface, NonFiniteParticlesAreLeftOutAndBadOptionsRefused) {
  const double s = 0.01;
  std::vector<double> points = lattice_box(Vec3::Zero(), 6, 6, 6, s);
  points.insert(points.end(), {NAN, 0.0, 0.0, 0.0, INFINITY, 0.0});
  SurfaceOptions o;
  o.spacing = s;
  const TriangleMesh mesh = surface_of_points(points, o);
  EXPECT_TRUE(mesh_closed(mesh));
  EXPECT_EQ(mesh_components(mesh), 1u);
  EXPECT_TRUE(surface_of_points({}, o).triangles.empty());
  using Spoil = void (*)(SurfaceOptions&);
  for (Spoil bad : {+[](SurfaceOptions& x) { x.spacing = 0; }, +[](SurfaceOptions& x) { x.voxel = 0.01; },
                    +[](SurfaceOptions& x) { x.sphere_radius = 0.2; }, +[](SurfaceOptions& x) { x.smoothing = -1; },
                    +[](SurfaceOptions& x) { x.adaptivity = 2; }}) {
    SurfaceOptions b = o;
    bad(b);
    EXPECT_THROW(check(b), std::invalid_argument);
  }
}

// Volume, closedness and components on meshes whose answers are known exactly.
TEST(Mesh, TetrahedronVolumeClosednessAndFiles) {
  TriangleMesh tet;
  tet.vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  tet.triangles = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};  // outward
  tet.vertex_particle = {0, 1, 2, 3};
  EXPECT_NEAR(mesh_volume(tet), 1.0 / 6, 1e-12);
  EXPECT_TRUE(mesh_closed(tet));
  TriangleMesh two = tet;
  TriangleMesh moved = tet;
  for (std::size_t v = 0; v < 4; ++v) moved.vertices[3 * v] += 5;
  two.append(moved);
  EXPECT_EQ(mesh_components(two), 2u);
  EXPECT_NEAR(mesh_volume(two), 2.0 / 6, 1e-12);
  TriangleMesh open = tet;
  open.triangles.resize(9);  // one face missing
  EXPECT_FALSE(mesh_closed(open));
  TriangleMesh flipped = tet;
  std::swap(flipped.triangles[1], flipped.triangles[2]);  // one face wound the wrong way
  EXPECT_FALSE(mesh_closed(flipped));

  test::TempDir dir("mesh_files");
  const std::string obj = (dir.path / "tet.obj").string();
  write_mesh(obj, two);
  const TriangleMesh back = read_obj(obj);
  EXPECT_EQ(back.triangles, two.triangles);
  EXPECT_EQ(back.vertices, two.vertices);
  const std::string ply = (dir.path / "tet.ply").string();
  write_mesh(ply, two);
  const std::string bytes = test::read_text(ply);
  EXPECT_NE(bytes.find("element vertex 8\n"), std::string::npos);
  EXPECT_NE(bytes.find("element face 8\n"), std::string::npos);
  // header, 8 vertices of 16 bytes, 8 faces of 13 bytes
  EXPECT_EQ(bytes.size(), bytes.find("end_header\n") + 11 + 8 * 16 + 8 * 13);
  EXPECT_THROW(write_mesh((dir.path / "tet.stl").string(), two), std::invalid_argument);
  std::ofstream(dir.path / "bad.obj") << "v 0 0 0\nv 1 0 0\nf 1 2 7\n";
  try {
    read_obj((dir.path / "bad.obj").string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.obj:3"), std::string::npos) << e.what();
  }
}

// `sph run --surface` on a bar cut through its middle and pulled apart: the last frame's
// surfaces, 0.1 s after the cut (the halves about 10 cm apart) and at the end (40 cm), are two
// closed pieces, one each side of the cut, together of the bar's volume. Frame 0 is the state
// before the cut: one surface.
TEST(SurfaceCommand, TornBarGivesTwoClosedSurfaces) {
  test::TempDir out("surface_torn_bar");
  const auto r = test::run_sph("run " + test::source_path("tests/scenes/torn_bar.json") + " --quiet --surface --out " +
                               out.str() + " --force");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("last frame: 2 surfaces"), std::string::npos) << r.out;
  const double bar = 0.4 * 0.1 * 0.1;
  EXPECT_EQ(mesh_components(read_obj((out.path / "surfaces" / "surface_000000.obj").string())), 1u);
  for (const char* name : {"surface_000001.obj", "surface_000004.obj"}) {
    const TriangleMesh mesh = read_obj((out.path / "surfaces" / name).string());
    std::vector<std::uint32_t> component;
    ASSERT_EQ(mesh_components(mesh, &component), 2u) << name;
    EXPECT_TRUE(mesh_closed(mesh)) << name;
    double x_mean[2] = {0, 0};
    std::size_t count[2] = {0, 0};
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) x_mean[component[v]] += mesh.vertices[3 * v], ++count[component[v]];
    for (int c = 0; c < 2; ++c) x_mean[c] /= count[c];
    EXPECT_GT(std::abs(x_mean[0] - x_mean[1]), 0.15) << name;  // one on each side of the cut
    EXPECT_NEAR(mesh_volume(mesh) / bar, 1.0, 0.15) << name;   // stretched a little by the pull
  }
  // Bad options are refused with exit 2 and a message.
  const auto bad = test::run_sph("surface " + out.str() + " --voxel 0.001");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.out.find("voxel"), std::string::npos) << bad.out;
  EXPECT_EQ(test::run_sph("surface /no/such/run").exit_code, 2);
}

}  // namespace
}  // namespace sph::surface
