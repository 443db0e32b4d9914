// SPH smoothing kernels with support radius h (metres): W(r) = 0 for r >= h.
// r is a distance in metres; gradients take the metric difference vector x_i - x_j.
// Everything is inline: the density and force loops call these once per neighbour pair.
// Constant factors are precomputed in the constructors in the same association the formulas
// had (c * d * d / r stays ((c * d) * d) / r), so the values are the same bits as before.
#pragma once

#include <cmath>
#include <numbers>

#include "common/types.h"

namespace sph {

// Müller et al. 2003, eq. 20: W = 315 / (64 pi h^9) (h^2 - r^2)^3. Used for density.
struct Poly6Kernel {
  explicit Poly6Kernel(Real h_)
      : h(h_), h2(h_ * h_), coefficient(315.0 / (64.0 * std::numbers::pi_v<Real> * std::pow(h_, 9))),
        gradient_coefficient(-6.0 * coefficient), laplacian_coefficient(6.0 * coefficient) {}
  Real h, h2, coefficient;
  Real gradient_coefficient;   // -6 c
  Real laplacian_coefficient;  // 6 c

  // Takes r^2: the density loop has it already.
  Real value_r2(Real r2) const {
    if (r2 >= h2) return 0;
    const Real d = h2 - r2;
    return coefficient * d * d * d;
  }
  // W = c (h^2 - r^2)^3 depends on x only through r^2, so grad W = c * 3 (h^2 - r^2)^2 * (-2 x).
  Vec3 gradient(const Vec3& rij, Real r2) const {
    if (r2 >= h2) return Vec3::Zero();
    const Real d = h2 - r2;
    return (gradient_coefficient * d * d) * rij;
  }
  // Laplacian of c (h^2 - r^2)^3 in 3D: 6 c (h^2 - r^2)(7 r^2 - 3 h^2) (Müller et al. 2003).
  Real laplacian_r2(Real r2) const {
    if (r2 >= h2) return 0;
    return laplacian_coefficient * (h2 - r2) * (7.0 * r2 - 3.0 * h2);
  }
};

// Müller et al. 2003, eq. 21: W = 15 / (pi h^6) (h - r)^3. Its gradient drives pressure.
struct SpikyKernel {
  explicit SpikyKernel(Real h_)
      : h(h_), coefficient(15.0 / (std::numbers::pi_v<Real> * std::pow(h_, 6))), gradient_coefficient(-3.0 * coefficient) {}
  Real h, coefficient;
  Real gradient_coefficient;  // -3 c

  Real value(Real r) const {
    if (r >= h) return 0;
    const Real d = h - r;
    return coefficient * d * d * d;
  }
  // dW/dr = -3 c (h - r)^2, along the unit vector rij / r; zero at r = 0 (direction undefined).
  Vec3 gradient(const Vec3& rij, Real r) const {
    if (r >= h || r <= 0) return Vec3::Zero();
    return gradient_factor(r) * rij;
  }
  // The scalar s with grad W = s * rij, for 0 < r < h.
  Real gradient_factor(Real r) const {
    const Real d = h - r;
    return gradient_coefficient * d * d / r;
  }
};

// Müller et al. 2003, eq. 22: W = 15/(2 pi h^3) (-r^3/(2h^3) + r^2/h^2 + h/(2r) - 1);
// its Laplacian 45/(pi h^6) (h - r) drives viscosity.
struct ViscosityKernel {
  explicit ViscosityKernel(Real h_)
      : h(h_), coefficient(15.0 / (2.0 * std::numbers::pi_v<Real> * h_ * h_ * h_)),
        laplacian_coefficient(6.0 * coefficient / (h_ * h_ * h_)) {}
  Real h, coefficient;
  Real laplacian_coefficient;  // 6 c / h^3 = 45 / (pi h^6)

  // Diverges as r -> 0 (as the formula does).
  Real value(Real r) const {
    if (r >= h) return 0;
    const Real h3 = h * h * h;
    return coefficient * (-r * r * r / (2.0 * h3) + r * r / (h * h) + h / (2.0 * r) - 1.0);
  }
  // dW/dr = c (-3 r^2 / (2 h^3) + 2 r / h^2 - h / (2 r^2)), along rij / r.
  Vec3 gradient(const Vec3& rij, Real r) const {
    if (r >= h || r <= 0) return Vec3::Zero();
    const Real h3 = h * h * h;
    const Real dw_dr = coefficient * (-3.0 * r * r / (2.0 * h3) + 2.0 * r / (h * h) - h / (2.0 * r * r));
    return (dw_dr / r) * rij;
  }
  // W'' + 2 W' / r simplifies to 6 c / h^3 (h - r) = 45 / (pi h^6) (h - r).
  Real laplacian(Real r) const {
    if (r >= h) return 0;
    return laplacian_coefficient * (h - r);
  }
};

// Cubic B-spline (Monaghan 1992) written with support h (q = r/h in [0, 1]):
// W = 8/(pi h^3) * (1 - 6q^2 + 6q^3) for q <= 1/2, 16/(pi h^3) (1 - q)^3 for q <= 1.
// For the elastic material.
struct CubicSplineKernel {
  explicit CubicSplineKernel(Real h_) : h(h_), coefficient(8.0 / (std::numbers::pi_v<Real> * h_ * h_ * h_)) {}
  Real h, coefficient;

  Real value(Real r) const {
    const Real q = r / h;
    if (q >= 1) return 0;
    if (q <= 0.5) return coefficient * (1.0 - 6.0 * q * q + 6.0 * q * q * q);
    const Real d = 1.0 - q;
    return 2.0 * coefficient * d * d * d;
  }
  // dW/dq = c (-12 q + 18 q^2) on the inner piece, -6 c (1 - q)^2 on the outer; dq/dr = 1/h.
  Vec3 gradient(const Vec3& rij, Real r) const {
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
};

}  // namespace sph
