#include "fracture/fracture_disk.h"

#include "fracture/opacity.h"

namespace sph {

std::optional<Vec3> plane_crossing(const FractureDisk& disk, const Vec3& p, const Vec3& q) {
  const Real sp = plane_side(disk, p), sq = plane_side(disk, q);
  if (!crosses_plane(sp, sq)) return std::nullopt;  // same (half-open) side
  const Real t = sp / (sp - sq);                   // sp != sq here
  return p + t * (q - p);
}

Real disk_opacity(const FractureDisk& disk, const Vec3& p, const Vec3& q) {
  const auto hit = plane_crossing(disk, p, q);
  if (!hit) return 0;
  return opacity((*hit - disk.centre).norm(), disk.radius, disk.rigidity);
}

}  // namespace sph
