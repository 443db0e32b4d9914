// Elastic bodies in motion: momentum and energy, hourglass modes, thin and degenerate
// neighbourhoods, a dropped block coming back to its shape.
#include <Eigen/QR>
#include <Eigen/SVD>
#include <random>

#include "elastic_helpers.h"
#include "fluids/statistics.h"

namespace sph::test {
namespace {

// Leapfrog keeps sum m v(t + dt/2) and sum m x(t + dt) x v(t + dt/2) exactly for central
// forces (x_n x v_{n+1/2} = x_{n+1} x v_{n+1/2}): the half-step velocities are the ones to use.
Vec3 linear_momentum(const ParticleSet& p) {
  Vec3 m = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) m += p.mass[i] * p.velocity[i];
  return m;
}
Vec3 angular_momentum(const ParticleSet& p, Real scale) {
  Vec3 l = Vec3::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) l += p.mass[i] * (p.position[i] * scale).cross(p.velocity[i]);
  return l;
}
bool all_finite(const ParticleSet& p) {
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.position[i].allFinite() || !p.velocity_eval[i].allFinite() || !p.acceleration[i].allFinite()) return false;
  return true;
}

TEST(ElasticDynamics, FreeFlightKeepsMomentum) {
  // A spinning, deforming block far from every wall; viscosity and damping off.
  auto j = block_scene(6, 5, 4);
  j["solver"]["dt"] = 2e-4;
  auto system = make_system(j);
  auto& p = system->particles();
  std::mt19937 rng(11);
  std::uniform_real_distribution<Real> u(-1, 1);
  const Vec3 centre(0.03, 0.025, 0.02), spin(3, -2, 5);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.velocity[i] = spin.cross(p.position[i] - centre) + 0.02 * Vec3(u(rng), u(rng), u(rng)) + Vec3(0.1, 0, 0);
    p.velocity_eval[i] = p.velocity[i];
  }
  system->step();  // the half-step start
  const Vec3 P0 = linear_momentum(p), L0 = angular_momentum(p, 1);
  Real mass = 0;
  for (Real m : p.mass) mass += m;
  Real largest_strain = 0;
  const ElasticSolid& solid = elastic_of(*system);
  for (int k = 0; k < 1000; ++k) {
    system->step();
    for (std::size_t s = 0; s < solid.slots(); ++s)
      largest_strain = std::max(largest_strain, solid.strain(static_cast<Index>(s)).norm());
  }
  ASSERT_TRUE(all_finite(p));
  EXPECT_GT(largest_strain, 1e-3);  // it does deform
  const Vec3 P1 = linear_momentum(p), L1 = angular_momentum(p, 1);
  // Linear momentum to round-off (relative to the momentum of 1 m/s).
  EXPECT_LT((P1 - P0).norm(), 1e-12 * mass);
  // Angular momentum: corotated forces are not central, so it is kept to second order.
  std::printf("largest strain %.3g; angular momentum drift over 1000 steps: %.3g relative\n", largest_strain,
              (L1 - L0).norm() / L0.norm());
  EXPECT_LT((L1 - L0).norm(), 1e-4 * L0.norm());
}

// Total energy (kinetic + elastic) of an undamped block ringing in its first stretch mode.
TEST(ElasticDynamics, UndampedVibrationKeepsItsEnergy) {
  auto j = block_scene(8, 4, 4);
  const Real E = 1e5, rho = 1000, length = 0.08;
  j["materials"]["jelly"]["youngs_modulus"] = E;
  // The scene's dt: 0.25 of the explicit limit dx / c_p (c_p = 11.6 m/s).
  j["solver"]["dt"] = 2e-4;
  auto system = make_system(j);
  auto& p = system->particles();
  for (std::size_t i = 0; i < p.size(); ++i) {  // v_x = v0 cos(pi x / L): the free-free first mode
    p.velocity[i] = Vec3(0.05 * std::cos(M_PI * p.position[i].x() / length), 0, 0);
    p.velocity_eval[i] = p.velocity[i];
  }
  const ElasticSolid& solid = elastic_of(*system);
  const Real period = 2 * length / std::sqrt(E / rho);  // the rod's first longitudinal mode
  const long steps = std::lround(10 * period / 2e-4);
  std::vector<Real> energy;
  for (long k = 0; k < steps; ++k) {
    system->step();
    energy.push_back(kinetic_energy(p) + solid.present_elastic_energy(*system));
  }
  const Real e0 = energy[std::min<std::size_t>(5, energy.size() - 1)];
  Real worst = 0;
  for (Real e : energy) worst = std::max(worst, std::abs(e / e0 - 1));
  std::printf("energy over 10 periods (%ld steps): largest deviation %.2f%%\n", steps, 100 * worst);
  EXPECT_LT(worst, 0.05);
}

