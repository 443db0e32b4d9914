#include "fracture/crack_criterion.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "common/kernels.h"
#include "elastic/stress_bound.h"

namespace sph {

Real largest_principal_stress(const Mat3& stress, Vec3* direction) {
  // The closed form for 3 x 3 (Eigen's computeDirect: the trigonometric solution of the
  // characteristic cubic), several times faster than the iterative solver; the criterion
  // calls it for every particle near its threshold.
  Eigen::SelfAdjointEigenSolver<Mat3> eig;
  eig.computeDirect(stress, direction ? Eigen::ComputeEigenvectors : Eigen::EigenvaluesOnly);
  if (direction) *direction = eig.eigenvectors().col(2);  // eigenvalues ascend
  return eig.eigenvalues()[2];
}

Real principal_stress_bound(const Mat3& s) { return gershgorin_stress_bound<Real>(s); }

Real stress_side_bias(const Vec3& xi, const Vec3& axis, Real h, const std::vector<StressSample>& neighbours) {
  const CubicSplineKernel kernel(h);
  Real left = 0, right = 0, left_weight = 0, right_weight = 0;
  for (const auto& n : neighbours) {
    const Vec3 d = n.position - xi;
    const Real w = n.mass * kernel.value(d.norm());
    if (d.dot(axis) >= 0) right += w * n.principal, right_weight += w;
    else left += w * n.principal, left_weight += w;
  }
  if (!(left_weight > 0) && !(right_weight > 0)) return 0;
  if (!(left_weight > 0)) return 1;
  if (!(right_weight > 0)) return -1;
  left /= left_weight, right /= right_weight;
  const Real scale = std::abs(left) + std::abs(right);
  return scale > 0 ? (right - left) / scale : 0;
}

Real crack_radius(const TearingParams& p, Real v, Real tau, Real h) {
  const Real factor = 1 + 2 * std::max<Real>(0, v - tau) / tau;
  return h * std::min(p.crack_radius * factor, p.crack_radius_cap);
}

}  // namespace sph
