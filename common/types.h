// Basic numeric types shared by every layer.
#pragma once

#include <Eigen/Dense>  // Core plus Geometry (cross products) and decompositions
#include <cstdint>
#include <stdexcept>
#include <string>

namespace sph {

using Real = double;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Index = std::int32_t;        // position of a particle in the current arrays
using ParticleId = std::int64_t;   // persistent id: survives removal and reordering

// Bad input (scene, particle file, command line): exit code 2. `where` is the file and,
// when known, the JSON path ("bodies.0.spacing") or line number.
struct InputError : std::runtime_error {
  InputError(const std::string& where, const std::string& what)
      : std::runtime_error(where.empty() ? what : where + ": " + what) {}
};

}  // namespace sph
