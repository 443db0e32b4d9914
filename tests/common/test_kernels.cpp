// Smoothing kernels: normalisation, support, gradients and Laplacians against numerics.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <random>

#include "common/kernels.h"

namespace sph {
namespace {

constexpr Real kPi = std::numbers::pi_v<Real>;
constexpr Real kH = 0.37;  // deliberately not 1, so a wrong power of h shows up

using Radial = std::function<Real(Real)>;          // W as a function of r
using Gradient = std::function<Vec3(const Vec3&)>;  // grad W as a function of rij

Radial poly6_radial(const Poly6Kernel& k) { return [k](Real r) { return k.value_r2(r * r); }; }

// Composite Simpson on [0, h] of 4 pi r^2 W(r); n even, so h/2 (the spline's seam) is a node.
Real radial_integral(const Radial& w, Real h, int n = 4000) {
  const Real dr = h / n;
  auto f = [&](Real r) { return r == 0 ? 0.0 : 4.0 * kPi * r * r * w(r); };  // r^2 W -> 0 even for viscosity
  Real sum = f(0) + f(h);
  for (int i = 1; i < n; ++i) sum += (i % 2 ? 4.0 : 2.0) * f(i * dr);
  return sum * dr / 3.0;
}

// Sum of W over a cubic lattice of spacing h/divisions covering the support, times the cell
// volume. `shift` = 0.5 puts the nodes at cell centres, which avoids r = 0 (viscosity
// diverges there).
Real lattice_sum(const Radial& w, Real h, Real shift, int divisions = 20) {
  const Real s = h / divisions;
  const int m = divisions + 1;
  Real sum = 0;
  for (int i = -m; i <= m; ++i)
    for (int j = -m; j <= m; ++j)
      for (int k = -m; k <= m; ++k) sum += w(Vec3(i + shift, j + shift, k + shift).norm() * s);
  return sum * s * s * s;
}

Vec3 random_point(std::mt19937_64& rng, Real r_min, Real r_max) {
  std::normal_distribution<Real> g(0, 1);
  std::uniform_real_distribution<Real> u(r_min, r_max);
  Vec3 dir(g(rng), g(rng), g(rng));
  return dir.normalized() * u(rng);
}

// Central differences of W(|x|) against the analytic gradient at random points.
void expect_gradient_matches(const Radial& w, const Gradient& grad, Real h, Real r_min) {
  std::mt19937_64 rng(7);
  const Real eps = 1e-6 * h;
  for (int trial = 0; trial < 500; ++trial) {
    const Vec3 x = random_point(rng, r_min, 0.999 * h);
    const Vec3 g = grad(x);
    Vec3 fd;
    for (int a = 0; a < 3; ++a) {
      Vec3 e = Vec3::Zero();
      e[a] = eps;
      fd[a] = (w((x + e).norm()) - w((x - e).norm())) / (2 * eps);
    }
    const Real scale = std::max(g.norm(), w(0.5 * h) / h);  // typical gradient magnitude
    EXPECT_LT((g - fd).norm(), 1e-6 * scale) << "at r/h = " << x.norm() / h;
  }
}

TEST(Kernels, ValuesAtTheOriginAndAtTheSplineSeam) {
  const Real h3 = kH * kH * kH;
  EXPECT_NEAR(Poly6Kernel(kH).value_r2(0), 315.0 / (64.0 * kPi * h3), 1e-12 / h3);
  EXPECT_NEAR(SpikyKernel(kH).value(0), 15.0 / (kPi * h3), 1e-12 / h3);
  const CubicSplineKernel cubic(kH);
  EXPECT_NEAR(cubic.value(0), 8.0 / (kPi * h3), 1e-12 / h3);
  // Both pieces give 8/(pi h^3) / 4 at q = 1/2.
  EXPECT_NEAR(cubic.value(0.5 * kH), 2.0 / (kPi * h3), 1e-12 / h3);
  EXPECT_NEAR(cubic.value(std::nextafter(0.5 * kH, 1.0)), 2.0 / (kPi * h3), 1e-10 / h3);
  EXPECT_TRUE(std::isinf(ViscosityKernel(kH).value(0)));
}

TEST(Kernels, IntegrateToOneByRadialQuadrature) {
  EXPECT_NEAR(radial_integral(poly6_radial(Poly6Kernel(kH)), kH), 1.0, 1e-10);
  const SpikyKernel spiky(kH);
  EXPECT_NEAR(radial_integral([&](Real r) { return spiky.value(r); }, kH), 1.0, 1e-10);
  const ViscosityKernel visc(kH);
  EXPECT_NEAR(radial_integral([&](Real r) { return visc.value(r); }, kH), 1.0, 1e-10);
  const CubicSplineKernel cubic(kH);
  EXPECT_NEAR(radial_integral([&](Real r) { return cubic.value(r); }, kH), 1.0, 1e-10);
}

TEST(Kernels, IntegrateToOneByLatticeSum) {
  // Nodes on the origin; measured errors are 5e-8 (poly6), 2.4e-5 (spiky), 4e-8 (cubic).
  EXPECT_NEAR(lattice_sum(poly6_radial(Poly6Kernel(kH)), kH, 0.0), 1.0, 1e-6);
  const SpikyKernel spiky(kH);
  EXPECT_NEAR(lattice_sum([&](Real r) { return spiky.value(r); }, kH, 0.0), 1.0, 1e-4);
  const CubicSplineKernel cubic(kH);
  EXPECT_NEAR(lattice_sum([&](Real r) { return cubic.value(r); }, kH, 0.0), 1.0, 1e-6);
  // The viscosity kernel's h/(2r) singularity makes the midpoint error O(s^2) with a large
  // constant (2.4e-3 at h/20, 6.0e-4 at h/40), so the plain sum gets a looser bound and a
  // Richardson extrapolation of the two, which cancels the s^2 term, gets the tight one.
  const ViscosityKernel visc(kH);
  const Radial w_visc = [&](Real r) { return visc.value(r); };
  const Real coarse = lattice_sum(w_visc, kH, 0.5, 20), fine = lattice_sum(w_visc, kH, 0.5, 40);
  EXPECT_NEAR(coarse, 1.0, 3e-3);
  EXPECT_NEAR(fine, 1.0, 1e-3);
  EXPECT_NEAR((4 * fine - coarse) / 3, 1.0, 1e-5);
}

TEST(Kernels, VanishAtAndBeyondTheSupport) {
  const Poly6Kernel poly6(kH);
  const SpikyKernel spiky(kH);
  const ViscosityKernel visc(kH);
  const CubicSplineKernel cubic(kH);
  for (Real f : {1.0, 1.0 + 1e-12, 1.5, 10.0}) {
    const Real r = f * kH;
    const Vec3 x = Vec3(1, 2, -2) / 3.0 * r;
    EXPECT_EQ(poly6.value_r2(r * r), 0.0);
    EXPECT_EQ(poly6.gradient(x, r * r), Vec3::Zero());
    EXPECT_EQ(poly6.laplacian_r2(r * r), 0.0);
    EXPECT_EQ(spiky.value(r), 0.0);
    EXPECT_EQ(spiky.gradient(x, r), Vec3::Zero());
    EXPECT_EQ(visc.value(r), 0.0);
    EXPECT_EQ(visc.gradient(x, r), Vec3::Zero());
    EXPECT_EQ(visc.laplacian(r), 0.0);
    EXPECT_EQ(cubic.value(r), 0.0);
    EXPECT_EQ(cubic.gradient(x, r), Vec3::Zero());
  }
  // Continuous at the support: just inside, the values are already tiny.
  const Real r = kH * (1 - 1e-6);
  EXPECT_LT(poly6.value_r2(r * r), 1e-15 * poly6.value_r2(0));
  EXPECT_LT(spiky.value(r), 1e-15 * spiky.value(0));
  EXPECT_LT(cubic.value(r), 1e-15 * cubic.value(0));
  EXPECT_LT(visc.value(r), 1e-10 * visc.value(0.5 * kH));
}

TEST(Kernels, GradientsAreZeroAtTheOrigin) {
  EXPECT_EQ(Poly6Kernel(kH).gradient(Vec3::Zero(), 0), Vec3::Zero());
  EXPECT_EQ(SpikyKernel(kH).gradient(Vec3::Zero(), 0), Vec3::Zero());
  EXPECT_EQ(ViscosityKernel(kH).gradient(Vec3::Zero(), 0), Vec3::Zero());
  EXPECT_EQ(CubicSplineKernel(kH).gradient(Vec3::Zero(), 0), Vec3::Zero());
}

TEST(Kernels, GradientsMatchFiniteDifferences) {
  const Poly6Kernel poly6(kH);
  expect_gradient_matches(poly6_radial(poly6), [&](const Vec3& x) { return poly6.gradient(x, x.squaredNorm()); },
                          kH, 0.0);
  const SpikyKernel spiky(kH);
  expect_gradient_matches([&](Real r) { return spiky.value(r); },
                          [&](const Vec3& x) { return spiky.gradient(x, x.norm()); }, kH, 0.01 * kH);
  const ViscosityKernel visc(kH);
  expect_gradient_matches([&](Real r) { return visc.value(r); },
                          [&](const Vec3& x) { return visc.gradient(x, x.norm()); }, kH, 0.05 * kH);
  const CubicSplineKernel cubic(kH);
  expect_gradient_matches([&](Real r) { return cubic.value(r); },
                          [&](const Vec3& x) { return cubic.gradient(x, x.norm()); }, kH, 0.01 * kH);
}

TEST(Kernels, GradientPointsFromJTowardI) {
  // rij = x_i - x_j: a decreasing kernel pushes grad_i W along -rij.
  const Vec3 rij(0.1, 0.05, -0.02);
  const Real r = rij.norm();
  EXPECT_LT(SpikyKernel(kH).gradient(rij, r).dot(rij), 0.0);
  EXPECT_LT(Poly6Kernel(kH).gradient(rij, r * r).dot(rij), 0.0);
  EXPECT_LT(CubicSplineKernel(kH).gradient(rij, r).dot(rij), 0.0);
  EXPECT_LT(ViscosityKernel(kH).gradient(rij, r).dot(rij), 0.0);
}

TEST(Kernels, Poly6LaplacianMatchesFiniteDifferences) {
  const Poly6Kernel poly6(kH);
  std::mt19937_64 rng(11);
  const Real eps = 1e-4 * kH;
  const Real scale = std::abs(poly6.laplacian_r2(0));
  for (int trial = 0; trial < 300; ++trial) {
    const Vec3 x = random_point(rng, 0.0, 0.999 * kH);
    const Real w0 = poly6.value_r2(x.squaredNorm());
    Real fd = 0;
    for (int a = 0; a < 3; ++a) {
      Vec3 e = Vec3::Zero();
      e[a] = eps;
      fd += (poly6.value_r2((x + e).squaredNorm()) - 2 * w0 + poly6.value_r2((x - e).squaredNorm())) / (eps * eps);
    }
    EXPECT_NEAR(poly6.laplacian_r2(x.squaredNorm()), fd, 1e-5 * scale) << "at r/h = " << x.norm() / kH;
  }
  // Closed form at the centre: -945 / (32 pi h^9) * h^2 * 3 h^2.
  EXPECT_NEAR(poly6.laplacian_r2(0), -945.0 / (32.0 * kPi * std::pow(kH, 5)) * 3.0,
              1e-12 * scale);
}

TEST(Kernels, ViscosityLaplacianIsLinearInR) {
  const ViscosityKernel visc(kH);
  const Real eps = 1e-4 * kH;
  for (Real q : {0.1, 0.25, 0.5, 0.75, 0.9, 0.99}) {
    const Real r = q * kH;
    const Real expected = 45.0 / (kPi * std::pow(kH, 6)) * (kH - r);
    EXPECT_NEAR(visc.laplacian(r), expected, 1e-12 * expected);
    // And it is the Laplacian of value(): W'' + 2 W' / r by differences along r.
    const Real w1 = (visc.value(r + eps) - visc.value(r - eps)) / (2 * eps);
    const Real w2 = (visc.value(r + eps) - 2 * visc.value(r) + visc.value(r - eps)) / (eps * eps);
    EXPECT_NEAR(w2 + 2 * w1 / r, expected, 1e-4 * 45.0 / (kPi * std::pow(kH, 5)));
  }
}

}  // namespace
}  // namespace sph
