#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "common/shapes.h"

namespace sph {
namespace {

namespace fs = std::filesystem;

// A fresh folder under the system's temp folder, removed at the end of the test.
struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() /
           ("sph_test_shapes_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path / name) << text;
    return (path / name).string();
  }
};

// The unit cube [0,1]^3, triangles wound counter-clockwise seen from outside.
const char* kCubeObj = R"(v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
f 1 3 2
f 1 4 3
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 2 3 7
f 2 7 6
f 3 4 8
f 3 8 7
f 4 1 5
f 4 5 8
)";

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Shapes, BoxIncludesItsBoundary) {
  Shape s;
  s.type = Shape::Type::Box, s.min = Vec3(0, 0, 0), s.max = Vec3(1, 2, 3);
  EXPECT_TRUE(s.contains(Vec3(0.5, 1, 1.5)));
  EXPECT_TRUE(s.contains(Vec3(0, 2, 3)));
  EXPECT_FALSE(s.contains(Vec3(1.0001, 1, 1)));
  EXPECT_FALSE(s.contains(Vec3(0.5, -0.0001, 1)));
  EXPECT_EQ(s.bounds().lo, Vec3(0, 0, 0));
  EXPECT_EQ(s.bounds().hi, Vec3(1, 2, 3));
  EXPECT_STREQ(shape_type_name(s.type), "box");
}

TEST(Shapes, Sphere) {
  Shape s;
  s.type = Shape::Type::Sphere, s.center = Vec3(1, 1, 1), s.radius = 0.5;
  EXPECT_TRUE(s.contains(Vec3(1.5, 1, 1)));    // on the surface
  EXPECT_TRUE(s.contains(Vec3(1.3, 1.3, 1)));  // |d| = 0.424
  EXPECT_FALSE(s.contains(Vec3(1.36, 1.36, 1)));  // |d| = 0.509
  EXPECT_EQ(s.bounds().lo, Vec3(0.5, 0.5, 0.5));
  EXPECT_EQ(s.bounds().hi, Vec3(1.5, 1.5, 1.5));
}

TEST(Shapes, CylinderAndCapsule) {
  Shape c;
  c.type = Shape::Type::Cylinder, c.a = Vec3(0, 0, 0), c.b = Vec3(2, 0, 0), c.radius = 1;
  EXPECT_TRUE(c.contains(Vec3(1, 0.99, 0)));
  EXPECT_TRUE(c.contains(Vec3(2, 0, 0.5)));    // on the end disc
  EXPECT_FALSE(c.contains(Vec3(2.01, 0, 0)));  // beyond the end
  EXPECT_FALSE(c.contains(Vec3(1, 0.8, 0.8)));  // radial distance 1.13
  EXPECT_TRUE(c.bounds().lo.isApprox(Vec3(0, -1, -1)));
  EXPECT_TRUE(c.bounds().hi.isApprox(Vec3(2, 1, 1)));

  Shape k = c;
  k.type = Shape::Type::Capsule;
  EXPECT_TRUE(k.contains(Vec3(2.9, 0, 0)));  // in the end cap, outside the cylinder
  EXPECT_FALSE(k.contains(Vec3(3.01, 0, 0)));
  EXPECT_TRUE(k.contains(Vec3(-0.6, 0.6, 0.5)));  // distance to a = 0.97
  EXPECT_EQ(k.bounds().lo, Vec3(-1, -1, -1));
  EXPECT_EQ(k.bounds().hi, Vec3(3, 1, 1));
}

TEST(Shapes, TiltedCylinderBoundsAreTight) {
  // Axis along (1,1,0)/sqrt2: the end discs reach r/sqrt2 along x and y and r along z.
  Shape c;
  c.type = Shape::Type::Cylinder, c.a = Vec3(0, 0, 0), c.b = Vec3(1, 1, 0), c.radius = 1;
  const Real e = 1 / std::sqrt(2.0);
  EXPECT_TRUE(c.bounds().lo.isApprox(Vec3(-e, -e, -1)));
  EXPECT_TRUE(c.bounds().hi.isApprox(Vec3(1 + e, 1 + e, 1)));
  // The extreme points are inside (boundary) and just beyond them is outside.
  EXPECT_TRUE(c.contains(Vec3(-e * 0.999, e * 0.999, 0)));
  EXPECT_FALSE(c.contains(Vec3(-e * 1.01, e * 1.01, 0)));
}

