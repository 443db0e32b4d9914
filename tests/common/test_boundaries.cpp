// Box walls, colliders and handle paths.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/colliders.h"
#include "common/handles.h"
#include "common/walls.h"

namespace sph {
namespace {

TEST(BoxWalls, PenaltySpringAndDamperAsInFluids) {
  BoxWalls w;
  w.domain.min = Vec3(0, 0, 0);
  w.domain.max = Vec3(10, 10, 10);
  w.domain.wall_stiffness = 1000;
  w.domain.wall_damping = 10;
  w.particle_radius = 0.5;  // reach 1 scene unit at sim_scale 1
  w.sim_scale = 1;
  ParticleSet p;
  p.add(Vec3(5, 5, 0.25), Vec3(0, 0, -2), 1, 0);  // 0.75 into the floor's shell, moving down
  p.add(Vec3(5, 5, 5), Vec3::Zero(), 1, 0);       // far from every wall
  w.apply(p, 0);
  EXPECT_NEAR(p.acceleration[0].z(), 1000 * 0.75 + 10 * 2, 1e-12);
  EXPECT_NEAR(p.acceleration[0].x(), 0, 1e-12);
  EXPECT_EQ(p.acceleration[1], Vec3::Zero());
}

TEST(BoxWalls, SlopedFloorPushesAlongItsNormal) {
  BoxWalls w;
  w.domain.min = Vec3(0, 0, 0);
  w.domain.max = Vec3(10, 10, 10);
  w.domain.floor_slope = 0.5;
  w.domain.wall_damping = 0;
  w.particle_radius = 0.5;
  ParticleSet p;
  p.add(Vec3(4, 5, 2), Vec3::Zero(), 1, 0);  // floor at z = 2 here: on the plane
  w.apply(p, 0);
  const Vec3 n = Vec3(-0.5, 0, 1).normalized();
  EXPECT_NEAR(p.acceleration[0].dot(n), w.domain.wall_stiffness * 1.0, 1e-9);
  EXPECT_NEAR((p.acceleration[0] - p.acceleration[0].dot(n) * n).norm(), 0, 1e-9);
}

// Whether any wall pushes x: its penalty shell, measured wall by wall as acceleration() does.
bool some_wall_pushes(const BoxWalls& box, const WallSet& walls, const Vec3& x) {
  for (const WallPlane& w : walls.planes)
    if (2 * box.particle_radius - w.distance(x) * box.sim_scale > 0) return true;
  return false;
}

// The box clear of walls lets acceleration() skip measuring the walls: no point inside it may
// be within any wall's reach, however its coordinates round, also for a domain far from the
// origin and a moving wall; and it is not much smaller than the walls allow.
TEST(BoxWalls, TheBoxClearOfWallsHoldsNoPointAWallReaches) {
  BoxWalls box;
  box.domain.min = Vec3(1e5, -3, 0.1);
  box.domain.max = Vec3(1e5 + 10, 7, 10.1);
  box.domain.wall_motion = WallMotion{1, true, 2.0, 0.5, 0.0};
  box.particle_radius = 0.004;
  box.sim_scale = 0.01;  // reach 0.8 scene units
  const WallSet walls = box.walls_at(0.7);
  const Real reach = 2 * box.particle_radius / box.sim_scale;
  int clear = 0;
  for (int axis = 0; axis < 3; ++axis)
    for (const bool upper : {false, true}) {
      const WallPlane& w = walls.planes[2 * axis + upper];
      // Points across the shell's edge and across the box's, a few ulps apart, elsewhere well
      // inside the domain.
      const Real shell_edge = w.point[axis] + (upper ? -reach : reach);
      const Real box_edge = upper ? walls.clear_hi[axis] : walls.clear_lo[axis];
      for (const Real edge : {shell_edge, box_edge})
        for (int step = -2000; step <= 2000; ++step) {
          Vec3 x = 0.5 * (box.domain.min + box.domain.max);
          x[axis] = edge + step * 4 * std::numeric_limits<Real>::epsilon() * std::max<Real>(1, std::abs(edge));
          if (walls.clear_of_walls(x)) {
            ++clear;
            EXPECT_FALSE(some_wall_pushes(box, walls, x)) << "axis " << axis << ", step " << step;
          }
        }
      Vec3 near_edge = 0.5 * (box.domain.min + box.domain.max);  // 1% of the reach beyond the shell
      near_edge[axis] = w.point[axis] + (upper ? -1.01 : 1.01) * reach;
      EXPECT_TRUE(walls.clear_of_walls(near_edge)) << "axis " << axis;
    }
  EXPECT_GT(clear, 6 * 1000);  // (about half the points across each box edge)
  // The sloped floor is tilted: no box, every particle measured.
  box.domain.floor_slope = 0.1;
  EXPECT_FALSE(box.walls_at(0.7).clear_of_walls(0.5 * (box.domain.min + box.domain.max)));
}

TEST(BoxWalls, MovingWallStartsAtRestAndReachesItsAmplitude) {
  BoxWalls w;
  w.domain.wall_motion = WallMotion{0, false, 2.0, 0.5, 1.0};
  EXPECT_EQ(w.moving_wall_offset(0.5), 0);
  EXPECT_NEAR(w.moving_wall_offset(1.0), 0, 1e-15);
  EXPECT_NEAR(w.moving_wall_offset(2.0), 2.0, 1e-12);  // half a period after the start
  EXPECT_NEAR(w.moving_wall_speed(1.0), 0, 1e-15);
  // The speed is the derivative of the offset.
  const Real t = 1.3, e = 1e-6;
  EXPECT_NEAR(w.moving_wall_speed(t), (w.moving_wall_offset(t + e) - w.moving_wall_offset(t - e)) / (2 * e), 1e-6);
}

TEST(Colliders, SignedDistancesOfEachShape) {
  Vec3 n;
  ColliderDesc plane;
  plane.point = Vec3(0, 0, 1);
  plane.normal = Vec3(0, 0, 2);
  EXPECT_NEAR(collider_signed_distance(plane, Vec3(3, 4, 1.5), n), 0.5, 1e-15);
  EXPECT_EQ(n, Vec3(0, 0, 1));
  ColliderDesc sphere;
  sphere.type = ColliderDesc::Type::Sphere;
  sphere.radius = 1;
  EXPECT_NEAR(collider_signed_distance(sphere, Vec3(0, 3, 0), n), 2, 1e-15);
  EXPECT_NEAR(n.y(), 1, 1e-15);
  ColliderDesc capsule;
  capsule.type = ColliderDesc::Type::Capsule;
  capsule.a = Vec3(0, 0, 0);
  capsule.b = Vec3(4, 0, 0);
  capsule.radius = 0.5;
  EXPECT_NEAR(collider_signed_distance(capsule, Vec3(2, 0, 1), n), 0.5, 1e-15);
  EXPECT_NEAR(collider_signed_distance(capsule, Vec3(-1, 0, 0), n), 0.5, 1e-15);
  EXPECT_NEAR(collider_signed_distance(capsule, Vec3(2, 0.25, 0), n), -0.25, 1e-15);
  ColliderDesc box;
  box.type = ColliderDesc::Type::Box;
  box.min = Vec3(0, 0, 0);
  box.max = Vec3(2, 2, 2);
  EXPECT_NEAR(collider_signed_distance(box, Vec3(1, 1, 2.5), n), 0.5, 1e-15);
  EXPECT_EQ(n, Vec3(0, 0, 1));
  EXPECT_NEAR(collider_signed_distance(box, Vec3(3, 3, 1), n), std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(collider_signed_distance(box, Vec3(1, 1.8, 1), n), -0.2, 1e-15);
  EXPECT_EQ(n, Vec3(0, 1, 0));
}

TEST(Colliders, CoulombFrictionIsBoundedByMuTimesNormalAndNeverReversesSliding) {
  Colliders c;
  ColliderDesc floor;
  floor.friction = 0.5;
  floor.damping = 0.0;
  floor.stiffness = 100.0;
  c.list = {floor};
  c.particle_radius = 0.5;
  ParticleSet p;
  p.add(Vec3(0, 0, 0.5), Vec3(10, 0, 0), 1, 0);    // fast slide: friction = mu a_n
  p.add(Vec3(0, 0, 0.5), Vec3(1e-4, 0, 0), 1, 0);  // slow slide: friction stops it, no more
  const Real dt = 0.01;
  c.apply(p, dt);
  EXPECT_NEAR(p.acceleration[0].z(), 100 * 0.5, 1e-12);
  EXPECT_NEAR(p.acceleration[0].x(), -0.5 * 50, 1e-12);
  EXPECT_NEAR(p.acceleration[1].x(), -1e-4 / dt, 1e-15);
}

// A rough floor holds solid particles off by its asperity height and lets fluid particles
// reach the surface: the contact shell is 2 radii, plus the roughness for solids only.
TEST(Colliders, RoughnessHoldsSolidsOffTheSurfaceAndNotFluid) {
  Colliders c;
  ColliderDesc floor;
  floor.damping = 0.0;
  floor.stiffness = 100.0;
  floor.roughness = 0.5;  // scene units; sim_scale 0.1 makes it 0.05 m
  c.list = {floor};
  c.particle_radius = 0.02;  // shell 0.04 m
  c.sim_scale = 0.1;
  c.material_is_solid = {0, 1};
  ParticleSet p;
  p.add(Vec3(0, 0, 0.3), Vec3::Zero(), 1, 0);  // fluid 0.03 m up: 0.01 m into its shell
  p.add(Vec3(0, 0, 0.3), Vec3::Zero(), 2, 1);  // solid at the same height: 0.06 m into its shell
  p.add(Vec3(0, 0, 0.5), Vec3::Zero(), 1, 0);  // fluid 0.05 m up: clear
  p.add(Vec3(0, 0, 0.5), Vec3::Zero(), 2, 1);  // solid 0.05 m up: 0.04 m in
  c.apply(p, 0.01);
  EXPECT_NEAR(p.acceleration[0].z(), 100 * 0.01, 1e-12);
  EXPECT_NEAR(p.acceleration[1].z(), 100 * 0.06, 1e-12);
  EXPECT_EQ(p.acceleration[2].z(), 0);
  EXPECT_NEAR(p.acceleration[3].z(), 100 * 0.04, 1e-12);
  // The load of the solid material alone: minus its particles' contact forces.
  EXPECT_NEAR(c.load(p, 0, 0.01, 1).z(), -2 * 100 * (0.06 + 0.04), 1e-12);
  EXPECT_NEAR(c.load(p, 0, 0.01).z(), -100 * (0.01 + 0.12 + 0.08), 1e-12);
}

TEST(HandlePath, PiecewiseLinearAndHeldOutsideTheKeys) {
  const std::vector<Keyframe> path = {{1.0, Vec3(0, 0, 0)}, {2.0, Vec3(2, 0, 0)}, {4.0, Vec3(2, 4, 0)}};
  EXPECT_EQ(path_offset(path, 0.0), Vec3(0, 0, 0));
  EXPECT_EQ(path_offset(path, 1.5), Vec3(1, 0, 0));
  EXPECT_EQ(path_offset(path, 3.0), Vec3(2, 2, 0));
  EXPECT_EQ(path_offset(path, 9.0), Vec3(2, 4, 0));
  EXPECT_EQ(path_velocity(path, 1.5), Vec3(2, 0, 0));
  EXPECT_EQ(path_velocity(path, 3.0), Vec3(0, 2, 0));
  EXPECT_EQ(path_velocity(path, 9.0), Vec3(0, 0, 0));
}

}  // namespace
}  // namespace sph
