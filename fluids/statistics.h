// Whole-system numbers for stats.csv and summary.json. Sums run serially in particle order:
// no thread-count-dependent reductions.
#pragma once

#include "common/particles.h"

namespace sph {

Real kinetic_energy(const ParticleSet& particles);  // J: sum 1/2 m |v|^2 (velocity_eval)
Real max_speed(const ParticleSet& particles);        // m/s

}  // namespace sph