// Roughness: how far each particle's neighbourhood is from a locally linear (smooth)
// deformation. Per particle, the best linear map F_i (least squares over its reference pairs,
// x_ji ~ F_i X_ji); the RMS over all pairs of |x_ji - F_i X_ji| / |X_ji|. Hourglass modes
// are exactly what this sees: zig-zags that the SPH gradient does not.
Real roughness(System& system, const std::vector<Vec3>& start) {
  const ElasticSolid& solid = elastic_of(system);
  const auto& p = system.particles();
  const auto& pairs = solid.pairs();
  Real sum = 0;
  long count = 0;
  for (std::size_t s = 0; s < solid.slots(); ++s) {
    const Index i = solid.particle(static_cast<Index>(s));
    Mat3 xX = Mat3::Zero(), XX = Mat3::Zero();
    for (auto k = pairs.offset[s]; k < pairs.end[s]; ++k) {
      const Index j = solid.particle(pairs.other_slot[k]);
      const Vec3 X = start[j] - start[i], x = p.position[j] - p.position[i];
      xX += x * X.transpose();
      XX += X * X.transpose();
    }
    const Mat3 F = xX * XX.completeOrthogonalDecomposition().pseudoInverse();
    for (auto k = pairs.offset[s]; k < pairs.end[s]; ++k) {
      const Index j = solid.particle(pairs.other_slot[k]);
      const Vec3 X = start[j] - start[i], x = p.position[j] - p.position[i];
      sum += (x - F * X).squaredNorm() / X.squaredNorm();
      ++count;
    }
  }
  return std::sqrt(sum / count);
}

Real roughness_after_random_kick(Real hourglass, Real support = 2) {
  auto j = block_scene(12, 4, 4);
  j["materials"]["jelly"]["hourglass"] = hourglass;
  j["materials"]["jelly"]["kernel_support"] = support;
  j["materials"]["jelly"]["damping_time"] = 5e-4;
  j["solver"]["dt"] = 1e-4;
  auto system = make_system(j);
  auto& p = system->particles();
  // Start positions by id (the system renumbers particles).
  std::vector<Vec3> by_id(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) by_id[p.id[i]] = p.position[i];
  std::mt19937 rng(5);
  std::uniform_real_distribution<Real> u(-1, 1);
  for (auto& x : p.position) x += 0.001 * Vec3(u(rng), u(rng), u(rng));  // a tenth of the spacing
  auto measure = [&] {
    std::vector<Vec3> start(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) start[i] = by_id[p.id[i]];
    return roughness(*system, start);
  };
  const Real before = measure();
  for (int k = 0; k < 2000; ++k) system->step();
  EXPECT_TRUE(all_finite(p));
  return measure() / before;
}

TEST(ElasticDynamics, HourglassStabilisationSmoothsARandomDisplacement) {
  // With the paper's neighbourhood (support 2 spacings, nearest 20) the zig-zag modes are
  // nearly free; at the default support of 1.5 spacings they are stiffer (docs/validation.md).
  const Real with = roughness_after_random_kick(0.5), without = roughness_after_random_kick(0);
  std::printf("roughness after 0.2 s relative to the start: %.4f with stabilisation, %.4f without\n", with, without);
  EXPECT_LT(with, 0.01);
  EXPECT_GT(without, 0.02);  // the same criterion fails without it
  EXPECT_LT(with, 0.3 * without);
}