TEST(Shapes, ClosedCubeObjLoadsPlacedAndAnswersInside) {
  TempDir dir;
  const auto mesh = load_obj_mesh(dir.write("cube.obj", kCubeObj), 2.0, Vec3(1, 0, 0));
  EXPECT_EQ(mesh->vertices.size(), 8u);
  EXPECT_EQ(mesh->triangles.size(), 12u);
  EXPECT_EQ(mesh->bounds.lo, Vec3(1, 0, 0));
  EXPECT_EQ(mesh->bounds.hi, Vec3(3, 2, 2));
  EXPECT_TRUE(mesh->contains(Vec3(2, 1, 1)));
  EXPECT_TRUE(mesh->contains(Vec3(2.999, 1.999, 0.001)));
  EXPECT_FALSE(mesh->contains(Vec3(0.5, 1, 1)));
  EXPECT_FALSE(mesh->contains(Vec3(2, 1, 2.001)));
  EXPECT_FALSE(mesh->contains(Vec3(10, -3, 7)));

  Shape s;
  s.type = Shape::Type::Mesh, s.mesh = mesh;
  EXPECT_TRUE(s.contains(Vec3(1.5, 0.5, 1.5)));
  EXPECT_FALSE(s.contains(Vec3(3.5, 0.5, 1.5)));
  EXPECT_EQ(s.bounds().hi, Vec3(3, 2, 2));
}

TEST(Shapes, QuadFacesAndInwardOrientationAreHandled) {
  // The same cube as quads, wound clockwise from outside (inward): triangulated and flipped.
  TempDir dir;
  const auto mesh = load_obj_mesh(dir.write("quads.obj", R"(v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
f 1 2 3 4
f 5 8 7 6
f 1 5 6 2
f 2 6 7 3
f 3 7 8 4
f 4 8 5 1
)"),
                                  1.0, Vec3::Zero());
  EXPECT_EQ(mesh->triangles.size(), 12u);
  EXPECT_TRUE(mesh->contains(Vec3(0.5, 0.5, 0.5)));
  EXPECT_FALSE(mesh->contains(Vec3(1.5, 0.5, 0.5)));
}

TEST(Shapes, WindingNumberMatchesATetrahedronsHalfSpaces) {
  // Tetrahedron (0,0,0), (1,0,0), (0,1,0), (0,0,1): inside iff x, y, z >= 0 and x+y+z <= 1.
  TempDir dir;
  const auto mesh = load_obj_mesh(dir.write("tet.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                                                       "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"),
                                  1.0, Vec3::Zero());
  std::mt19937_64 rng(7);
  int inside = 0;
  for (int i = 0; i < 2000; ++i) {
    Vec3 p;
    for (int k = 0; k < 3; ++k) p[k] = -0.25 + 1.5 * static_cast<double>(rng() >> 11) * 0x1.0p-53;
    const Real margin = std::min({p.x(), p.y(), p.z(), 1 - p.sum()});
    if (std::fabs(margin) < 1e-9) continue;  // on the surface: either answer is fine
    EXPECT_EQ(mesh->contains(p), margin > 0) << p.transpose();
    inside += margin > 0;
  }
  EXPECT_GT(inside, 50);  // the sample really tested both sides
}

TEST(Shapes, OpenMeshIsRejected) {
  TempDir dir;
  std::string text = kCubeObj;
  text = text.substr(0, text.find("f 5 6 7")) + text.substr(text.find("f 1 2 6"));  // drop the top face
  const std::string path = dir.write("open.obj", text);
  const std::string msg = error_of([&] { load_obj_mesh(path, 1.0, Vec3::Zero()); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_NE(msg.find("mesh is not closed"), std::string::npos) << msg;
  EXPECT_NE(msg.find("shared by 1 triangle(s)"), std::string::npos) << msg;
}

TEST(Shapes, InconsistentOrientationIsRejected) {
  TempDir dir;
  std::string text = kCubeObj;
  text.replace(text.find("f 5 6 7"), 7, "f 5 7 6");  // one triangle flipped
  const std::string msg = error_of([&] { load_obj_mesh(dir.write("flip.obj", text), 1.0, Vec3::Zero()); });
  EXPECT_NE(msg.find("not consistently oriented"), std::string::npos) << msg;
}

TEST(Shapes, MissingAndEmptyMeshFiles) {
  TempDir dir;
  EXPECT_NE(error_of([&] { load_obj_mesh((dir.path / "nope.obj").string(), 1.0, Vec3::Zero()); }).find("not found"),
            std::string::npos);
  EXPECT_NE(error_of([&] { load_obj_mesh(dir.write("empty.obj", "# nothing\n"), 1.0, Vec3::Zero()); })
                .find("no triangles"),
            std::string::npos);
}

}  // namespace
}  // namespace sph
