#include "study/beam_theory.h"

#include <Eigen/Dense>
#include <cmath>
#include <numbers>

namespace sph::study {

ModeFit fit_first_mode(const std::vector<Real>& t, const std::vector<Real>& w, Real f_lo, Real f_hi) {
  ModeFit best;
  Real best_residual = INFINITY;
  Eigen::MatrixXd M(t.size(), 3);
  Eigen::VectorXd y(t.size());
  for (std::size_t n = 0; n < t.size(); ++n) y(n) = w[n];
  for (int k = 0; k <= 2000; ++k) {
    const Real f = f_lo + (f_hi - f_lo) * k / 2000.0, omega = 2 * std::numbers::pi * f;
    for (std::size_t n = 0; n < t.size(); ++n) M(n, 0) = 1, M(n, 1) = std::cos(omega * t[n]), M(n, 2) = std::sin(omega * t[n]);
    const Eigen::Vector3d c = (M.transpose() * M).ldlt().solve(M.transpose() * y);
    const Real residual = (M * c - y).squaredNorm();
    if (residual < best_residual) best_residual = residual, best = {c(0), f};
  }
  return best;
}

Real euler_bernoulli_deflection(Real E, Real rho, Real g, Real t, Real L, Real x) {
  const Real I = std::pow(t, 4) / 12, q = rho * g * t * t;
  return q * x * x * (6 * L * L - 4 * L * x + x * x) / (24 * E * I);
}

Real euler_bernoulli_first_frequency(Real E, Real rho, Real t, Real L) {
  const Real I = std::pow(t, 4) / 12;
  return 1.875 * 1.875 / (2 * std::numbers::pi * L * L) * std::sqrt(E * I / (rho * t * t));
}

}  // namespace sph::study
