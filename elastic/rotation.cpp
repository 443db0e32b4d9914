#include "elastic/rotation.h"

#include "elastic/padded_matrix.h"

#include <Eigen/SVD>
#include <cmath>

namespace sph {

namespace {
// Converged when the update rotates by less than this (radians). A rotation error d gives
// a strain error of order d^2 (its first-order part is skew), far below round-off here.
constexpr Real kTolerance = 1e-9;
constexpr Real kConvergedStep = 1e-5;  // sqrt of kTolerance, with margin

// Solves H w = g for a symmetric H by its adjugate; false unless H is positive definite
// (Sylvester: all leading minors positive).
bool solve_positive_definite(const Mat3& H, const Vec3& g, Vec3& w) {
  const Real c00 = H(1, 1) * H(2, 2) - H(1, 2) * H(1, 2);
  const Real c01 = H(0, 2) * H(1, 2) - H(0, 1) * H(2, 2);
  const Real c02 = H(0, 1) * H(1, 2) - H(0, 2) * H(1, 1);
  const Real det = H(0, 0) * c00 + H(0, 1) * c01 + H(0, 2) * c02;
  const Real minor2 = H(0, 0) * H(1, 1) - H(0, 1) * H(0, 1);
  if (!(H(0, 0) > 0 && minor2 > 0 && det > 0)) return false;
  const Real c11 = H(0, 0) * H(2, 2) - H(0, 2) * H(0, 2);
  const Real c12 = H(0, 1) * H(0, 2) - H(0, 0) * H(1, 2);
  const Real c22 = minor2;
  w = Vec3(c00 * g[0] + c01 * g[1] + c02 * g[2], c01 * g[0] + c11 * g[1] + c12 * g[2],
           c02 * g[0] + c12 * g[1] + c22 * g[2]) / det;
  return true;
}

Mat3 svd_rotation(const Mat3& A) {
  Eigen::JacobiSVD<Mat3> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat3 U = svd.matrixU(), V = svd.matrixV();
  Mat3 D = Mat3::Identity();
  D(2, 2) = (U * V.transpose()).determinant() < 0 ? -1 : 1;  // singular values are sorted: flip the smallest
  return U * D * V.transpose();
}

// The rotation matrix of the rotation vector w (angle |w|), from its unit quaternion
// (cos(|w|/2), sin(|w|/2) w/|w|); below 1e-3 rad a Taylor series, exact to round-off there,
// saves the sine and cosine.
Mat3 rotation_of(const Vec3& w, Real angle) {
  Real c, s_over_angle;
  if (angle < 1e-3) {
    const Real a2 = angle * angle;
    c = 1 - a2 / 8 + a2 * a2 / 384;
    s_over_angle = 0.5 - a2 / 48;
  } else {
    c = std::cos(0.5 * angle);
    s_over_angle = std::sin(0.5 * angle) / angle;
  }
  const Vec3 v = s_over_angle * w;
  const Real xx = v.x() * v.x(), yy = v.y() * v.y(), zz = v.z() * v.z();
  const Real xy = v.x() * v.y(), xz = v.x() * v.z(), yz = v.y() * v.z();
  const Real xc = v.x() * c, yc = v.y() * c, zc = v.z() * c;
  Mat3 R;
  R << 1 - 2 * (yy + zz), 2 * (xy - zc), 2 * (xz + yc),  //
      2 * (xy + zc), 1 - 2 * (xx + zz), 2 * (yz - xc),   //
      2 * (xz - yc), 2 * (yz + xc), 1 - 2 * (xx + yy);
  return R;
}
}  // namespace

// Maximises f(R) = tr(R^T A) over rotations R = R0 exp([w]x). With M = R0^T A and S its
// symmetric part, f = tr M + w . g - w^T H w / 2 + O(w^3), where g = (M32 - M23, M13 - M31,
// M21 - M12) and H = tr(S) I - S: so each step solves H w = g (Newton, quadratic
// convergence; H is positive definite near the maximum, also for a sheet's rank-2 A). Where H
// is not, the step is g / |tr M|, the update of Muller, Bender, Chentanez, Macklin 2016 ("A
// robust method to extract the rotational part of deformations", eq. 7) in the body frame.
RotationResult extract_rotation(const Mat3& A, const Mat3& guess, int max_iterations) {
  RotationResult out;
  const Real scale = A.norm();
  if (!(scale > 0) || !std::isfinite(scale)) {
    out.rotation = guess;
    return out;
  }
  // The iterate is kept as R^T, padded, so that M = R^T A and the update R^T <- D^T R^T
  // (R <- R D, D the step's rotation) are packed column sums. Each D is a rotation to
  // round-off, so R stays one (its error grows like round-off times the square root of
  // the steps a particle has taken); `guess` is a rotation (the last step's, or I).
  Mat43 RT = padded(guess.transpose());
  bool converged = false;
  for (int it = 0; it < max_iterations; ++it) {
    const Mat3 M = padded_product(RT, A).topRows<3>();
    const Vec3 g(M(2, 1) - M(1, 2), M(0, 2) - M(2, 0), M(1, 0) - M(0, 1));
    const Mat3 S = 0.5 * (M + M.transpose());
    // A line of particles leaves the rotation about itself free: a tiny regularisation.
    const Mat3 H = (S.trace() + 1e-12 * scale) * Mat3::Identity() - S;
    Vec3 w;
    if (!solve_positive_definite(H, g, w)) w = g / (std::abs(M.trace()) + 1e-12 * scale);
    Real angle = w.norm();
    out.iterations = it + 1;
    if (!std::isfinite(angle)) break;
    if (angle > 1) w *= 1 / angle, angle = 1;  // far from the maximum: a bounded step
    RT = padded_product(padded(rotation_of(-w, angle)), RT.topRows<3>());  // D^T = D(-w)
    // Newton's error after a step of size d is of order d^2: below kTolerance.
    if (angle < kConvergedStep) {
      converged = true;
      break;
    }
  }
  out.rotation = RT.topRows<3>().transpose();
  if (!converged || (out.rotation.transpose() * A).trace() < 0) {
    out.rotation = svd_rotation(A);
    out.used_svd = true;
  }
  return out;
}

}  // namespace sph
