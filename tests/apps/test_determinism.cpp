// Determinism (DESIGN.md, "Conventions"): the same scene gives bitwise-identical frames with
// 1 and 2 threads and from run to run, checked with `sph diff` (tolerance 0: bitwise).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>

#include <nlohmann/json.hpp>

#include "cli_helpers.h"

namespace sph::test {
namespace {

namespace fs = std::filesystem;

// The 2-thread runs use OpenMP's passive wait policy (unless the caller chose one): on a busy
// 2-core machine, threads spinning at a barrier steal the core from the thread they wait for,
// which made a 0.1 s run take 10 s. The policy changes timing only, never results.
const bool kPassiveWait = (::setenv("OMP_WAIT_POLICY", "PASSIVE", /*overwrite=*/0), true);

// Runs SCENE into DIR/NAME with the given thread count and extra arguments.
fs::path run_into(const TempDir& dir, const std::string& name, const std::string& scene, int threads,
                  const std::string& extra) {
  const fs::path out = dir.path / name;
  const auto r = run_sph("run " + source_path(scene) + " --out " + out.string() + " --threads " +
                         std::to_string(threads) + " --quiet " + extra);
  EXPECT_EQ(r.exit_code, 0) << r.out;
  return out;
}

void expect_bitwise_equal(const fs::path& a, const fs::path& b) {
  const auto r = run_sph("diff " + a.string() + " " + b.string());
  EXPECT_EQ(r.exit_code, 0) << "sph diff " << a << " " << b << ":\n" << r.out;
}

TEST(Determinism, DamBreakIsBitwiseEqualWithOneAndTwoThreadsAndFromRunToRun) {
  TempDir dir("determinism_dam");
  const std::string scene = "scenes/fluids/dam_break.json", args = "--steps 100 --every 50";
  const auto one = run_into(dir, "threads1", scene, 1, args);
  const auto two = run_into(dir, "threads2", scene, 2, args);
  const auto again = run_into(dir, "threads2_again", scene, 2, args);
  ASSERT_TRUE(fs::exists(one / "frames/frame_000002.vtp"));
  expect_bitwise_equal(one, two);
  expect_bitwise_equal(two, again);
  // The final-state hash agrees too.
  const auto hash = [](const fs::path& run) {
    const std::string s = read_text(run / "summary.json");
    const auto at = s.find("\"state_hash\"");
    return at == std::string::npos ? std::string() : s.substr(at, 40);
  };
  EXPECT_FALSE(hash(one).empty());
  EXPECT_EQ(hash(one), hash(two));
  EXPECT_EQ(hash(two), hash(again));
}

// Fluid and elastic in one scene: the elastic passes gather over pairs in pair-id order, so
// renumbering and thread count change no bits.
TEST(Determinism, JellyInPoolIsBitwiseEqualWithOneAndTwoThreads) {
  TempDir dir("determinism_jelly");
  const std::string scene = "scenes/elastic/jelly_in_pool.json", args = "--steps 200 --every 100";
  const auto one = run_into(dir, "threads1", scene, 1, args);
  const auto two = run_into(dir, "threads2", scene, 2, args);
  ASSERT_TRUE(fs::exists(one / "frames/frame_000002.vtp"));
  expect_bitwise_equal(one, two);
}

// Tearing: the disks find their pairs on their own (in parallel), and their increments add
// up in disk order, so a tear that breaks pairs and leaves a piece hanging gives the same
// bits (and the same breaks) with 1 and 2 threads.
TEST(Determinism, TearIsBitwiseEqualWithOneAndTwoThreads) {
  TempDir dir("determinism_tear");
  const std::string scene = "scenes/tearing/hanging_thread.json", args = "--steps 300 --every 150";
  const auto one = run_into(dir, "threads1", scene, 1, args);
  const auto two = run_into(dir, "threads2", scene, 2, args);
  ASSERT_TRUE(fs::exists(one / "frames/frame_000002.vtp"));
  expect_bitwise_equal(one, two);
  const std::string breaks_one = read_text(one / "breaks.csv"), breaks_two = read_text(two / "breaks.csv");
  EXPECT_GT(std::count(breaks_one.begin(), breaks_one.end(), '\n'), 10);  // the tear happened
  EXPECT_EQ(breaks_one, breaks_two);
}

// The pressure gradient's renormalisation sums each particle's moment over its own row in
// row order: a fluid column and a jelly in water (elastic particles in pressure, mirror
// walls) give the same bits with 1 and 2 threads.
TEST(Determinism, RenormalisedPressureGradientIsBitwiseEqualWithOneAndTwoThreads) {
  TempDir dir("determinism_correction");
  const std::string column = "scenes/validation/hydrostatic_column.json", jelly = "scenes/elastic/jelly_in_pool.json";
  const std::string args = "--steps 150 --every 75 --set solver.pressure_gradient_correction=true";
  expect_bitwise_equal(run_into(dir, "column1", column, 1, args), run_into(dir, "column2", column, 2, args));
  expect_bitwise_equal(run_into(dir, "jelly1", jelly, 1, args), run_into(dir, "jelly2", jelly, 2, args));
}

// The force sum in floats sums each particle's row in row order, eight lanes in a fixed
// order: the dam break and the jelly in water give the same bits with 1 and 2 threads.
TEST(Determinism, SinglePrecisionForcesAreBitwiseEqualWithOneAndTwoThreads) {
  TempDir dir("determinism_single");
  const std::string dam = "scenes/fluids/dam_break.json", jelly = "scenes/elastic/jelly_in_pool.json";
  const std::string args = "--steps 150 --every 75 --set solver.fluid_precision=single";
  expect_bitwise_equal(run_into(dir, "dam1", dam, 1, args), run_into(dir, "dam2", dam, 2, args));
  expect_bitwise_equal(run_into(dir, "jelly1", jelly, 1, args), run_into(dir, "jelly2", jelly, 2, args));
}

// Emitters draw random directions and start points: with the scene's seed they draw the same
// numbers every run and with any thread count. The drain removes particles (compaction), so
// this also covers reordering after removal.
TEST(Determinism, EmitterSceneGivesEqualFramesFromRunToRunAndAcrossThreads) {
  TempDir dir("determinism_emit");
  const std::string scene = "tests/scenes/emit_drain.json", args = "--steps 360 --every 40";
  const auto a = run_into(dir, "a", scene, 1, args);
  const auto b = run_into(dir, "b", scene, 1, args);
  const auto two = run_into(dir, "two", scene, 2, args);
  ASSERT_TRUE(fs::exists(a / "frames/frame_000009.vtp"));
  expect_bitwise_equal(a, b);
  expect_bitwise_equal(a, two);
  // A different seed gives a different stream (the seed is really used).
  const auto other = run_into(dir, "other_seed", scene, 1, args + " --seed 7");
  EXPECT_EQ(run_sph("diff " + a.string() + " " + other.string()).exit_code, 4);
}

// Spatial sorting (solver.spatial_sort) renumbers particles; results follow them by id. The
// elastic forces sum over pairs in their reference order, so a solid outside SPH pressure
// (the fibrous block, which tears: its disks find pairs through the hash) is bitwise the same
// either way. The SPH neighbour sums run in particle order, so renumbering changes their
// rounding (1e-16 relative); a dam break's splash amplifies it, by about 10x per 100 steps:
// after 100 steps every array is within 1e-6 (pressure, in Pa, the loosest). The lists are
// rebuilt as the particles move, whatever their numbering: as often either way, give or take
// the sorted run's renumbering at its first step (unsorted runs used to rebuild every step).
TEST(Determinism, SpatialSortingChangesNothingButTheFluidsRounding) {
  TempDir dir("determinism_sort");
  const std::string block = "scenes/tearing/fibrous_block.json", dam = "scenes/fluids/dam_break.json";
  const std::string args = "--steps 100 --every 50", off = " --set solver.spatial_sort=false";
  expect_bitwise_equal(run_into(dir, "block_sorted", block, 2, args), run_into(dir, "block_unsorted", block, 2, args + off));
  const auto sorted = run_into(dir, "dam_sorted", dam, 2, args), unsorted = run_into(dir, "dam_unsorted", dam, 2, args + off);
  const auto r = run_sph("diff " + sorted.string() + " " + unsorted.string() + " --tol 1e-6");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  auto rebuilds = [](const fs::path& run) {
    return nlohmann::json::parse(read_text(run / "summary.json")).at("neighbour_rebuilds").get<long>();
  };
  EXPECT_LT(rebuilds(unsorted), 50);  // of 100 steps
  EXPECT_LE(std::abs(rebuilds(unsorted) - rebuilds(sorted)), 2);
}

}  // namespace
}  // namespace sph::test
