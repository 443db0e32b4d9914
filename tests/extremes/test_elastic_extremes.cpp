// Elastic extremes on scenes/elastic/jelly_drop.json (an 8 x 8 x 10 cm jelly, dx = 1 cm,
// rho = 1000, nu = 0.3, t_d = 0.5 ms, dropped 5 cm; dt = 0.2 ms): Young's modulus from 1e2 to
// 1e9 Pa and Poisson ratio 0, 0.45, 0.499 at the scene's dt, and dt at 0.5, 1 and 2 times the
// step limit. Which outcome each case must have follows from elastic_dt_limit (extremes.h):
// at or past it, a guard stop; below 0.9 of the measured limit, bounded. With the adaptive
// step every modulus and ratio is bounded, or, where its step would fall below solver.dt_min,
// stops through the guard at the first step.
#include <sstream>

#include "extremes.h"

namespace sph::test {
namespace {

constexpr double kDt = 2e-4, kDx = 0.01, kRho = 1000, kDamping = 5e-4;
constexpr double kTop = 0.15;                 // m, the block's top at the start
const Vec3 kLo(-0.1, -0.1, 0), kHi(0.18, 0.18, 0.3);  // the domain

std::string jelly() { return source_path("scenes/elastic/jelly_drop.json"); }

std::string number(double x) {
  std::ostringstream s;
  s.precision(17);
  s << x;
  return s.str();
}

// The jelly's measured limit as a fraction of the estimate, found by bisection on dt (0.3 s
// runs, docs/stability.md): the body's fastest mode is faster than the chain's 2 c / dx, by
// more as nu nears 1/2, and through zeta the damped limit feels it twice.
double measured_fraction(double nu) {
  if (nu == 0.0) return 0.87;   // 0.32 ms runs, the estimate is 0.366 ms
  if (nu == 0.3) return 0.87;   // 0.28 ms runs, 0.29 ms blows up; the estimate is 0.322 ms
  if (nu == 0.45) return 0.48;  // 0.086 ms runs, 0.0886 ms blows up; the estimate is 0.177 ms
  return NAN;                   // not measured: only cases past the estimate
}

// Runs the jelly drop with `sets` for `steps` steps and checks the outcome that dt / limit
// predicts: at or past the estimate, a guard stop; below 0.9 of the measured limit, bounded.
// A bounded drop only turns potential into kinetic energy and loses some: its energy stays
// under the budget (energy_excess at most 0.01), no particle gets much past the free-fall
// speed from the top, sqrt(2 g z_top) = 1.7 m/s (1.5 times allowed: the impact's ringing
// focuses some energy), and none leaves the domain.
void check_jelly(const std::string& sets, double dt, double nu, double limit, long steps) {
  const double ratio = dt / limit;
  std::printf("  dt %.3g s, estimated limit %.3g s: dt / limit %.3g\n", dt, limit, ratio);
  const bool must_stop = ratio >= 1, must_hold = ratio <= 0.9 * measured_fraction(nu);
  ASSERT_TRUE(must_stop || must_hold) << "a case this near the limit decides nothing";
  const Outcome o = run_case(jelly(), sets + " --steps " + std::to_string(steps) + " --every 50 --threads 1");
  if (must_stop) {
    expect_guard_stop(o, steps);
    return;
  }
  expect_bounded(o, steps);
  EXPECT_LT(o.energy_excess(), 0.01);
  EXPECT_LT(o.largest_speed(), 1.5 * std::sqrt(2 * kG * kTop));
  EXPECT_LE(o.largest_excursion(kLo, kHi), 0.0);
}

class YoungsModulus : public ::testing::TestWithParam<double> {};

// 1000 steps: the fall (0.1 s), the impact and the rebound.
TEST_P(YoungsModulus, AtTheSceneDtTheJellyStaysBoundedBelowTheLimitAndTheGuardStopsItPast) {
  const double E = GetParam();
  check_jelly("--set materials.jelly.youngs_modulus=" + number(E), kDt, 0.3,
              elastic_dt_limit(E, 0.3, kRho, kDx, kDamping, E / kRho), 1000);
}

std::string decade_name(const ::testing::TestParamInfo<double>& info) {
  return "E_1e" + std::to_string(std::lround(std::log10(info.param)));
}

INSTANTIATE_TEST_SUITE_P(Extremes, YoungsModulus, ::testing::Values(1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9),
                         decade_name);

// The adaptive step at the scene's dt: 0.4 of the limit where that is below 0.2 ms. Each case
// runs 0.15 s (the fall and the impact) or, where that would take over 4000 steps, 4000
// steps. Past E = 1e7 the Kelvin-Voigt damping (t_d = 0.5 ms) makes the material so stiff
// in time (limit ~ 1 / (w^2 t_d)) that the step would fall below dt_min (dt / 1000): the guard
// stops the run at step 1 and names the cause.
void check_adaptive_jelly(const std::string& sets, double limit, double courant = 0.4) {
  const double dt = std::min(kDt, courant * limit), dt_min = kDt / 1000;
  const bool whole_fall = 0.15 / dt <= 4000;
  const long steps = whole_fall ? std::lround(std::ceil(0.15 / dt - 1e-9)) : 4000;
  std::printf("  adaptive: %g x limit %.3g s, dt %.3g s, %ld steps\n", courant, courant * limit, dt, steps);
  const Outcome o = run_case(jelly(), sets + " --set 'solver.dt_policy=\"adaptive\"' --set solver.courant=" +
                                          number(courant) + " --every 50 --threads 1 " +
                                          (whole_fall ? std::string("--duration 0.15") : "--steps 4000"));
  if (dt < dt_min) {
    EXPECT_EQ(o.exit_code, 3) << o.log;
    EXPECT_EQ(o.steps(), 1);
    const std::string d = o.summary.value("diagnostic", "");
    EXPECT_EQ(d.rfind("step 1: the adaptive step fell to", 0), 0u) << d;
    EXPECT_NE(d.find("limited by elastic material jelly"), std::string::npos) << d;
    std::printf("  guard stop: %s\n", d.c_str());
    return;
  }
  expect_bounded(o, steps);
  EXPECT_NEAR(o.stat("dt"), dt, 1e-12 * dt);  // the elastic limit (or the scene's dt) sets it
  EXPECT_LT(o.energy_excess(), 0.01);
  EXPECT_LT(o.largest_speed(), 1.5 * std::sqrt(2 * kG * kTop));
  EXPECT_LE(o.largest_excursion(kLo, kHi), 0.0);
}

class YoungsModulusAdaptive : public ::testing::TestWithParam<double> {};

TEST_P(YoungsModulusAdaptive, WithTheAdaptiveStepTheJellyStaysBoundedOrTheGuardNamesTheCollapsedStep) {
  const double E = GetParam();
  check_adaptive_jelly("--set materials.jelly.youngs_modulus=" + number(E),
                       elastic_dt_limit(E, 0.3, kRho, kDx, kDamping, E / kRho));
}

INSTANTIATE_TEST_SUITE_P(Extremes, YoungsModulusAdaptive, ::testing::Values(1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9),
                         decade_name);

class PoissonRatio : public ::testing::TestWithParam<double> {};

// c_p grows without bound as nu -> 0.5 (12.9 sqrt(E / rho) at 0.499): at the scene's dt,
// 0.45 is already past its limit.
TEST_P(PoissonRatio, AtTheSceneDtTheJellyStaysBoundedBelowTheLimitAndTheGuardStopsItPast) {
  const double nu = GetParam();
  check_jelly("--set materials.jelly.poisson_ratio=" + number(nu), kDt, nu,
              elastic_dt_limit(1e5, nu, kRho, kDx, kDamping, 1e5 / kRho), 1000);
}

std::string poisson_name(const ::testing::TestParamInfo<double>& info) {
  return "nu_" + std::to_string(std::lround(info.param * 1000));  // nu_0, nu_450, nu_499
}

INSTANTIATE_TEST_SUITE_P(Extremes, PoissonRatio, ::testing::Values(0.0, 0.45, 0.499), poisson_name);

class PoissonRatioAdaptive : public ::testing::TestWithParam<double> {};

TEST_P(PoissonRatioAdaptive, WithTheAdaptiveStepTheJellyStaysBounded) {
  const double nu = GetParam();
  check_adaptive_jelly("--set materials.jelly.poisson_ratio=" + number(nu),
                       elastic_dt_limit(1e5, nu, kRho, kDx, kDamping, 1e5 / kRho));
}

INSTANTIATE_TEST_SUITE_P(Extremes, PoissonRatioAdaptive, ::testing::Values(0.0, 0.45), poisson_name);

// nu = 0.499 with t_d = 0.5 ms is damped far past critical (zeta = 6.5 at the chain's top
// mode), where the estimate overshoots the body's limit about threefold (measured: undamped
// it runs at 0.7 of the estimate, damped it blows up at 0.35 and holds at 0.3). At the default
// C = 0.4 the guard stops it; C = 0.25 holds (docs/stability.md).
TEST(PoissonRatioAdaptive, PointFourNineNineNeedsASmallerCourantNumberAndTheGuardSaysSo) {
  const double limit = elastic_dt_limit(1e5, 0.499, kRho, kDx, kDamping, 1e5 / kRho);
  const Outcome o = run_case(jelly(), "--set materials.jelly.poisson_ratio=0.499 --set 'solver.dt_policy=\"adaptive\"' "
                                      "--steps 4000 --every 50 --threads 1");
  expect_guard_stop(o, 4000);
  check_adaptive_jelly("--set materials.jelly.poisson_ratio=0.499", limit, 0.25);
}

// Nearly incompressible is not unstable as such: nu = 0.45 at 0.4 of its estimated limit (the
// safety factor docs/scene-format.md advises) stays bounded through the impact (0.2 s).
TEST(PoissonRatio, PointFourFiveAtFourTenthsOfItsLimitStaysBounded) {
  const double limit = elastic_dt_limit(1e5, 0.45, kRho, kDx, kDamping, 1e5 / kRho);
  check_jelly("--set materials.jelly.poisson_ratio=0.45 --set solver.dt=" + number(0.4 * limit), 0.4 * limit, 0.45,
              limit, static_cast<long>(0.2 / (0.4 * limit)));
}

class StepSize : public ::testing::TestWithParam<double> {};

// The jelly's own material (E = 1e5, nu = 0.3): estimated limit 0.32 ms (the scene's 0.2 ms
// is 0.62 of it; measured, the run first blows up between 0.28 and 0.29 ms). 0.3 s: the
// fall, the impact and 0.2 s of ringing.
TEST_P(StepSize, HalfTheLimitStaysBoundedAndOnceOrTwiceItStopsThroughTheGuard) {
  const double limit = elastic_dt_limit(1e5, 0.3, kRho, kDx, kDamping, 1e5 / kRho);
  const double dt = GetParam() * limit;
  check_jelly("--set solver.dt=" + number(dt), dt, 0.3, limit, static_cast<long>(std::ceil(0.3 / dt)));
}

std::string factor_name(const ::testing::TestParamInfo<double>& info) {
  return "times_" + std::to_string(std::lround(info.param * 10)) + "_tenths";
}

INSTANTIATE_TEST_SUITE_P(Extremes, StepSize, ::testing::Values(0.5, 1.0, 2.0), factor_name);

}  // namespace
}  // namespace sph::test
