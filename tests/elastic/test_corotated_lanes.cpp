// The state update run on four particles at once (corotated::*, T = lanes::Lanes) gives each
// lane the bits the one-particle code (T = Real) gives it, whatever its neighbours in the
// group do: that is what lets ElasticSolid refresh one particle alone (after a tear) with
// the bits a whole step would give it. And the rotation is the polar factor.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cstring>
#include <limits>
#include <random>

#include "elastic/corotated_update.h"
#include "elastic/rotation.h"
#include "elastic/stress_bound.h"

namespace sph::test {
namespace {

using corotated::M3;

M3<Real> from_eigen(const Mat3& m) {
  M3<Real> out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = m(r, c);
  return out;
}

[[maybe_unused]] bool same_bits(Real a, Real b) { return std::memcmp(&a, &b, sizeof a) == 0; }

Mat3 random_rotation(std::mt19937& rng, Real largest_angle) {
  std::uniform_real_distribution<Real> u(-1, 1);
  const Vec3 axis = Vec3(u(rng), u(rng), u(rng)).normalized();
  return Eigen::AngleAxis<Real>(largest_angle * std::abs(u(rng)), axis).toRotationMatrix();
}

// Lane l's moment matrix and warm start: a stretched, rotated neighbourhood near the
// guess, one far from it (the sine and cosine path, several iterations), a zero matrix (R
// stays the guess), and one 180 degrees from the guess (the SVD fallback).
struct Case {
  Mat3 A, guess;
};
std::vector<Case> cases(std::mt19937& rng) {
  std::uniform_real_distribution<Real> u(-1, 1);
  std::vector<Case> out;
  for (int k = 0; k < 8; ++k) {
    Mat3 stretch = Mat3::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) stretch(r, c) += 0.05 * u(rng);
    const Mat3 R = random_rotation(rng, 3.0);
    const Mat3 near = R * random_rotation(rng, 1e-4);  // last step's rotation
    out.push_back({R * (stretch + stretch.transpose()) * 0.5, k % 2 ? near : random_rotation(rng, 3.0)});
  }
  out.push_back({Mat3::Zero(), random_rotation(rng, 1.0)});
  const Mat3 R = random_rotation(rng, 1.0);
  out.push_back({R, R * Eigen::AngleAxis<Real>(M_PI, Vec3(0, 0, 1)).toRotationMatrix()});
  return out;
}

TEST(CorotatedLanes, RotationAgreesBitForBitWithTheScalarCodeAndIsThePolarFactor) {
  std::mt19937 rng(7);
  const std::vector<Case> all = cases(rng);
  for (std::size_t first = 0; first + 4 <= all.size(); ++first) {
#if defined(__AVX2__)
    M3<lanes::Lanes> A, guess_T;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        A(r, c) = lanes::Lanes(_mm256_setr_pd(all[first].A(r, c), all[first + 1].A(r, c), all[first + 2].A(r, c),
                                              all[first + 3].A(r, c)));
        guess_T(r, c) = lanes::Lanes(_mm256_setr_pd(all[first].guess(c, r), all[first + 1].guess(c, r),
                                                    all[first + 2].guess(c, r), all[first + 3].guess(c, r)));
      }
    const auto wide = corotated::newton_rotation(A, guess_T, 20);
#endif
    for (int l = 0; l < 4; ++l) {
      const Case& one = all[first + l];
#if defined(__AVX2__)
      const auto alone = corotated::newton_rotation(from_eigen(one.A), from_eigen(one.guess.transpose()), 20);
      EXPECT_EQ(lanes::lane(wide.svd_needed, l), alone.svd_needed);
      EXPECT_TRUE(same_bits(lanes::lane(wide.iterations, l), alone.iterations));
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) EXPECT_TRUE(same_bits(lanes::lane(wide.RT(r, c), l), alone.RT(r, c)));
#endif
      // The polar factor of A (or the guess for A = 0), whichever path found it.
      const RotationResult rot = extract_rotation(one.A, one.guess);
      if (one.A.isZero()) {
        EXPECT_TRUE(rot.rotation.isApprox(one.guess, 0));
        continue;
      }
      Eigen::JacobiSVD<Mat3> svd(one.A, Eigen::ComputeFullU | Eigen::ComputeFullV);
      const Mat3 polar = svd.matrixU() * svd.matrixV().transpose();
      EXPECT_LT((rot.rotation - polar).norm(), 1e-12) << "case " << first + l;
      EXPECT_LT((rot.rotation.transpose() * rot.rotation - Mat3::Identity()).norm(), 1e-14);
    }
  }
}

TEST(CorotatedLanes, StateAgreesBitForBitWithTheScalarCode) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<Real> u(-1, 1);
  auto random_matrix = [&](Real size) {
    Mat3 m;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) m(r, c) = size * u(rng);
    return m;
  };
  Mat3 RT[4], Cx[4], Cv[4], L[4], B[4];
  corotated::Material<Real> material[4];
  for (int l = 0; l < 4; ++l) {
    RT[l] = random_rotation(rng, 3.0).transpose();
    Cx[l] = -Mat3::Identity() + random_matrix(0.01), Cv[l] = random_matrix(0.1);
    L[l] = Mat3::Identity() + random_matrix(0.05), B[l] = Mat3::Identity() + random_matrix(0.01);
    // Two materials, one undamped (t_d = 0).
    material[l] = l % 2 ? corotated::Material<Real>{5e4, 3e4, 0.0, 1.5e4, 1e-6}
                        : corotated::Material<Real>{1.2e5, 8e4, 2e-3, 4e4, 8e-6};
  }
