// Fibres steer a slow tear and not a fast one (paper Figure 5; NOTES.md eq. 6'): the notched
// sheet of scenes/tearing/fibre_peel_fine.json, peeled slowly with beta = 0, tears along its
// fibres, and without fibres across the load; the Figure 5 pair (fibre_peel_slow and _fast)
// shows the rate map at work. Direction: Tearing::crack_direction, the principal
// axis of the midpoints of the pairs broken by seeded cracks (the notch left out), measured in
// the sheet's plane (x right, z up) as an angle from x in [0, 180).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "fracture_helpers.h"

namespace sph::test {
namespace {

constexpr Real kPi = 3.14159265358979323846;

struct Peel {
  Real angle = 0;  // degrees from x, in [0, 180)
  long pairs = 0;
};

Peel run_peel(const std::string& file, const nlohmann::json& j) {
  const Scene scene = parse_scene(j, file, default_material_registry());
  auto system = build_system(scene);
  run_steps(*system, static_cast<int>(std::lround(*scene.solver.duration / scene.solver.dt)));
  const Tearing::CrackDirection crack = tearing_of(*system).crack_direction();
  Peel out;
  out.pairs = crack.pairs;
  out.angle = std::fmod(std::atan2(crack.direction.z(), crack.direction.x()) * 180 / kPi + 360, 180);
  return out;
}

nlohmann::json scene_json(const std::string& file) {
  std::ifstream in(file);
  return nlohmann::json::parse(in);
}

// The fine sheet with beta = 0 whatever the rate; fibre_degrees < 0: no fibres.
Peel fine_peel(Real fibre_degrees) {
  const std::string file = source_path("scenes/tearing/fibre_peel_fine.json");
  nlohmann::json j = scene_json(file);
  nlohmann::json& sheet = j["materials"]["sheet"];
  if (fibre_degrees < 0) {
    sheet.erase("fibres");
  } else {
    const Real a = fibre_degrees * kPi / 180;
    sheet["fibres"]["direction"] = {std::cos(a), 0, std::sin(a)};
    sheet["fibres"]["penalty"] = 0;
    sheet["fibres"]["reference_rate"] = 0;
  }
  return run_peel(file, j);
}

// One of the Figure 5 scenes as it is, or without its fibres.
Peel figure5(const std::string& name, bool fibres) {
  const std::string file = source_path("scenes/tearing/" + name + ".json");
  nlohmann::json j = scene_json(file);
  if (!fibres) j["materials"]["sheet"].erase("fibres");
  return run_peel(file, j);
}

Real line_angle_between(Real a, Real b) {  // degrees, for undirected lines
  const Real d = std::fmod(std::abs(a - b), 180);
  return std::min(d, 180 - d);
}

TEST(FibrePeel, WithoutFibresTheTearRunsAcrossTheLoad) {
  const Peel p = fine_peel(-1);
  std::printf("no fibres: crack at %.1f degrees from x (%ld pairs)\n", p.angle, p.pairs);
  ASSERT_GT(p.pairs, 40);  // it tore well past the notch
  EXPECT_LT(line_angle_between(p.angle, 90), 15);  // the load is along x
}

TEST(FibrePeel, ASlowTearFollowsTheFibres) {
  // 45 degrees, and 150 (60 degrees from the fibre-free direction, leaning the other way).
  for (const Real fibre : {45.0, 150.0}) {
    const Peel p = fine_peel(fibre);
    std::printf("fibres at %.0f degrees: crack at %.1f degrees (%ld pairs)\n", fibre, p.angle, p.pairs);
    ASSERT_GT(p.pairs, 40);
    EXPECT_LT(line_angle_between(p.angle, fibre), 15) << "fibres at " << fibre;
  }
}

// Paper Figure 5 with its rate map (fibres at 45 degrees; beta rises steeply past 0.25 1/s of
// running-mean strain rate): the slow peel follows the fibres, the fast one (ten times the
// pull speed) tears as the same sheet without fibres does. Without fibres the fast crack
// runs at +14 or -14 degrees from x, a side that round-off picks (changing E by a few parts
// in 1e9 flips it; docs/tearing.md), and +14 is only 31 degrees from the fibres: so the
// fast crack is asked to lie nearer its fibre-free twin than the fibres, not a fixed angle
// away from them.
TEST(FibrePeel, AFastPeelTearsAsIfThereWereNoFibres) {
  const Peel slow = figure5("fibre_peel_slow", true);
  const Peel fast = figure5("fibre_peel_fast", true), fast_plain = figure5("fibre_peel_fast", false);
  std::printf("slow: %.1f degrees (%ld pairs); fast: %.1f (%ld), fast without fibres: %.1f (%ld)\n", slow.angle,
              slow.pairs, fast.angle, fast.pairs, fast_plain.angle, fast_plain.pairs);
  ASSERT_GT(slow.pairs, 40);
  ASSERT_GT(fast.pairs, 40);
  EXPECT_LT(line_angle_between(slow.angle, 45), 15);
  EXPECT_LT(line_angle_between(fast.angle, fast_plain.angle), 15);
  EXPECT_LT(line_angle_between(fast.angle, fast_plain.angle), line_angle_between(fast.angle, 45));  // not the fibres
}

}  // namespace
}  // namespace sph::test
