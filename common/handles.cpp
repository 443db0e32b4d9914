#include "common/handles.h"

namespace sph {

namespace {
// Index k of the segment [k, k+1] holding t, or -1 when t is outside the keyed span.
int segment_of(const std::vector<Keyframe>& path, Real t) {
  if (path.size() < 2 || t < path.front().time || t >= path.back().time) return -1;
  int k = 0;
  while (t >= path[k + 1].time) ++k;
  return k;
}
}  // namespace

Vec3 path_offset(const std::vector<Keyframe>& path, Real t) {
  if (path.empty()) return Vec3::Zero();
  const int k = segment_of(path, t);
  if (k < 0) return t < path.front().time ? path.front().offset : path.back().offset;
  const Real s = (t - path[k].time) / (path[k + 1].time - path[k].time);
  return path[k].offset + s * (path[k + 1].offset - path[k].offset);
}

Vec3 path_velocity(const std::vector<Keyframe>& path, Real t) {
  const int k = segment_of(path, t);
  if (k < 0) return Vec3::Zero();
  return (path[k + 1].offset - path[k].offset) / (path[k + 1].time - path[k].time);
}

}  // namespace sph
