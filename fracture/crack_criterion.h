// The crack criterion of paper section 3.1.2: where a particle's largest principal stress
// exceeds the threshold tau, a crack opens across that principal direction, moved toward the
// more stressed side of the particle (paper eqs. 3-4).
#pragma once

#include <vector>

#include "common/types.h"
#include "fracture/tearing_material.h"

namespace sph {

// Largest eigenvalue of the symmetric `stress` and, if asked, its unit eigenvector.
Real largest_principal_stress(const Mat3& stress, Vec3* direction = nullptr);

// An upper bound on the largest principal stress (Gershgorin: max over rows of the diagonal
// plus the off-diagonal magnitudes). Cheap, so the criterion solves the eigenproblem only
// where the bound reaches tau.
Real principal_stress_bound(const Mat3& stress);

// A neighbour as the Left/Right weighting reads it.
struct StressSample {
  Vec3 position;    // current, metres
  Real mass;        // kg
  Real principal;   // its largest principal stress v_j, Pa
};

// Paper eqs. 3-4 weigh the stress on either side of the plane through x_i with normal
// `axis` ("right": the side the axis points to) by m_j v_j W(|x_j - x_i|, h). We divide each
// side's sum by its weight sum m_j W: the paper's plain sums favour whichever side has more
// neighbours, and next to a crack that is always the side away from it, so cracks would
// step sideways into parallel ones. Returns (V_right - V_left) / (|V_left| + |V_right|) of
// those weighted means, in [-1, 1]; +1 or -1 toward the only side that has neighbours; 0
// when balanced or when there are none.
Real stress_side_bias(const Vec3& xi, const Vec3& axis, Real h, const std::vector<StressSample>& neighbours);

// Crack radius k for a principal stress v above tau, with h the particle's kernel support:
// k = crack_radius h (1 + 2 (v - tau) / tau), at most crack_radius_cap h. The paper's
// k = h + 2 (v - tau) adds a stress to a length; dividing the excess by tau keeps its shape
// (one support at the threshold, growing with the overload) in any units.
Real crack_radius(const TearingParams& params, Real v, Real tau, Real h);

}  // namespace sph
