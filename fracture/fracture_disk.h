// A fracture disk (paper section 3.1): a disk in the current configuration that occludes the
// elastic pairs whose segments pass through it.
#pragma once

#include <optional>

#include "common/types.h"

namespace sph {

struct FractureDisk {
  Vec3 centre = Vec3::Zero();  // metres
  Vec3 axis{0, 0, 1};          // unit normal of the crack plane
  Real radius = 0;             // k, metres
  Real rigidity = 1;           // gamma in [0, 1]
};

template <class Archive>
void state_fields(Archive& a, FractureDisk& d) {
  a(d.centre), a(d.axis), a(d.radius), a(d.rigidity);
}

// The side of the disk's plane that p lies on: its distance along the axis (metres).
inline Real plane_side(const FractureDisk& disk, const Vec3& p) { return (p - disk.centre).dot(disk.axis); }
// Whether a segment whose ends lie at sides sp and sq (plane_side) crosses the plane, the
// plane itself counting as the side the axis points to (see plane_crossing).
inline bool crosses_plane(Real sp, Real sq) { return (sp < 0) != (sq < 0); }

// Where the segment p -> q crosses the plane of `disk`, or nothing. The plane splits space
// half-open: a point on it counts as the side the axis points to, so a segment that ends on
// the plane crosses it only when it comes from the other side, a segment lying in the plane
// (parallel) never does, nor does a degenerate one (p == q). Each pair is cut at most once by
// a plane through a lattice of particles.
std::optional<Vec3> plane_crossing(const FractureDisk& disk, const Vec3& p, const Vec3& q);

// The opacity (paper eq. 2) that `disk` gives the pair whose current segment is p -> q: 0 when
// the segment misses the disk.
Real disk_opacity(const FractureDisk& disk, const Vec3& p, const Vec3& q);

}  // namespace sph