TEST(ElasticDynamics, SingleLayerSheetHangsWithoutNaN) {
  // The paper's Figure 5 body: one layer of particles, so every moment matrix and correction
  // matrix is rank-deficient; hung from one edge under gravity.
  auto j = block_scene(12, 1, 10);
  j["solver"]["gravity"] = {0, 0, -9.81};
  j["solver"]["dt"] = 1e-4;
  j["fixed"] = {{{"shape", {{"type", "box"}, {"min", {-0.01, -0.01, 0.09}}, {"max", {0.13, 0.02, 0.11}}}}}};
  j["materials"]["jelly"]["damping_time"] = 1e-3;
  auto system = make_system(j);
  for (int k = 0; k < 2000; ++k) system->step();
  const auto& p = system->particles();
  ASSERT_TRUE(all_finite(p));
  // It hangs: nothing has fallen far (free fall over 0.2 s would be 0.2 m).
  for (const auto& x : p.position) EXPECT_GT(x.z(), -0.05);
}

TEST(ElasticDynamics, CollapsedAndInvertedNeighbourhoodsGiveFiniteForces) {
  auto system = make_system(block_scene(4, 4, 4));
  auto& p = system->particles();
  const std::vector<Vec3> start = p.position;
  // Inverted: mirrored through a plane (det F = -1).
  for (std::size_t i = 0; i < p.size(); ++i) p.position[i] = Vec3(-start[i].x(), start[i].y(), start[i].z());
  elastic_accelerations(*system);
  EXPECT_TRUE(all_finite(p));
  // Collapsed: every particle at one point; then all on one line.
  for (auto& x : p.position) x = Vec3(0.02, 0.02, 0.02);
  elastic_accelerations(*system);
  EXPECT_TRUE(all_finite(p));
  for (std::size_t i = 0; i < p.size(); ++i) p.position[i] = Vec3(start[i].x(), 0, 0);
  elastic_accelerations(*system);
  EXPECT_TRUE(all_finite(p));
}

// Best-fit rigid motion (Kabsch) of `x` onto `X`, then the largest residual.
Real shape_deviation(const std::vector<Vec3>& X, const std::vector<Vec3>& x) {
  Vec3 cX = Vec3::Zero(), cx = Vec3::Zero();
  for (std::size_t i = 0; i < X.size(); ++i) cX += X[i], cx += x[i];
  cX /= X.size(), cx /= x.size();
  Mat3 H = Mat3::Zero();
  for (std::size_t i = 0; i < X.size(); ++i) H += (X[i] - cX) * (x[i] - cx).transpose();
  Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
  const Mat3 R = svd.matrixV() * D * svd.matrixU().transpose();
  Real worst = 0;
  for (std::size_t i = 0; i < X.size(); ++i) worst = std::max(worst, (x[i] - cx - R * (X[i] - cX)).norm());
  return worst;
}

TEST(ElasticDynamics, DroppedJellyBlockReturnsToItsRestShape) {
  // E = 1e5 Pa >= 25 rho g H (= 24.5 kPa for H = 0.1 m): its sag under its own weight is ~1%.
  auto j = block_scene(8, 8, 10);
  j["solver"]["gravity"] = {0, 0, -9.81};
  j["solver"]["dt"] = 2e-4;
  j["domain"] = {{"min", {-0.1, -0.1, 0}}, {"max", {0.18, 0.18, 0.3}}, {"wall_stiffness", 1e6}, {"wall_damping", 500}};
  j["bodies"][0]["shape"]["min"] = {0, 0, 0.05};
  j["bodies"][0]["shape"]["max"] = {0.08, 0.08, 0.15};
  j["materials"]["jelly"]["damping_time"] = 5e-4;
  j["materials"]["jelly"]["in_pressure"] = true;
  auto system = make_system(j);
  auto& p = system->particles();
  std::vector<Vec3> rest(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) rest[p.id[i]] = p.position[i];
  Real lowest = INFINITY;
  for (int k = 0; k < 5000; ++k) {  // 1 s: the fall (0.1 s), the impact, settling
    system->step();
    for (const auto& x : p.position) lowest = std::min(lowest, x.z());
  }
  ASSERT_TRUE(all_finite(p));
  EXPECT_LT(lowest, 0.01);  // it did land
  std::vector<Vec3> now(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) now[p.id[i]] = p.position[i];
  const Real deviation = shape_deviation(rest, now) / 0.1;
  std::printf("dropped block: largest deviation from its rest shape after settling %.2f%% of its height\n",
              100 * deviation);
  EXPECT_LT(deviation, 0.02);
}

}  // namespace
}  // namespace sph::test
