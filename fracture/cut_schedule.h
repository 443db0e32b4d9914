// Scheduled cuts and cut paths (a scalpel stroke, a keyframed tear seam) as the fracture
// disks they insert, step by step.
#pragma once

#include <string>
#include <vector>

#include "common/scene.h"
#include "fracture/fracture_disk.h"

namespace sph {

struct ScheduledDisk {
  Real time = 0;          // s: due in the step that starts at or before it and ends after it
  FractureDisk disk;      // metres
  int growth_steps = 6;
  std::string source;     // the cut's or path's name
};

class CutSchedule {
 public:
  CutSchedule() = default;
  // Cuts and paths in scene units; `sim_scale` metres per scene unit.
  CutSchedule(const std::vector<CutDesc>& cuts, const std::vector<CutPathDesc>& paths, Real sim_scale);

  // The disks due in [t0, t1), in time order (the scene's order among equal times).
  std::vector<ScheduledDisk> due(Real t0, Real t1) const;
  const std::vector<ScheduledDisk>& all() const { return disks_; }
  bool empty() const { return disks_.empty(); }

 private:
  std::vector<ScheduledDisk> disks_;  // sorted by time, stably
};

// The disks a path inserts: one at every `spacing` of arc length from its first point, and
// one at its last, each at the time the blade (moving at constant speed from `start` to
// `end`) reaches it, its axis the normalised tangent x depth. Scene units.
std::vector<ScheduledDisk> path_disks(const CutPathDesc& path);

}  // namespace sph
