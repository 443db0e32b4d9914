// Becker 2009 corotated SPH: rigid motion gives no force, forces cancel in sum (momentum),
// a uniform deformation gives Hooke's stress.
#include <Eigen/Geometry>
#include <map>
#include <random>
#include <set>

#include "elastic_helpers.h"

namespace sph::test {
namespace {

// Applies x = Q X + c to every particle (X its start position).
void move_rigidly(System& system, const std::vector<Vec3>& start, const Mat3& Q, const Vec3& c) {
  auto& p = system.particles();
  for (std::size_t i = 0; i < p.size(); ++i) p.position[i] = Q * start[i] + c;
}

// Acceleration scale of a 1% stretch, to measure round-off against.
Real stretch_scale(System& system, const std::vector<Vec3>& start) {
  Mat3 F = Mat3::Identity();
  F(0, 0) = 1.01;
  move_rigidly(system, start, F, Vec3::Zero());
  elastic_accelerations(system);
  return largest_acceleration(system);
}

TEST(ElasticForces, RigidMotionGivesNoForce) {
  auto system = make_system(block_scene(6, 5, 4));
  const std::vector<Vec3> start = system->particles().position;
  const Real scale = stretch_scale(*system, start);
  ASSERT_GT(scale, 0);
  std::mt19937 rng(7);
  std::normal_distribution<Real> normal;
  const Vec3 random_axis = Vec3(normal(rng), normal(rng), normal(rng)).normalized();
  const std::vector<std::pair<std::string, Mat3>> rotations = {
      {"identity", Mat3::Identity()},
      {"small", Eigen::AngleAxis<Real>(1e-3, Vec3(0, 0, 1)).toRotationMatrix()},
      {"90 degrees", Eigen::AngleAxis<Real>(M_PI / 2, Vec3(1, 0, 0)).toRotationMatrix()},
      {"180 degrees", Eigen::AngleAxis<Real>(M_PI, Vec3(0, 1, 0)).toRotationMatrix()},
      {"random", Eigen::AngleAxis<Real>(2.1, random_axis).toRotationMatrix()}};
  for (const auto& [name, Q] : rotations) {
    // Fresh warm starts each time: the 180-degree case must be found from the identity.
    auto fresh = make_system(block_scene(6, 5, 4));
    move_rigidly(*fresh, start, Q, Vec3(0.3, -0.2, 0.1));
    elastic_accelerations(*fresh);
    EXPECT_LT(largest_acceleration(*fresh), 1e-9 * scale) << name;
  }
}

TEST(ElasticForces, ForcesSumToZeroUnderAnyDeformation) {
  auto system = make_system(block_scene(7, 5, 4));
  auto& p = system->particles();
  std::mt19937 rng(3);
  std::uniform_real_distribution<Real> u(-0.002, 0.002);
  for (auto& x : p.position) x += Vec3(u(rng), u(rng), u(rng));
  for (auto& v : p.velocity_eval) v = Vec3(u(rng), u(rng), u(rng)) * 100;
  for (Real damping_time : {0.0, 0.01}) {
    auto j = block_scene(7, 5, 4);
    j["materials"]["jelly"]["damping_time"] = damping_time;
    auto damped = make_system(j);
    damped->particles().position = p.position;
    damped->particles().velocity_eval = p.velocity_eval;
    elastic_accelerations(*damped);
    Vec3 total = Vec3::Zero();
    Real magnitude = 0;
    const ParticleSet& q = damped->particles();
    for (std::size_t i = 0; i < q.size(); ++i) {
      total += q.mass[i] * q.acceleration[i];
      magnitude += q.mass[i] * q.acceleration[i].norm();
    }
    ASSERT_GT(magnitude, 0);
    EXPECT_LT(total.norm(), 1e-12 * magnitude) << "damping_time " << damping_time;
  }
}

// Where every particle has the same volume, the force sweep signs that volume by the pair's
// order instead of reading a signed volume per list entry. A second body of another spacing
// (so another volume), far away, sends the same first body through the general sweep: its
// forces must keep their bits.
TEST(ElasticForces, TheSweepForOneVolumeGivesTheGeneralSweepsBits) {
  const auto one = block_scene(6, 5, 4);
  auto two = one;
  two["bodies"].push_back({{"name", "coarse"},
                           {"material", "jelly"},
                           {"spacing", 0.013},
                           {"shape", {{"type", "box"}, {"min", {0.5, 0, 0}}, {"max", {0.578, 0.065, 0.052}}}}});
  auto uniform = make_system(one), mixed = make_system(two);
  const std::size_t n = uniform->particles().size();
  ASSERT_GT(mixed->particles().size(), n);
  std::mt19937 rng(11);
  std::uniform_real_distribution<Real> u(-0.002, 0.002);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 dx(u(rng), u(rng), u(rng)), v(u(rng), u(rng), u(rng));
    uniform->particles().position[i] += dx, mixed->particles().position[i] += dx;
    uniform->particles().velocity_eval[i] = 100 * v, mixed->particles().velocity_eval[i] = 100 * v;
  }
  elastic_accelerations(*uniform);
  elastic_accelerations(*mixed);
  ASSERT_GT(largest_acceleration(*uniform), 0);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c)
      ASSERT_EQ(uniform->particles().acceleration[i][c], mixed->particles().acceleration[i][c]) << "particle " << i;
  // The two sweeps really differ: only the mixed scene holds a signed volume per entry.
  const auto entries = [](System& system) { return elastic_of(system).pairs().pair_ids.size(); };
  const auto entry_bytes = [](System& system) {
    return system.memory_usage().parts().at("elastic.entry_kernel_data");
  };
  EXPECT_EQ(entry_bytes(*uniform), 2 * sizeof(Real) * entries(*uniform));
  EXPECT_EQ(entry_bytes(*mixed), 3 * sizeof(Real) * entries(*mixed));
}

