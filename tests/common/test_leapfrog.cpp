// Leapfrog (FLUIDS "Verlet variant") with its second-order start.
#include <gtest/gtest.h>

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
