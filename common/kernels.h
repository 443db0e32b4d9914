// SPH smoothing kernels with support radius h (metres): W(r) = 0 for r >= h.
// r is a distance in metres; gradients take the metric difference vector x_i - x_j.
#pragma once

#include <numbers>

#include "common/types.h"

namespace sph {

// Müller et al. 2003, eq. 20: W = 315 / (64 pi h^9) (h^2 - r^2)^3. Used for density.
struct Poly6Kernel {
  explicit Poly6Kernel(Real h);
  Real h, h2, coefficient;
  Real value_r2(Real r2) const;                  // takes r^2: the density loop has it already
  Vec3 gradient(const Vec3& rij, Real r2) const;
  Real laplacian_r2(Real r2) const;
};

// Müller et al. 2003, eq. 21: W = 15 / (pi h^6) (h - r)^3. Its gradient drives pressure.
struct SpikyKernel {
  explicit SpikyKernel(Real h);
  Real h, coefficient;
  Real value(Real r) const;
  Vec3 gradient(const Vec3& rij, Real r) const;  // zero at r = 0 (direction undefined)
};

// Müller et al. 2003, eq. 22: W = 15/(2 pi h^3) (-r^3/(2h^3) + r^2/h^2 + h/(2r) - 1);
// its Laplacian 45/(pi h^6) (h - r) drives viscosity.
struct ViscosityKernel {
  explicit ViscosityKernel(Real h);
  Real h, coefficient;
  Real value(Real r) const;                      // diverges as r -> 0 (as the formula does)
  Vec3 gradient(const Vec3& rij, Real r) const;
  Real laplacian(Real r) const;
};

// Cubic B-spline (Monaghan 1992) written with support h (q = r/h in [0, 1]):
// W = 8/(pi h^3) * (1 - 6q^2 + 6q^3) for q <= 1/2, 16/(pi h^3) (1 - q)^3 for q <= 1.
// For the elastic material.
struct CubicSplineKernel {
  explicit CubicSplineKernel(Real h);
  Real h, coefficient;
  Real value(Real r) const;
  Vec3 gradient(const Vec3& rij, Real r) const;
};

}  // namespace sph