TEST(ElasticForces, SymmetricPairsAreTheUnionOfBothCappedDirections) {
  auto j = block_scene(6, 6, 6);
  j["materials"]["jelly"]["kernel_support"] = 2;  // 26 lattice neighbours within 2 spacings: the cap of 20 bites
  auto system = make_system(j);
  const ElasticSolid& solid = elastic_of(*system);
  const ReferencePairs& pairs = solid.pairs();
  const Real h = 2 * 0.01;
  std::size_t asymmetric = 0;
  for (std::size_t s = 0; s < solid.slots(); ++s) {
    // At least the 20 it chose (a full interior neighbourhood has 26 within h = 2 spacings).
    const std::size_t count = pairs.end[s] - pairs.offset[s];
    EXPECT_GE(count, 6u);
    if (count > 20) ++asymmetric;  // chosen by others beyond its own 20
    for (std::uint32_t k = pairs.offset[s]; k < pairs.end[s]; ++k) {
      const Index pk = pairs.pair_ids[k], t = pairs.other(pk, static_cast<Index>(s));
      EXPECT_EQ(pairs.other_slot[k], t);  // the list's other end is the pair's
      if (k > pairs.offset[s]) {
        EXPECT_LT(pairs.pair_ids[k - 1], pk);  // ascending pair ids
      }
      EXPECT_LT((solid.reference_position(t) - solid.reference_position(static_cast<Index>(s))).norm(), h);
      // The other end reaches the same pair.
      bool found = false;
      for (std::uint32_t q = pairs.offset[t]; q < pairs.end[t]; ++q) found |= pairs.pair_ids[q] == pk;
      EXPECT_TRUE(found);
    }
  }
  // Capping at 20 really is one-sided on a lattice (a shell of 8 at sqrt(3) spacings is cut):
  // some particles end up with more than 20 pairs.
  EXPECT_GT(asymmetric, 0u);
  // No pair is stored twice.
  std::set<std::pair<Index, Index>> unique;
  for (const auto& pr : pairs.pairs) unique.insert({std::min(pr.a, pr.b), std::max(pr.a, pr.b)});
  EXPECT_EQ(unique.size(), pairs.pairs.size());
}

