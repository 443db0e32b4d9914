#include "common/walls.h"

#include <cmath>
#include <limits>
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

WallSet BoxWalls::walls_at(Real t) const {
  WallSet out{planes(t), Vec3::Constant(-std::numeric_limits<Real>::infinity()),
              Vec3::Constant(std::numeric_limits<Real>::infinity())};
  // A wall of normal +-e_a at point p pushes x only where fl(fl(+-(x_a - p_a)) s) < reach (s
  // the scale): x_a beyond p_a +- m, m = reach / s widened by 1e-9, rounds to at least reach
  // there. The further 1e-9 (|p_a| + m) covers the rounding of the box's own edge.
  const Real m = 2 * particle_radius / sim_scale * (1 + 1e-9);
  for (const WallPlane& w : out.planes) {
    int axis = -1;
    for (int a = 0; a < 3; ++a)
      if (std::abs(w.normal[a]) == 1 && w.normal[(a + 1) % 3] == 0 && w.normal[(a + 2) % 3] == 0) axis = a;
    if (axis < 0 || !std::isfinite(w.point[axis]) || !(m >= 0) || !std::isfinite(m)) {  // tilted: no clear box
      out.clear_lo.setConstant(std::numeric_limits<Real>::infinity());
      out.clear_hi.setConstant(-std::numeric_limits<Real>::infinity());
      return out;
    }
    const Real edge = m + 1e-9 * (std::abs(w.point[axis]) + m);
    if (w.normal[axis] > 0) out.clear_lo[axis] = std::max(out.clear_lo[axis], w.point[axis] + edge);
    else out.clear_hi[axis] = std::min(out.clear_hi[axis], w.point[axis] - edge);
  }
  return out;
}

void BoxWalls::apply(ParticleSet& p, Real time) const {
  const WallSet walls = walls_at(time);
  const Index n = static_cast<Index>(p.size());
#pragma omp parallel for schedule(static)
  for (Index i = 0; i < n; ++i)
    if (!(p.flags[i] & (kFixed | kKinematic))) p.acceleration[i] += acceleration(p, i, walls);
}

}  // namespace sph
