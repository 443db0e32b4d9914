// An upper bound on the largest principal stress of a symmetric 3x3 stress: Gershgorin's,
// the largest over the rows of the diagonal entry plus the magnitudes of the other two.
// Cheap, so that the crack criterion solves the eigenproblem only where the bound reaches a
// threshold. On Real or on lanes::Lanes (four slots at once, each lane getting the bits the
// scalar bound gives its slot) and on any matrix with s(r, c).
#pragma once

#include <limits>

#include "elastic/lanes.h"

namespace sph {

template <class T, class M>
T gershgorin_stress_bound(const M& s) {
  T bound(-std::numeric_limits<Real>::infinity());
  for (int r = 0; r < 3; ++r) {
    T row = s(r, r);
    for (int c = 0; c < 3; ++c)
      if (c != r) row = row + lanes::abs(s(r, c));
    bound = lanes::select(bound < row, row, bound);  // std::max(bound, row), NaN rows too
  }
  return bound;
}

}  // namespace sph