// The system's renumbering of the particles (its spatial sort) must move each particle's
// elastic force with it, bit for bit: whether the solid only remaps its slots to the
// particles (a few pairs torn) or compacts its pair arrays (more than a sixteenth torn).
// Two copies of one deformed, partly torn block, one renumbered, each evaluated once (from
// the same warm start of its rotations).
TEST(ElasticForces, RenumberingTheParticlesMovesEachForceWithItsParticle) {
  for (const int torn_every : {40, 8}) {  // 1 in 40 pairs torn: remapped; 1 in 8: compacted
    auto deformed_and_torn = [&] {
      auto system = make_system(block_scene(7, 5, 4));
      ParticleSet& p = system->particles();
      std::mt19937 rng(5);
      std::uniform_real_distribution<Real> u(-0.002, 0.002);
      for (auto& x : p.position) x += Vec3(u(rng), u(rng), u(rng));
      for (auto& v : p.velocity_eval) v = Vec3(u(rng), u(rng), u(rng)) * 100;
      ElasticSolid& solid = elastic_of(*system);
      std::vector<Index> drop;
      for (Index k = 0; k < static_cast<Index>(solid.pairs().pairs.size()); k += torn_every) drop.push_back(k);
      solid.change_visibility({}, drop);
      return system;
    };
    auto reference = deformed_and_torn(), renumbered = deformed_and_torn();
    ParticleSet& p = renumbered->particles();
    ElasticSolid& solid = elastic_of(*renumbered);
    const Index n = static_cast<Index>(p.size());
    std::vector<Index> new_to_old(n), old_to_new(n);
    for (Index k = 0; k < n; ++k) new_to_old[k] = (11 * k + 3) % n;  // 11 and 140 are coprime
    for (Index k = 0; k < n; ++k) old_to_new[new_to_old[k]] = k;
    p.permute(new_to_old);
    solid.on_particles_changed(old_to_new, p.size());
    const bool compacted = solid.live_pairs() == static_cast<long>(solid.pairs().pairs.size());
    EXPECT_EQ(compacted, torn_every == 8) << "1 in " << torn_every << " torn";

    elastic_accelerations(*reference);
    elastic_accelerations(*renumbered);
    const ParticleSet& q = reference->particles();
    std::map<ParticleId, Vec3> expected;
    for (std::size_t i = 0; i < q.size(); ++i) expected[q.id[i]] = q.acceleration[i];
    ASSERT_GT(largest_acceleration(*reference), 0);
    for (std::size_t i = 0; i < p.size(); ++i)
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(p.acceleration[i][c], expected.at(p.id[i])[c]) << "particle " << p.id[i] << ", 1 in " << torn_every;
  }
}

TEST(ElasticForces, UniformDeformationGivesHookesStressInTheInterior) {
  const Real E = 1e5, nu = 0.3;
  const Real lambda = E * nu / ((1 + nu) * (1 - 2 * nu)), mu = E / (2 * (1 + nu));
  Mat3 strain;
  strain << 0.004, 0.001, 0.0005, 0.001, -0.002, 0.0015, 0.0005, 0.0015, 0.003;
  const Mat3 expected = lambda * strain.trace() * Mat3::Identity() + 2 * mu * strain;
  // Corrected (the default): exact for a linear field. Plain (Becker's own): within 5% only
  // with the wider support of 2 spacings, where the kernel sum is close to its continuum value.
  for (bool correction : {true, false}) {
    auto j = block_scene(9, 9, 9);
    j["materials"]["jelly"]["kernel_correction"] = correction;
    if (!correction) j["materials"]["jelly"]["kernel_support"] = 2;
    auto system = make_system(j);
    auto& p = system->particles();
    const Vec3 centre = Vec3::Constant(0.045);
    // A symmetric displacement gradient: x = (I + eps) X, no rotation.
    for (auto& x : p.position) x = centre + (Mat3::Identity() + strain) * (x - centre);
    elastic_accelerations(*system);
    const ElasticSolid& solid = elastic_of(*system);
    Real worst = 0, worst_strain = 0, worst_hooke = 0;
    int interior = 0;
    for (std::size_t s = 0; s < solid.slots(); ++s) {
      const Index slot = static_cast<Index>(s);
      // strain() is evaluated afresh: it must be the strain this step's stress came from (at
      // rest no damping stress adds), at every particle, faces included.
      const Mat3 eps = solid.strain(slot);
      const Mat3 hooke = lambda * eps.trace() * Mat3::Identity() + 2 * mu * eps;
      worst_hooke = std::max(worst_hooke, (solid.stress(slot) - hooke).norm() / expected.norm());
      const Vec3 X = solid.reference_position(slot);
      if ((X - centre).cwiseAbs().maxCoeff() > 0.045 - 2.1 * 0.01) continue;  // a full h from every face
      ++interior;
      worst = std::max(worst, (solid.stress(slot) - expected).norm() / expected.norm());
      worst_strain = std::max(worst_strain, (eps - strain).norm() / strain.norm());
    }
    ASSERT_GT(interior, 0);
    EXPECT_LT(worst_hooke, 1e-12) << "kernel_correction " << correction;
    EXPECT_LT(worst_strain, correction ? 1e-3 : 0.05) << "kernel_correction " << correction;
    // The corrected gradient reproduces a linear field exactly; the plain one within 1% only
    // where the kernel is complete and the neighbourhood isotropic enough.
    EXPECT_LT(worst, correction ? 1e-3 : 0.05) << "kernel_correction " << correction;
    std::printf("kernel_correction %d: worst relative interior stress error %.3g over %d particles\n",
                correction, worst, interior);
  }
}

}  // namespace
}  // namespace sph::test
