// Kinematic handles: particles that follow a prescribed path (the paper's pull handles).
#pragma once

#include <vector>

#include "common/scene.h"

namespace sph {

// Piecewise-linear path through keyframes (time, offset): before the first keyframe the
// first offset holds, after the last the last one holds.
Vec3 path_offset(const std::vector<Keyframe>& path, Real t);
Vec3 path_velocity(const std::vector<Keyframe>& path, Real t);  // scene units per second

}  // namespace sph
