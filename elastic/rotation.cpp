#include "elastic/rotation.h"

#include <Eigen/SVD>

#include "elastic/corotated_update.h"

namespace sph {

Mat3 svd_rotation(const Mat3& A) {
  Eigen::JacobiSVD<Mat3> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat3 U = svd.matrixU(), V = svd.matrixV();
  Mat3 D = Mat3::Identity();
  D(2, 2) = (U * V.transpose()).determinant() < 0 ? -1 : 1;  // singular values are sorted: flip the smallest
  return U * D * V.transpose();
}

RotationResult extract_rotation(const Mat3& A, const Mat3& guess, int max_iterations) {
  corotated::M3<Real> a, guess_T;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a(r, c) = A(r, c), guess_T(r, c) = guess(c, r);
  const corotated::RotationSteps<Real> steps = corotated::newton_rotation(a, guess_T, max_iterations);
  RotationResult out;
  out.iterations = static_cast<int>(steps.iterations);
  out.used_svd = steps.svd_needed;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out.rotation(r, c) = steps.RT(c, r);
  if (out.used_svd) out.rotation = svd_rotation(A);
  return out;
}

}  // namespace sph
