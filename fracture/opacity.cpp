#include "fracture/opacity.h"

namespace sph {

Real opacity(Real rho, Real radius, Real rigidity) {
  if (!(radius > 0) || rho > radius) return 0;
  const Real core = rigidity * radius;
  if (rho <= core) return 1;
  return (radius - rho) / (radius - core);  // rigidity < 1 here, so radius > core
}

}  // namespace sph
