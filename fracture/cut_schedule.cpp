#include "fracture/cut_schedule.h"

#include <algorithm>
#include <cmath>

namespace sph {

std::vector<ScheduledDisk> path_disks(const CutPathDesc& path) {
  std::vector<Real> cumulative{0};
  for (std::size_t k = 1; k < path.points.size(); ++k)
    cumulative.push_back(cumulative.back() + (path.points[k] - path.points[k - 1]).norm());
  const Real length = cumulative.back();
  std::vector<Real> stations;
  for (long k = 0; k * path.spacing < length * (1 - 1e-12); ++k) stations.push_back(k * path.spacing);
  stations.push_back(length);
  std::vector<ScheduledDisk> out;
  std::size_t seg = 1;
  for (Real s : stations) {
    while (seg + 1 < path.points.size() && cumulative[seg] < s) ++seg;
    const Vec3 a = path.points[seg - 1], b = path.points[seg];
    const Real span = cumulative[seg] - cumulative[seg - 1];
    const Vec3 tangent = (b - a) / span;
    ScheduledDisk d;
    d.time = path.start + (path.end - path.start) * (length > 0 ? s / length : 1);
    d.disk.centre = a + (s - cumulative[seg - 1]) * tangent;
    d.disk.axis = tangent.cross(path.depth).normalized();  // parse checked they are not parallel
    d.disk.radius = path.radius;
    d.disk.rigidity = path.rigidity;
    d.growth_steps = path.growth_steps;
    d.source = path.name;
    out.push_back(d);
  }
  return out;
}

CutSchedule::CutSchedule(const std::vector<CutDesc>& cuts, const std::vector<CutPathDesc>& paths, Real sim_scale) {
  for (const auto& c : cuts)
    disks_.push_back({c.time, FractureDisk{c.center, c.axis, c.radius, c.rigidity}, c.growth_steps, c.name});
  for (const auto& p : paths)
    for (auto& d : path_disks(p)) disks_.push_back(std::move(d));
  for (auto& d : disks_) {
    d.disk.centre *= sim_scale;
    d.disk.radius *= sim_scale;
  }
  std::stable_sort(disks_.begin(), disks_.end(),
                   [](const ScheduledDisk& a, const ScheduledDisk& b) { return a.time < b.time; });
}

std::vector<ScheduledDisk> CutSchedule::due(Real t0, Real t1) const {
  const auto first = std::lower_bound(disks_.begin(), disks_.end(), t0,
                                      [](const ScheduledDisk& d, Real t) { return d.time < t; });
  std::vector<ScheduledDisk> out;
  for (auto it = first; it != disks_.end() && it->time < t1; ++it) out.push_back(*it);
  return out;
}

}  // namespace sph
