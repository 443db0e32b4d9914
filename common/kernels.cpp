// Smoothing kernels: values, gradients and Laplacians in closed form.
#include "common/kernels.h"

#include <cmath>

namespace sph {

namespace {
constexpr Real kPi = std::numbers::pi_v<Real>;
}

// --- Poly6 (Müller et al. 2003, eq. 20) ---------------------------------------------------

Poly6Kernel::Poly6Kernel(Real h_) : h(h_), h2(h_ * h_), coefficient(315.0 / (64.0 * kPi * std::pow(h_, 9))) {}

Real Poly6Kernel::value_r2(Real r2) const {
  if (r2 >= h2) return 0;
  const Real d = h2 - r2;
  return coefficient * d * d * d;
}

// W = c (h^2 - r^2)^3 depends on x only through r^2, so grad W = c * 3 (h^2 - r^2)^2 * (-2 x).
Vec3 Poly6Kernel::gradient(const Vec3& rij, Real r2) const {
  if (r2 >= h2) return Vec3::Zero();
  const Real d = h2 - r2;
  return (-6.0 * coefficient * d * d) * rij;
}

// Laplacian of c (h^2 - r^2)^3 in 3D: 6 c (h^2 - r^2)(7 r^2 - 3 h^2) (Müller et al. 2003).
Real Poly6Kernel::laplacian_r2(Real r2) const {
  if (r2 >= h2) return 0;
  return 6.0 * coefficient * (h2 - r2) * (7.0 * r2 - 3.0 * h2);
}

// --- Spiky (Müller et al. 2003, eq. 21) ---------------------------------------------------

SpikyKernel::SpikyKernel(Real h_) : h(h_), coefficient(15.0 / (kPi * std::pow(h_, 6))) {}

Real SpikyKernel::value(Real r) const {
  if (r >= h) return 0;
  const Real d = h - r;
  return coefficient * d * d * d;
}

// dW/dr = -3 c (h - r)^2, along the unit vector rij / r.
Vec3 SpikyKernel::gradient(const Vec3& rij, Real r) const {
  if (r >= h || r <= 0) return Vec3::Zero();
  const Real d = h - r;
  return (-3.0 * coefficient * d * d / r) * rij;
}

// --- Viscosity (Müller et al. 2003, eq. 22) -----------------------------------------------

ViscosityKernel::ViscosityKernel(Real h_) : h(h_), coefficient(15.0 / (2.0 * kPi * h_ * h_ * h_)) {}

Real ViscosityKernel::value(Real r) const {
  if (r >= h) return 0;
  const Real h3 = h * h * h;
  return coefficient * (-r * r * r / (2.0 * h3) + r * r / (h * h) + h / (2.0 * r) - 1.0);
}

// dW/dr = c (-3 r^2 / (2 h^3) + 2 r / h^2 - h / (2 r^2)), along rij / r.
Vec3 ViscosityKernel::gradient(const Vec3& rij, Real r) const {
  if (r >= h || r <= 0) return Vec3::Zero();
  const Real h3 = h * h * h;
  const Real dw_dr = coefficient * (-3.0 * r * r / (2.0 * h3) + 2.0 * r / (h * h) - h / (2.0 * r * r));
  return (dw_dr / r) * rij;
}

// W'' + 2 W' / r simplifies to 6 c / h^3 (h - r) = 45 / (pi h^6) (h - r).
Real ViscosityKernel::laplacian(Real r) const {
  if (r >= h) return 0;
  return 6.0 * coefficient / (h * h * h) * (h - r);
}

// --- Cubic spline (Monaghan 1992, support h) ----------------------------------------------

CubicSplineKernel::CubicSplineKernel(Real h_) : h(h_), coefficient(8.0 / (kPi * h_ * h_ * h_)) {}

Real CubicSplineKernel::value(Real r) const {
  const Real q = r / h;
  if (q >= 1) return 0;
  if (q <= 0.5) return coefficient * (1.0 - 6.0 * q * q + 6.0 * q * q * q);
  const Real d = 1.0 - q;
  return 2.0 * coefficient * d * d * d;
}

// dW/dq = c (-12 q + 18 q^2) on the inner piece, -6 c (1 - q)^2 on the outer; dq/dr = 1/h.
Vec3 CubicSplineKernel::gradient(const Vec3& rij, Real r) const {
  const Real q = r / h;
  if (q >= 1 || r <= 0) return Vec3::Zero();
  Real dw_dq;
  if (q <= 0.5) {
    dw_dq = coefficient * (-12.0 * q + 18.0 * q * q);
  } else {
    const Real d = 1.0 - q;
    dw_dq = -6.0 * coefficient * d * d;
  }
  return (dw_dq / (h * r)) * rij;
}

}  // namespace sph
