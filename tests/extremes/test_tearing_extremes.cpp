// Tearing extremes: rigidity gamma 0 and 1 and fibre penalty beta 0 and 1 on the fibre peel
// (scenes/tearing/fibre_peel_slow.json: a 300-particle sheet notched at the top and opened
// like a wedge, fibres at 45 degrees, tau 800 Pa, its full 3 s), a tiny tau on the
// 24,000-particle stylised tear (it shatters) and a huge one on the peel (nothing tears).
// Each stays bounded: energy under the budget, speeds of the order of the grips' (0.02 and
// 0.3 m/s) and no particle out of the domain.
#include "extremes.h"

namespace sph::test {
namespace {

std::string peel() { return source_path("scenes/tearing/fibre_peel_slow.json"); }
const Vec3 kPeelLo(-1.0, -0.5, -0.5), kPeelHi(2.0, 0.5, 1.5);
constexpr long kPeelSteps = 600;  // 3 s at 5 ms

// The peel's bounds: the flaps move at 0.02 m/s; a tear's recoil moves particles faster, but
// at a fraction of the sheet's P-wave speed (c_p = 3.8 m/s), under 1 m/s.
void expect_peel_bounded(const Outcome& o) {
  expect_bounded(o, kPeelSteps);
  EXPECT_LT(o.largest_speed(), 1.0);
  EXPECT_LE(o.largest_excursion(kPeelLo, kPeelHi), 0.0);
}

// The crack's direction (summary.json: the principal direction of the broken pairs'
// midpoints) makes an angle with `axis` (unit) whose cosine is returned.
double crack_cosine(const Outcome& o, const Vec3& axis) {
  const auto& d = o.summary["crack_direction"]["direction"];
  return std::abs(d[0].get<double>() * axis.x() + d[1].get<double>() * axis.y() + d[2].get<double>() * axis.z());
}

// gamma 1 (paper eq. 2: every disk fully opaque out to its radius) cuts clean through: the
// sheet comes apart in pieces. gamma 0 (opacity falls linearly from the disk's centre) leaves
// pairs partly visible, so a pair needs several disks to break: fewer pairs break, threads
// hold the sheet together.
TEST(Rigidity, ZeroAndOneStayBoundedAndZeroTearsLessThanOne) {
  const Outcome clean = run_case(peel(), "--set materials.sheet.tearing.rigidity=1 --every 20 --threads 1");
  expect_peel_bounded(clean);
  const Outcome feathered = run_case(peel(), "--set materials.sheet.tearing.rigidity=0 --every 20 --threads 1");
  expect_peel_bounded(feathered);
  std::printf("  gamma 1: %g pairs broken, %g pieces; gamma 0: %g pairs broken, %g pieces\n", clean.stat("broken_pairs"),
              clean.stat("pieces"), feathered.stat("broken_pairs"), feathered.stat("pieces"));
  EXPECT_GE(clean.stat("pieces"), 2);
  EXPECT_EQ(feathered.stat("pieces"), 1);
  EXPECT_GT(feathered.stat("broken_pairs"), 0);
  EXPECT_LT(feathered.stat("broken_pairs"), 0.5 * clean.stat("broken_pairs"));
}

// beta 0 (paper eq. 6): the crack follows the fibres, at 45 degrees in the sheet's plane
// (x, z). beta 1: it ignores them and runs across the wedge's pull (along x), down the sheet
// (z) from the notch. Within 25 degrees each.
TEST(FibrePenalty, ZeroAndOneStayBoundedZeroFollowsTheFibresOneRunsAcrossThePull) {
  const Outcome along = run_case(peel(), "--set materials.sheet.fibres.penalty=0 --every 20 --threads 1");
  expect_peel_bounded(along);
  const Outcome across = run_case(peel(), "--set materials.sheet.fibres.penalty=1 --every 20 --threads 1");
  expect_peel_bounded(across);
  const double cos25 = std::cos(25 * M_PI / 180);
  const Vec3 fibre = Vec3(1, 0, 1).normalized();
  std::printf("  beta 0: crack %.1f degrees from the fibre; beta 1: %.1f degrees from z\n",
              std::acos(crack_cosine(along, fibre)) * 180 / M_PI, std::acos(crack_cosine(across, Vec3::UnitZ())) * 180 / M_PI);
  EXPECT_GT(along.stat("broken_pairs"), 0);
  EXPECT_GT(across.stat("broken_pairs"), 0);
  EXPECT_GT(crack_cosine(along, fibre), cos25);
  EXPECT_GT(crack_cosine(across, Vec3::UnitZ()), cos25);
}

// A huge tau: without its notch the peel, which tears at the scene's own tau (checked here
// too), does not tear at all: no disk, no broken pair, one piece.
TEST(TearThreshold, HugeTearsNothing) {
  const Outcome own = run_case(peel(), "--set 'cuts=[]' --every 20 --threads 1");
  expect_peel_bounded(own);
  EXPECT_GT(own.stat("broken_pairs"), 0) << "the pull must tear the sheet at its own tau";
  const Outcome huge = run_case(peel(), "--set 'cuts=[]' --set materials.sheet.tearing.threshold=1e12 --every 20 --threads 1");
  expect_peel_bounded(huge);
  EXPECT_EQ(huge.stat("broken_pairs"), 0);
  EXPECT_EQ(huge.stat("disks"), 0);
  EXPECT_EQ(huge.stat("pieces"), 1);
  EXPECT_EQ(huge.stat("largest_piece"), 300);
}

// A tiny tau (1 mPa) on the 24,000-particle stylised tear: any stress seeds a crack of the
// largest radius (3 supports), so as the grips start to pull, the block between the gripped
// ends (tau 1e9 there) shatters into fragments. 40 steps (0.2 s, the grips still easing in
// below 0.1 m/s).
TEST(TearThreshold, TinyShattersTheStylisedTearIntoFragments) {
  constexpr long steps = 40;
  const Outcome o = run_case(source_path("scenes/tearing/stylised_tear.json"),
                             "--set materials.jelly.tearing.threshold=1e-3 --steps 40 --every 10");
  expect_bounded(o, steps);
  const double total = o.summary["particles"]["total"].get<double>();
  std::printf("  %g pieces, the largest %g of %g particles, %g pairs broken, %g disks\n", o.stat("pieces"),
              o.stat("largest_piece"), total, o.stat("broken_pairs"), o.stat("disks"));
  EXPECT_EQ(total, 24000);
  EXPECT_GT(o.stat("pieces"), 100);
  EXPECT_LT(o.stat("largest_piece"), total / 3);  // a gripped end (tau 1e9) holds 0.35 m of the 2 m block
  EXPECT_LT(o.largest_speed(), 1.0);
  EXPECT_LE(o.largest_excursion(Vec3(-1.5, -0.5, -0.5), Vec3(3.5, 2.0, 1.5)), 0.0);
}

}  // namespace
}  // namespace sph::test
