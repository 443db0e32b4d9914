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

// Paper eqs. 3-4: V_left and V_right are the sums of m_j v_j W(|x_j - x_i|, h) over the
// neighbours on either side of the plane through x_i with normal `axis` ("right": the side
// the axis points to). Returns (V_right - V_left) / (|V_left| + |V_right|), in [-1, 1]: the
// normalised direction, along the axis, toward the more stressed side (0 when balanced).
Real stress_side_bias(const Vec3& xi, const Vec3& axis, Real h, const std::vector<StressSample>& neighbours);

// Crack radius k for a principal stress v above tau, with h the particle's kernel support:
// k = crack_radius h (1 + 2 (v - tau) / tau), at most crack_radius_cap h. The paper's
// k = h + 2 (v - tau) adds a stress to a length; dividing the excess by tau keeps its shape
// (one support at the threshold, growing with the overload) in any units.
Real crack_radius(const TearingParams& params, Real v, Real tau, Real h);

}  // namespace sph
