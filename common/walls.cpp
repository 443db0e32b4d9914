#include "common/walls.h"

#include <cmath>
#include <numbers>

namespace sph {

// The moving wall travels inward by up to `amplitude`: offset = A (1 - cos(2 pi f (t - t0))) / 2,
// which starts at rest, so switching it on does not kick the fluid.
Real BoxWalls::moving_wall_offset(Real t) const {
  if (!domain.wall_motion || t < domain.wall_motion->start_time) return 0;
  const auto& m = *domain.wall_motion;
  return 0.5 * m.amplitude * (1 - std::cos(2 * std::numbers::pi * m.frequency * (t - m.start_time)));
}

Real BoxWalls::moving_wall_speed(Real t) const {
  if (!domain.wall_motion || t < domain.wall_motion->start_time) return 0;
  const auto& m = *domain.wall_motion;
  const Real w = 2 * std::numbers::pi * m.frequency;
  return 0.5 * m.amplitude * w * std::sin(w * (t - m.start_time)) * sim_scale;
}

std::array<WallPlane, 6> BoxWalls::planes(Real t) const {
  std::array<WallPlane, 6> w;
  for (int ax = 0; ax < 3; ++ax) {
    WallPlane& lo = w[2 * ax];
    WallPlane& hi = w[2 * ax + 1];
    lo.point = domain.min;
    lo.normal = Vec3::Zero();
    lo.normal[ax] = 1;
    hi.point = domain.max;
    hi.normal = -lo.normal;
  }
  // Sloped floor z = min.z + slope (x - min.x), normal (-slope, 0, 1) normalised (FLUIDS tumbler).
  w[4].normal = Vec3(-domain.floor_slope, 0, 1).normalized();
  if (domain.wall_motion) {
    const int ax = domain.wall_motion->axis;
    WallPlane& moving = w[2 * ax + (domain.wall_motion->max_side ? 1 : 0)];
    moving.point += moving_wall_offset(t) * moving.normal;
    moving.velocity = moving_wall_speed(t) * moving.normal;
  }
  return w;
}

void BoxWalls::apply(ParticleSet& p, Real time) const {
  const auto walls = planes(time);
  const Index n = static_cast<Index>(p.size());
#pragma omp parallel for schedule(static)
  for (Index i = 0; i < n; ++i)
    if (!(p.flags[i] & (kFixed | kKinematic))) p.acceleration[i] += acceleration(p, i, walls);
}

}  // namespace sph
