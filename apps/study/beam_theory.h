// Euler-Bernoulli beam theory for the cantilever under its own weight, and a fit of a tip's
// motion to its first mode: what the cantilever validation and the trade study compare with.
#pragma once

#include <vector>

#include "common/types.h"

namespace sph::study {

// z(t) - z(0) ~ a + b cos(2 pi f t) + c sin(2 pi f t): least squares in (a, b, c) for each f
// of a fine grid on [f_lo, f_hi], keeping the best. Released straight from rest, a linear beam
// swings about its static deflection (-a) at its first bending frequency f (higher modes are
// small).
struct ModeFit {
  Real offset = 0, frequency = 0;
};
ModeFit fit_first_mode(const std::vector<Real>& t, const std::vector<Real>& w, Real f_lo, Real f_hi);

// A cantilever of square section t x t and length L (clamped at x = 0) under its own weight
// q = rho g t^2 (Timoshenko's shear term, about 1% at L/t = 10, left out):
// w(x) = q x^2 (6 L^2 - 4 L x + x^2) / (24 E I), I = t^4 / 12.
Real euler_bernoulli_deflection(Real E, Real rho, Real g, Real t, Real L, Real x);
// Its first bending frequency (Hz): 1.875^2 / (2 pi L^2) sqrt(E I / (rho t^2)).
Real euler_bernoulli_first_frequency(Real E, Real rho, Real t, Real L);

}  // namespace sph::study