#if defined(__AVX2__)
  auto wide = [](const Mat3* m) {
    M3<lanes::Lanes> out;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out(r, c) = lanes::Lanes(_mm256_setr_pd(m[0](r, c), m[1](r, c), m[2](r, c), m[3](r, c)));
    return out;
  };
  auto wide_value = [&](Real corotated::Material<Real>::*field) {
    return lanes::Lanes(_mm256_setr_pd(material[0].*field, material[1].*field, material[2].*field, material[3].*field));
  };
  using Mat = corotated::Material<Real>;
  const corotated::Material<lanes::Lanes> wide_material{wide_value(&Mat::lambda), wide_value(&Mat::mu),
                                                        wide_value(&Mat::damping_time), wide_value(&Mat::hourglass_k),
                                                        wide_value(&Mat::volume)};
  corotated::State<lanes::Lanes> four;
  corotated::corotated_state(wide(RT), wide(Cx), wide(Cv), wide(L), wide(B), wide_material, four);
#endif
  for (int l = 0; l < 4; ++l) {
    corotated::State<Real> one;
    corotated::corotated_state(from_eigen(RT[l]), from_eigen(Cx[l]), from_eigen(Cv[l]), from_eigen(L[l]),
                               from_eigen(B[l]), material[l], one);
    // Hooke's law on the strain, and the strain the symmetric part of grad u.
    const Real lambda = material[l].lambda, mu = material[l].mu, td = material[l].damping_time;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(one.strain(r, c), 0.5 * (one.grad_u(r, c) + one.grad_u(c, r)), 1e-15);
        const Real rate = 0.5 * (one.grad_v(r, c) + one.grad_v(c, r));
        const Real trace = one.strain(0, 0) + one.strain(1, 1) + one.strain(2, 2);
        const Real rate_trace = 0.5 * ((one.grad_v(0, 0) + one.grad_v(0, 0)) + (one.grad_v(1, 1) + one.grad_v(1, 1)) +
                                       (one.grad_v(2, 2) + one.grad_v(2, 2)));
        const Real hooke = (r == c ? lambda * trace : 0) + 2 * mu * one.strain(r, c);
        const Real damping = td * ((r == c ? lambda * rate_trace : 0) + 2 * mu * rate);
        EXPECT_NEAR(one.stress(r, c), hooke + damping, 1e-9 * (std::abs(hooke) + std::abs(damping) + 1));
      }
#if defined(__AVX2__)
    auto same = [&](const M3<lanes::Lanes>& a, const M3<Real>& b) {
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          if (!same_bits(lanes::lane(a(r, c), l), b(r, c))) return false;
      return true;
    };
    EXPECT_TRUE(same(four.grad_u, one.grad_u));
    EXPECT_TRUE(same(four.grad_v, one.grad_v));
    EXPECT_TRUE(same(four.strain, one.strain));
    EXPECT_TRUE(same(four.stress, one.stress));
    EXPECT_TRUE(same(four.stress_term, one.stress_term));
    EXPECT_TRUE(same(four.predictor, one.predictor));
    EXPECT_TRUE(same_bits(lanes::lane(four.energy, l), one.energy));
    EXPECT_TRUE(same_bits(lanes::lane(four.damping_power, l), one.damping_power));
    EXPECT_TRUE(same_bits(lanes::lane(four.strain_rate, l), one.strain_rate));
#endif
  }
}

// The stress bound the state update computes on four slots at once (its flags for the crack
// criterion) has the bits of the scalar bound, for infinite and NaN entries too.
TEST(CorotatedLanes, StressBoundAgreesBitForBitWithTheScalarBound) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<Real> u(-1e4, 1e4);
  const Real inf = std::numeric_limits<Real>::infinity(), nan = std::numeric_limits<Real>::quiet_NaN();
  for (int round = 0; round < 64; ++round) {
    Mat3 m[4];
    for (auto& one : m) {
      for (int r = 0; r < 3; ++r)
        for (int c = r; c < 3; ++c) one(r, c) = one(c, r) = u(rng);
    }
    if (round == 1) m[1](0, 1) = m[1](1, 0) = nan;
    if (round == 2) m[2](2, 2) = inf, m[3](0, 0) = -inf;
    if (round == 3) m[0](1, 1) = nan;
    Real scalar[4];
    for (int l = 0; l < 4; ++l) scalar[l] = gershgorin_stress_bound<Real>(m[l]);
    // The bound is an upper bound of the largest eigenvalue (where finite).
    if (round > 3) {
      for (int l = 0; l < 4; ++l)
        EXPECT_GE(scalar[l], Eigen::SelfAdjointEigenSolver<Mat3>(m[l]).eigenvalues()[2] * (1 - 1e-12));
    }
#if defined(__AVX2__)
    M3<lanes::Lanes> four;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        four(r, c) = lanes::Lanes(_mm256_setr_pd(m[0](r, c), m[1](r, c), m[2](r, c), m[3](r, c)));
    const lanes::Lanes bound = gershgorin_stress_bound<lanes::Lanes>(four);
    for (int l = 0; l < 4; ++l)
      EXPECT_TRUE(same_bits(lanes::lane(bound, l), scalar[l])) << "round " << round << " lane " << l;
#endif
  }
}

}  // namespace
}  // namespace sph::test
