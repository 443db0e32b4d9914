// Paper eq. 2 (the opacity map) and the segment-disk test that decides which pairs a
// fracture disk occludes.
#include <gtest/gtest.h>

#include "fracture/fracture_disk.h"
#include "fracture/opacity.h"

namespace sph {
namespace {

TEST(Opacity, ValuesAtTheCoreEdgeTheRimAndBeyond) {
  const Real k = 2.0;
  // gamma = 0: no opaque core, a linear fall from 1 at the centre to 0 at the rim.
  EXPECT_DOUBLE_EQ(opacity(0, k, 0), 1);
  EXPECT_DOUBLE_EQ(opacity(0.5 * k, k, 0), 0.5);
  EXPECT_DOUBLE_EQ(opacity(k, k, 0), 0);
  EXPECT_DOUBLE_EQ(opacity(1.5 * k, k, 0), 0);
  // gamma = 0.5: opaque to gamma k, then (k - rho) / ((1 - gamma) k).
  EXPECT_DOUBLE_EQ(opacity(0, k, 0.5), 1);
  EXPECT_DOUBLE_EQ(opacity(0.5 * k, k, 0.5), 1);
  EXPECT_DOUBLE_EQ(opacity(0.75 * k, k, 0.5), 0.5);
  EXPECT_NEAR(opacity(0.9 * k, k, 0.5), 0.1 / 0.5, 1e-15);
  EXPECT_DOUBLE_EQ(opacity(k, k, 0.5), 0);
  EXPECT_DOUBLE_EQ(opacity(1.01 * k, k, 0.5), 0);
  // gamma = 1: fully opaque up to the rim, nothing beyond.
  EXPECT_DOUBLE_EQ(opacity(0, k, 1), 1);
  EXPECT_DOUBLE_EQ(opacity(k, k, 1), 1);
  EXPECT_DOUBLE_EQ(opacity(k * (1 + 1e-12), k, 1), 0);
  // A disk of no size occludes nothing.
  EXPECT_DOUBLE_EQ(opacity(0, 0, 1), 0);
}

TEST(Opacity, NeverIncreasesWithDistance) {
  for (Real gamma : {0.0, 0.3, 0.85, 1.0}) {
    Real last = 1;
    for (int k = 0; k <= 200; ++k) {
      const Real a = opacity(k * 0.01, 1.5, gamma);
      EXPECT_LE(a, last + 1e-15);
      EXPECT_GE(a, 0);
      EXPECT_LE(a, 1);
      last = a;
    }
  }
}

FractureDisk unit_disk(Real rigidity = 1) { return {Vec3::Zero(), Vec3(0, 0, 1), 1.0, rigidity}; }

TEST(SegmentDisk, HitInsideTheRadius) {
  const auto hit = plane_crossing(unit_disk(), Vec3(0.2, 0.1, -0.5), Vec3(0.2, 0.1, 1.5));
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR((*hit - Vec3(0.2, 0.1, 0)).norm(), 0, 1e-15);
  EXPECT_DOUBLE_EQ(disk_opacity(unit_disk(), Vec3(0.2, 0.1, -0.5), Vec3(0.2, 0.1, 1.5)), 1);
  // An oblique segment crosses where the line meets the plane.
  const auto oblique = plane_crossing(unit_disk(), Vec3(-0.5, 0, -1), Vec3(0.5, 0, 1));
  ASSERT_TRUE(oblique.has_value());
  EXPECT_NEAR(oblique->norm(), 0, 1e-15);
  // rho = 0.75 with gamma 0.5: half opaque.
  EXPECT_DOUBLE_EQ(disk_opacity(unit_disk(0.5), Vec3(0.75, 0, 1), Vec3(0.75, 0, -1)), 0.5);
}

TEST(SegmentDisk, CrossingOutsideTheRadiusGivesNothing) {
  const Vec3 p(1.2, 0, -0.1), q(1.2, 0, 0.1);
  EXPECT_TRUE(plane_crossing(unit_disk(), p, q).has_value());  // the plane is crossed...
  EXPECT_EQ(disk_opacity(unit_disk(), p, q), 0);               // ...outside the disk
}

TEST(SegmentDisk, ParallelSegmentsNeverHit) {
  // In the plane, and beside it.
  EXPECT_FALSE(plane_crossing(unit_disk(), Vec3(-0.5, 0, 0), Vec3(0.5, 0, 0)).has_value());
  EXPECT_FALSE(plane_crossing(unit_disk(), Vec3(-0.5, 0, 0.1), Vec3(0.5, 0, 0.1)).has_value());
  EXPECT_EQ(disk_opacity(unit_disk(), Vec3(-0.5, 0, 0), Vec3(0.5, 0, 0)), 0);
}

TEST(SegmentDisk, SegmentEndingOnThePlaneCountsOnTheAxisSide) {
  // A point on the plane belongs to the side the axis points to (half-open split), so a
  // segment ending there crosses only when it starts on the other side.
  const auto from_below = plane_crossing(unit_disk(), Vec3(0.1, 0, -0.5), Vec3(0.1, 0, 0));
  ASSERT_TRUE(from_below.has_value());
  EXPECT_NEAR((*from_below - Vec3(0.1, 0, 0)).norm(), 0, 1e-15);
  EXPECT_FALSE(plane_crossing(unit_disk(), Vec3(0.1, 0, 0.5), Vec3(0.1, 0, 0)).has_value());
  // Either orientation of the same segment gives the same answer.
  EXPECT_TRUE(plane_crossing(unit_disk(), Vec3(0.1, 0, 0), Vec3(0.1, 0, -0.5)).has_value());
}

TEST(SegmentDisk, DegenerateSegmentNeverHits) {
  EXPECT_FALSE(plane_crossing(unit_disk(), Vec3(0.1, 0, 0), Vec3(0.1, 0, 0)).has_value());
  EXPECT_FALSE(plane_crossing(unit_disk(), Vec3(0.1, 0, -0.2), Vec3(0.1, 0, -0.2)).has_value());
}

}  // namespace
}  // namespace sph
