// The opacity map of a fracture disk (paper eq. 2, NOTES.md): how much a disk of radius k and
// rigidity gamma occludes a pair whose segment crosses its plane at distance rho from the
// centre.
#pragma once

#include "common/types.h"

namespace sph {

// alpha(rho) = 1 for rho <= gamma k; a linear ramp (k - rho) / ((1 - gamma) k) down to 0 at
// rho = k; 0 beyond. The paper's falloff is lost in its text ("empirically developed"); the
// linear ramp is the one NOTES.md proposes, continuous at both ends, and keeps the meaning of
// gamma plain: the opaque core's share of the radius.
Real opacity(Real rho, Real radius, Real rigidity);

}  // namespace sph
