#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <set>

#include "common/fill.h"

namespace sph {
namespace {

Shape box(Vec3 lo, Vec3 hi) {
  Shape s;
  s.type = Shape::Type::Box, s.min = lo, s.max = hi;
  return s;
}

TEST(Fill, UnitBoxAtQuarterSpacingGivesTheSixtyFourCellCentres) {
  const auto p = fill_lattice(box(Vec3(0, 0, 0), Vec3(1, 1, 1)), 0.25, 0, 1);
  ASSERT_EQ(p.size(), 64u);
  const std::set<Real> centres{0.125, 0.375, 0.625, 0.875};
  for (const auto& x : p)
    for (int i = 0; i < 3; ++i) EXPECT_TRUE(centres.count(x[i])) << x.transpose();
  // Order: x fastest, then y, then z.
  EXPECT_EQ(p[0], Vec3(0.125, 0.125, 0.125));
  EXPECT_EQ(p[1], Vec3(0.375, 0.125, 0.125));
  EXPECT_EQ(p[4], Vec3(0.125, 0.375, 0.125));
  EXPECT_EQ(p[16], Vec3(0.125, 0.125, 0.375));
  EXPECT_EQ(p[63], Vec3(0.875, 0.875, 0.875));
  EXPECT_GE(lattice_upper_bound(box(Vec3(0, 0, 0), Vec3(1, 1, 1)), 0.25), 64u);
}

TEST(Fill, OffsetBoxWithInexactRatiosKeepsTheRightCount) {
  // 0.3 / 0.1 is 2.9999999999999996 in doubles: still 3 cells, half a spacing in from lo.
  const auto p = fill_lattice(box(Vec3(-1, 2, 0.5), Vec3(-0.5, 2.3, 0.7)), 0.1, 0, 1);
  EXPECT_EQ(p.size(), 5u * 3u * 2u);
  EXPECT_NEAR(p[0].x(), -0.95, 1e-12);
  EXPECT_NEAR(p[0].y(), 2.05, 1e-12);
  EXPECT_NEAR(p[0].z(), 0.55, 1e-12);
}

TEST(Fill, SphereCountIsNearItsVolumeOverSpacingCubed) {
  Shape s;
  s.type = Shape::Type::Sphere, s.center = Vec3(0.3, -0.2, 1), s.radius = 1;
  const Real spacing = 0.05;
  const auto p = fill_lattice(s, spacing, 0, 1);
  const Real expected = 4.0 / 3.0 * std::numbers::pi / (spacing * spacing * spacing);  // 33510
  EXPECT_NEAR(static_cast<Real>(p.size()), expected, 0.01 * expected);
  for (const auto& x : p) EXPECT_LE((x - s.center).norm(), 1.0);
  EXPECT_GE(lattice_upper_bound(s, spacing), p.size());
}

TEST(Fill, CylinderCountIsNearItsVolume) {
  Shape s;
  s.type = Shape::Type::Cylinder, s.a = Vec3(0, 0, 0), s.b = Vec3(0, 0, 2), s.radius = 0.5;
  const Real spacing = 0.04;
  const auto p = fill_lattice(s, spacing, 0, 1);
  const Real expected = std::numbers::pi * 0.25 * 2 / (spacing * spacing * spacing);  // 24544
  EXPECT_NEAR(static_cast<Real>(p.size()), expected, 0.02 * expected);
}

TEST(Fill, JitterIsDeterministicPerSeedAndBounded) {
  const Shape s = box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  const Real spacing = 0.1, jitter = 0.4;
  const auto plain = fill_lattice(s, spacing, 0, 1);
  const auto a = fill_lattice(s, spacing, jitter, 42);
  const auto b = fill_lattice(s, spacing, jitter, 42);
  const auto c = fill_lattice(s, spacing, jitter, 43);
  ASSERT_EQ(a.size(), plain.size());  // the inside test uses the unjittered centres
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Vec3 d = (a[i] - plain[i]) / spacing;
    EXPECT_LE(d.cwiseAbs().maxCoeff(), jitter / 2) << i;
  }
  // The documented recipe: three draws per particle, in order, from mt19937_64(seed).
  std::mt19937_64 rng(42);
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(a[0][k], plain[0][k] + (unit_uniform(rng()) - 0.5) * jitter * spacing);
  for (int k = 0; k < 3; ++k)
    EXPECT_EQ(a[1][k], plain[1][k] + (unit_uniform(rng()) - 0.5) * jitter * spacing);
}

TEST(Fill, UnitUniformCoversZeroToOne) {
  EXPECT_EQ(unit_uniform(0), 0.0);
  EXPECT_LT(unit_uniform(~std::uint64_t(0)), 1.0);
  EXPECT_EQ(unit_uniform(std::uint64_t(1) << 63), 0.5);
  // The standard fixes mt19937_64's sequence (its 10000th output is 9981545732273789042),
  // so jitter is the same with every standard library.
  std::mt19937_64 rng;
  rng.discard(9999);
  EXPECT_EQ(rng(), 9981545732273789042ull);
}

TEST(Fill, UpperBoundFlagsASpacingTypoWithoutAllocating) {
  const Shape s = box(Vec3(0, 0, 0), Vec3(0.8, 0.8, 0.8));
  EXPECT_GE(lattice_upper_bound(s, 0.0004), 8'000'000'000ull);  // 2000^3
  EXPECT_LE(lattice_upper_bound(s, 0.0004), 8'100'000'000ull);
  EXPECT_EQ(lattice_upper_bound(s, 1e-9), ~std::uint64_t(0));  // saturates
}

TEST(Fill, BadArgumentsThrow) {
  const Shape s = box(Vec3(0, 0, 0), Vec3(1, 1, 1));
  EXPECT_THROW(fill_lattice(s, 0, 0, 1), std::invalid_argument);
  EXPECT_THROW(fill_lattice(s, 0.1, 1.0, 1), std::invalid_argument);
  EXPECT_THROW(lattice_upper_bound(s, -1), std::invalid_argument);
}

TEST(Fill, ClosedMeshCubeFillsLikeTheBox) {
  const auto dir = std::filesystem::temp_directory_path() / "sph_test_fill_mesh";
  std::filesystem::create_directories(dir);
  const auto path = (dir / "cube.obj").string();
  std::ofstream(path) << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                         "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
  Shape m;
  m.type = Shape::Type::Mesh, m.mesh = load_obj_mesh(path, 0.5, Vec3(0.25, 0, 0));
  std::filesystem::remove_all(dir);
  EXPECT_EQ(fill_lattice(m, 0.05, 0, 1), fill_lattice(box(Vec3(0.25, 0, 0), Vec3(0.75, 0.5, 0.5)), 0.05, 0, 1));
}

}  // namespace
}  // namespace sph
