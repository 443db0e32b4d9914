// The crack criterion (paper section 3.1.2): principal stress and direction against the
// analytic values, the Left/Right location bias (paper eqs. 3-4), the crack radius, and a bar
// that breaks above tau and never below.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>

#include "fracture/crack_criterion.h"
#include "fracture_helpers.h"

namespace sph::test {
namespace {

// Uniaxial stress sigma_xx = E eps in a block deformed by x = Q diag(1 + eps, 1 - nu eps,
// 1 - nu eps) X: every particle (the corrected gradient is exact for linear fields) has the
// largest principal stress E eps along Q e_x.
void check_uniaxial(const Mat3& Q) {
  nlohmann::json j = block_scene(6, 5, 4);
  const Real E = 1e5, nu = 0.3, eps = 1e-3;
  auto system = make_system(j);
  ElasticSolid& e = elastic_of(*system);
  ParticleSet& p = system->particles();
  const Mat3 F = Q * Vec3(1 + eps, 1 - nu * eps, 1 - nu * eps).asDiagonal();
  for (std::size_t i = 0; i < p.size(); ++i) p.position[i] = F * p.position[i];
  e.update_state(*system);
  for (Index s = 0; s < static_cast<Index>(e.slots()); ++s) {
    Vec3 direction;
    const Real v = e.principal_stress(s, &direction);
    EXPECT_NEAR(v, E * eps, 1e-6 * E * eps) << "slot " << s;
    EXPECT_NEAR(std::abs(direction.dot(Q.col(0))), 1, 1e-9) << "slot " << s;
    // The cheap bound never falls below the exact value.
    EXPECT_GE(principal_stress_bound(e.stress(s)), v - 1e-9 * std::abs(v));
  }
}

TEST(CrackCriterion, UniaxialPrincipalStressAndDirection) { check_uniaxial(Mat3::Identity()); }

TEST(CrackCriterion, UniaxialInARotatedBody) {
  check_uniaxial(Eigen::AngleAxisd(0.7, Vec3(1, 2, -0.5).normalized()).toRotationMatrix());
}

TEST(CrackCriterion, PrincipalStressOfAGivenTensor) {
  Mat3 s;
  s << 3, 1, 0, 1, 3, 0, 0, 0, -2;  // eigenvalues 4, 2, -2; the largest along (1, 1, 0)
  Vec3 d;
  EXPECT_NEAR(largest_principal_stress(s, &d), 4, 1e-12);
  EXPECT_NEAR(std::abs(d.dot(Vec3(1, 1, 0).normalized())), 1, 1e-12);
  EXPECT_GE(principal_stress_bound(s), 4);
}

TEST(CrackCriterion, TheLocationBiasMovesTowardTheStressedSide) {
  // Two equal neighbours at the same distance either side of the plane through x_i.
  const Vec3 xi = Vec3::Zero(), axis(0, 0, 1);
  const Real h = 0.015;
  auto sample = [](Real z, Real stress) { return StressSample{Vec3(0.002, 0, z), 1e-3, stress}; };
  EXPECT_NEAR(stress_side_bias(xi, axis, h, {sample(0.01, 100), sample(-0.01, 100)}), 0, 1e-15);
  const Real up = stress_side_bias(xi, axis, h, {sample(0.01, 300), sample(-0.01, 100)});
  EXPECT_NEAR(up, 0.5, 1e-12);  // (300 - 100) / (300 + 100)
  EXPECT_NEAR(stress_side_bias(xi, axis, h, {sample(0.01, 100), sample(-0.01, 300)}), -up, 1e-12);
  // Only one side loaded: all the way.
  EXPECT_NEAR(stress_side_bias(xi, axis, h, {sample(0.01, 100), sample(-0.01, 0)}), 1, 1e-12);
  // Each side's stress is its W-weighted mean, so a nearer neighbour weighs more and the
  // number of neighbours on a side does not count (next to a crack one side has few).
  const Real near_loaded = stress_side_bias(xi, axis, h, {sample(0.004, 300), sample(0.01, 100), sample(-0.01, 200)});
  EXPECT_GT(near_loaded, 0);
  EXPECT_NEAR(stress_side_bias(xi, axis, h, {sample(0.01, 100), sample(0.01, 100), sample(0.01, 100), sample(-0.01, 300)}),
              -up, 1e-12);
  // Neighbours on one side only (the other is a free surface or a crack): toward them.
  EXPECT_EQ(stress_side_bias(xi, axis, h, {sample(-0.01, 50)}), -1);
  EXPECT_EQ(stress_side_bias(xi, axis, h, {}), 0);
}

TEST(CrackCriterion, CrackRadiusGrowsWithTheOverloadUpToTheCap) {
  TearingParams p;
  p.crack_radius = 1, p.crack_radius_cap = 3;
  const Real h = 0.02, tau = 500;
  EXPECT_DOUBLE_EQ(crack_radius(p, tau, tau, h), h);
  EXPECT_DOUBLE_EQ(crack_radius(p, 1.25 * tau, tau, h), 1.5 * h);
  EXPECT_DOUBLE_EQ(crack_radius(p, 10 * tau, tau, h), 3 * h);
  // Dimensionless: the same ratios give the same radius whatever the stress unit.
  EXPECT_DOUBLE_EQ(crack_radius(p, 1.25e3 * tau, 1e3 * tau, h), 1.5 * h);
}

// A bar 0.2 m long held by handles on its end faces, pulled along x to `strain` over `ramp`
// seconds and then held for `hold`.
nlohmann::json pulled_bar(Real strain, Real ramp, Real hold, Real threshold) {
  nlohmann::json j = block_scene(20, 4, 4);
  const Real L = 0.2, pull = strain * L / 2;
  j["materials"]["jelly"]["youngs_modulus"] = 1e4;
  j["materials"]["jelly"]["damping_time"] = 2e-3;
  j["materials"]["jelly"]["tearing"] = {{"threshold", threshold}};
  j["solver"]["dt"] = 2e-4;
  j["solver"].erase("steps");
  j["solver"]["duration"] = ramp + hold;
  auto handle = [&](const char* name, Real x0, Real x1, Real sign) {
    return nlohmann::json{{"name", name},
                          {"shape", {{"type", "box"}, {"min", {x0, -1, -1}}, {"max", {x1, 1, 1}}}},
                          {"path",
                           {{{"time", 0}, {"offset", {0, 0, 0}}},
                            {{"time", ramp}, {"offset", {sign * pull, 0, 0}}}}}};
  };
  j["handles"] = {handle("left", -0.001, 0.011, -1), handle("right", 0.189, 0.201, 1)};
  return j;
}

long run_for(System& system) { return std::lround(*system.scene().solver.duration / system.dt()); }

TEST(CrackCriterion, ABarPulledAboveTauBreaks) {
  // tau = E eps at 1% strain; pulled to 3%.
  auto system = make_system(pulled_bar(0.03, 0.4, 0.1, 100));
  run_steps(*system, static_cast<int>(run_for(*system)));
  EXPECT_GT(tearing_of(*system).disks_inserted(), 0);
  EXPECT_GT(elastic_of(*system).broken_pairs(), 0);
  EXPECT_GE(elastic_of(*system).pieces(), 2);
}

// The state update flags the slots whose Gershgorin bound exceeds their stress limit, in
// the pass that computes the stress: exactly the slots the bound of the stored stress puts
// over the limit.
TEST(CrackCriterion, TheStateUpdateFlagsTheSlotsOverTheirStressLimit) {
  auto system = make_system(block_scene(6, 5, 4));
  ElasticSolid& e = elastic_of(*system);
  ParticleSet& p = system->particles();
  for (std::size_t i = 0; i < p.size(); ++i) {  // a stretch that varies along x
    const Vec3 x = p.position[i];
    p.position[i] = Vec3(x.x() * (1 + 0.01 * std::sin(40 * x.x())), x.y() * 0.998, x.z());
  }
  const Index n = static_cast<Index>(e.slots());
  EXPECT_THROW(e.set_stress_limits(std::vector<Real>(n + 1, 1)), std::invalid_argument);
  EXPECT_FALSE(e.has_stress_limits());
  e.update_state(*system);
  std::vector<Real> limit(n);
  for (Index s = 0; s < n; ++s) {
    const Real bound = principal_stress_bound(e.stress(s));
    limit[s] = s % 3 == 0 ? 0.5 * std::abs(bound) : s % 3 == 1 ? 2 * std::abs(bound) : std::numeric_limits<Real>::infinity();
  }
  e.set_stress_limits(limit);
  ASSERT_TRUE(e.has_stress_limits());
  e.update_state(*system);  // (the slot groups' last lanes hold fewer than four slots too)
  long over = 0;
  for (Index s = 0; s < n; ++s) {
    EXPECT_EQ(e.over_stress_limit(s), principal_stress_bound(e.stress(s)) > limit[s]) << "slot " << s;
    over += e.over_stress_limit(s);
  }
  EXPECT_EQ(e.over_stress_limit_count(), over);
  EXPECT_GT(over, 0);
  EXPECT_LT(over, n);
}

// The criterion reads the state update's flags once the limits are set; a change of a
// strength sends it back to a pass over every slot for that step. Both give the same cracks,
// bit for bit: the second system of each pair runs the full pass at every step (a threshold
// scaled by 1 each step). The pulled bar, and a peel with fibres (where the weaker of the
// strengths along and across them is the limit).
void expect_flags_give_the_cracks_of_a_full_pass(const nlohmann::json& j, const std::string& file, long steps) {
  auto flagged = build_system(parse_scene(j, file, default_material_registry()));
  auto full = build_system(parse_scene(j, file, default_material_registry()));
  const Index some_particle = elastic_of(*full).particle(0);
  for (long s = 0; s < steps; ++s) {
    flagged->step();
    tearing_of(*full).scale_thresholds(some_particle, 1.0);
    full->step();
  }
  EXPECT_TRUE(elastic_of(*flagged).has_stress_limits());
  ASSERT_GT(tearing_of(*flagged).disks_inserted(), 1);
  EXPECT_EQ(tearing_of(*full).disks_inserted(), tearing_of(*flagged).disks_inserted());
  EXPECT_EQ(elastic_of(*full).broken_pairs(), elastic_of(*flagged).broken_pairs());
  for (std::size_t i = 0; i < flagged->particles().size(); ++i)
    ASSERT_EQ(full->particles().position[i], flagged->particles().position[i]) << "particle " << i;
}

TEST(CrackCriterion, TheFlaggedCandidatesGiveTheCracksOfAFullPass) {
  const nlohmann::json bar = pulled_bar(0.03, 0.4, 0.1, 100);
  expect_flags_give_the_cracks_of_a_full_pass(bar, "", std::lround(0.5 / bar["solver"]["dt"].get<Real>()));
  const std::string file = source_path("scenes/tearing/fibre_peel_fast.json");
  std::ifstream in(file);
  expect_flags_give_the_cracks_of_a_full_pass(nlohmann::json::parse(in), file, 400);
}

TEST(CrackCriterion, ABarHeldAtHalfTauNeverLosesAPair) {
  // Ramped to 0.5 % strain (half of tau = E x 1 %) and held for four times as long.
  auto system = make_system(pulled_bar(0.005, 0.4, 1.6, 100));
  Real largest = 0;
  const ElasticSolid& e = elastic_of(*system);
  for (long s = 0; s < run_for(*system); ++s) {
    system->step();
    for (Index k = 0; k < static_cast<Index>(e.slots()); ++k) largest = std::max(largest, e.principal_stress(k));
  }
  EXPECT_EQ(tearing_of(*system).disks_inserted(), 0);
  EXPECT_EQ(e.broken_pairs(), 0);
  EXPECT_EQ(e.pieces(), 1);
  std::printf("bar held at half tau: largest principal stress %.1f Pa (tau 100)\n", largest);
  EXPECT_LT(largest, 100);
}

}  // namespace
}  // namespace sph::test
