#include "fluids/statistics.h"

#include <algorithm>

namespace sph {

Real kinetic_energy(const ParticleSet& p) {
  Real e = 0;
  for (std::size_t i = 0; i < p.size(); ++i) e += 0.5 * p.mass[i] * p.velocity_eval[i].squaredNorm();
  return e;
}

Real max_speed(const ParticleSet& p) {
  Real s2 = 0;
  for (const auto& v : p.velocity_eval) s2 = std::max(s2, v.squaredNorm());
  return std::sqrt(s2);
}

}  // namespace sph
