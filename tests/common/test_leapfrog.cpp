// Leapfrog (FLUIDS "Verlet variant") with its second-order start.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/leapfrog.h"

namespace sph {
namespace {

TEST(Leapfrog, ParabolaUnderConstantAccelerationIsExact) {
  ParticleSet p;
  const Vec3 x0(1, 2, 3), v0(0.5, -1, 2), a(0.3, 0.0, -9.8);
  p.add(x0, v0, 1, 0);
  const Real dt = 0.01, scale = 0.004;
  for (int n = 1; n <= 200; ++n) {
    p.acceleration[0] = a;
    leapfrog_advance(p, dt, scale);
    const Real t = n * dt;
    const Vec3 expected = x0 + (v0 * t + 0.5 * a * t * t) / scale;  // positions in scene units
    ASSERT_LT((p.position[0] - expected).norm(), 1e-9 * expected.norm()) << "step " << n;
    ASSERT_LT((p.velocity_eval[0] - (v0 + a * t)).norm(), 1e-12 * (1 + t * a.norm()));
  }
}

// Position error at t = 2 of x'' = -w^2 x, x(0) = 1, v(0) = 0.
Real oscillator_error(Real dt, bool second_order_start) {
  ParticleSet p;
  p.add(Vec3(1, 0, 0), Vec3::Zero(), 1, 0);
  if (!second_order_start) p.flags[0] &= ~kNeedsStart;  // FLUIDS start: v(-dt/2) = v(0)
  const Real w = 3.0, t_end = 2.0;
  const int steps = static_cast<int>(std::lround(t_end / dt));
  for (int n = 0; n < steps; ++n) {
    p.acceleration[0] = -w * w * p.position[0];
    leapfrog_advance(p, dt, 1.0);
  }
  return std::abs(p.position[0].x() - std::cos(w * t_end));
}

TEST(Leapfrog, HarmonicOscillatorConvergesAtSecondOrderWithHalfStepStart) {
  const Real e1 = oscillator_error(0.004, true), e2 = oscillator_error(0.002, true), e3 = oscillator_error(0.001, true);
  EXPECT_NEAR(e1 / e2, 4.0, 0.3);
  EXPECT_NEAR(e2 / e3, 4.0, 0.3);
}

TEST(Leapfrog, StartingFromTheFullStepVelocityIsOnlyFirstOrder) {
  // The reason for the half-step start: without it the error only halves with dt.
  const Real e1 = oscillator_error(0.004, false), e2 = oscillator_error(0.002, false);
  EXPECT_NEAR(e1 / e2, 2.0, 0.3);
  EXPECT_GT(e2, 10 * oscillator_error(0.002, true));
}

TEST(Leapfrog, VaryingStepKeepsAParabolaExact) {
  // The kick a (dt_prev + dt) / 2 takes v to the midpoint of each new step exactly.
  ParticleSet p;
  const Vec3 x0(1, 2, 3), v0(0.5, -1, 2), a(0.3, 0.0, -9.8);
  p.add(x0, v0, 1, 0);
  Real t = 0, dt_prev = 0.01;
  for (int n = 0; n < 200; ++n) {
    const Real dt = 0.01 * (1 + 0.6 * std::sin(0.37 * n));
    p.acceleration[0] = a;
    leapfrog_advance(p, dt, 1.0, dt_prev);
    dt_prev = dt, t += dt;
    const Vec3 expected = x0 + v0 * t + 0.5 * a * t * t;
    ASSERT_LT((p.position[0] - expected).norm(), 1e-9 * expected.norm()) << "step " << n;
  }
}

// Oscillator error at t = 2 with steps dt0 (1 + 0.5 sin(5 t)).
Real varying_step_error(Real dt0) {
  ParticleSet p;
  p.add(Vec3(1, 0, 0), Vec3::Zero(), 1, 0);
  const Real w = 3.0, t_end = 2.0;
  Real t = 0, dt_prev = dt0;
  while (t < t_end - 1e-12) {
    const Real dt = std::min(dt0 * (1 + 0.5 * std::sin(5 * t)), t_end - t);
    p.acceleration[0] = -w * w * p.position[0];
    leapfrog_advance(p, dt, 1.0, dt_prev);
    dt_prev = dt, t += dt;
  }
  return std::abs(p.position[0].x() - std::cos(w * t_end));
}

TEST(Leapfrog, VaryingStepStaysSecondOrder) {
  // (The ratio nears 4 from below as dt falls: 3.3 from 4 ms, 3.7 from 2 ms, 3.85 from 1 ms.)
  const Real e1 = varying_step_error(0.002), e2 = varying_step_error(0.001), e3 = varying_step_error(0.0005);
  EXPECT_NEAR(e1 / e2, 4.0, 0.5);
  EXPECT_NEAR(e2 / e3, 4.0, 0.3);
}

// Largest |x| + |v| / w over `steps` steps of x'' = -w^2 x - 2 zeta w v_eval (the damping of
// walls, colliders and elastic materials reads the predicted velocity).
Real damped_amplitude(Real w, Real zeta, Real dt, int steps) {
  ParticleSet p;
  p.add(Vec3(1, 0, 0), Vec3::Zero(), 1, 0);
  Real largest = 0;
  for (int n = 0; n < steps; ++n) {
    p.acceleration[0] = -w * w * p.position[0] - 2 * zeta * w * p.velocity_eval[0];
    leapfrog_advance(p, dt, 1.0);
    largest = std::max(largest, std::abs(p.position[0].x()) + std::abs(p.velocity[0].x()) / w);
    if (!(largest < 1e12)) break;
  }
  return largest;
}

TEST(Leapfrog, DampedOscillatorLimitIsSharp) {
  const Real w = 10;
  for (Real zeta : {0.0, 0.3, 1.0, 3.0}) {
    const Real limit = damped_leapfrog_limit(w, zeta);
    EXPECT_LT(damped_amplitude(w, zeta, 0.97 * limit, 5000), 10) << "zeta " << zeta;
    EXPECT_GT(damped_amplitude(w, zeta, 1.03 * limit, 5000), 1e6) << "zeta " << zeta;
  }
  EXPECT_DOUBLE_EQ(damped_leapfrog_limit(w, 0), 2 / w);
  EXPECT_NEAR(damped_leapfrog_limit(w, 100) * 2 * 100 * w, 1, 1e-4);  // heavy damping: dt < 1 / b
}

TEST(Leapfrog, FixedAndKinematicParticlesDoNotMove) {
  ParticleSet p;
  p.add(Vec3(0, 0, 0), Vec3(1, 0, 0), 1, 0, kFixed);
  p.add(Vec3(1, 0, 0), Vec3(1, 0, 0), 1, 0, kKinematic);
  for (auto& a : p.acceleration) a = Vec3(0, 0, -9.8);
  leapfrog_advance(p, 0.01, 1.0);
  EXPECT_EQ(p.position[0], Vec3(0, 0, 0));
  EXPECT_EQ(p.position[1], Vec3(1, 0, 0));
}

}  // namespace
}  // namespace sph
