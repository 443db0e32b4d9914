// The rotational part of a 3x3 matrix (the moment matrix of Becker 2009), for the
// corotated strain.
#pragma once

#include "common/types.h"

namespace sph {

struct RotationResult {
  Mat3 rotation;
  int iterations = 0;
  bool used_svd = false;  // the iteration did not converge, or stalled at tr(R^T A) < 0
};

// The rotation R maximising tr(R^T A) (the polar factor of A when det A > 0), by Newton
// steps on the rotation warm-started from `guess`, a rotation (corotated::newton_rotation,
// which ElasticSolid runs on four particles at a time). Near 180 degrees from the answer it
// can stall at a saddle; then, or when it does not converge in `max_iterations`, an SVD
// gives R = U diag(1, 1, det(U V^T)) V^T. For a rank-deficient A (a single-layer sheet, a
// line of particles) R is still a proper rotation; for A = 0 it is `guess`.
RotationResult extract_rotation(const Mat3& A, const Mat3& guess, int max_iterations = 20);

// R = U diag(1, 1, det(U V^T)) V^T from the SVD A = U S V^T: the fallback of the above.
Mat3 svd_rotation(const Mat3& A);

}  // namespace sph
