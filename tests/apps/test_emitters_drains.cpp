// Emitters and drains through the command line: particle bookkeeping at every frame, the
// emission rate, and a scene whose only particles come from an emitter.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "cli_helpers.h"

namespace sph::test {
namespace {

namespace fs = std::filesystem;

// tests/scenes/emit_drain.json: a resting block, an emitter (250 particles/s from 0.02 s to
// 0.2 s) spraying onto a drain on the floor; 600 steps of 0.5 ms.
constexpr double kRate = 250, kStart = 0.02, kStop = 0.2;

TEST(EmittersDrains, ParticlesPresentAreInitialPlusEmittedMinusDrainedAtEveryFrame) {
  TempDir dir("emit_drain");
  const auto r = run_sph("run " + source_path("tests/scenes/emit_drain.json") + " --out " + dir.str() +
                         " --every 10 --threads 1 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const Csv stats = read_csv(dir.path / "stats.csv");
  const auto step = stats.column("step"), time = stats.column("time"), dt = stats.column("dt");
  const auto particles = stats.column("particles"), emitted = stats.column("emitted"),
             drained = stats.column("drained");
  ASSERT_EQ(particles.size(), 61u);
  ASSERT_EQ(emitted.size(), particles.size());
  ASSERT_EQ(drained.size(), particles.size());
  const double initial = particles[0];
  EXPECT_EQ(initial, 150);
  EXPECT_EQ(emitted[0], 0);
  EXPECT_EQ(drained[0], 0);
  for (std::size_t k = 0; k < particles.size(); ++k) {
    SCOPED_TRACE("stats.csv row for step " + std::to_string(static_cast<long>(step[k])));
    EXPECT_EQ(particles[k], initial + emitted[k] - drained[k]);
    // Emission accumulates rate * dt per step while the emitter is on: the count may lag the
    // exact rate * (time on) by less than one particle, and by one step's worth where the
    // switching times fall between steps.
    const double on = std::clamp(time[k], kStart, kStop) - kStart;
    EXPECT_NEAR(emitted[k], kRate * on, 1 + kRate * dt[k]);
    if (k > 0) {
      EXPECT_GE(emitted[k], emitted[k - 1]);
      EXPECT_GE(drained[k], drained[k - 1]);
    }
    if (time[k] > kStop + dt[k]) {
      EXPECT_EQ(emitted[k], emitted[k - 1]) << "emitter still on after its stop time";
    }
  }
  EXPECT_GT(emitted.back(), 40);
  EXPECT_GT(drained.back(), 0) << "nothing reached the drain";
  const auto summary = nlohmann::json::parse(read_text(dir.path / "summary.json"));
  EXPECT_EQ(summary["status"], "ok");
  EXPECT_EQ(summary["particles"]["total"].get<double>(), particles.back());
  EXPECT_EQ(summary["emitted"].get<double>(), emitted.back());
  EXPECT_EQ(summary["drained"].get<double>(), drained.back());
}

TEST(EmittersDrains, SceneWithNoBodiesButAnEmitterIsValidAndRuns) {
  const std::string scene = source_path("tests/scenes/emitter_only.json");
  const auto v = run_sph("validate " + scene);
  EXPECT_EQ(v.exit_code, 0) << v.out;
  TempDir dir("emitter_only");
  const auto r = run_sph("run " + scene + " --out " + dir.str() + " --threads 1 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const Csv stats = read_csv(dir.path / "stats.csv");
  const auto particles = stats.column("particles"), emitted = stats.column("emitted");
  ASSERT_EQ(particles.size(), 11u);
  EXPECT_EQ(particles.front(), 0);
  EXPECT_EQ(particles.back(), emitted.back());
  EXPECT_NEAR(emitted.back(), 200 * 0.05, 1.1);  // 200 particles/s for 100 steps of 0.5 ms
  EXPECT_TRUE(fs::exists(dir.path / "frames/frame_000000.vtp"));  // an empty first frame
  EXPECT_TRUE(fs::exists(dir.path / "frames/frame_000010.vtp"));
  const auto summary = nlohmann::json::parse(read_text(dir.path / "summary.json"));
  EXPECT_EQ(summary["status"], "ok");
  EXPECT_EQ(summary["particles"]["total"].get<double>(), particles.back());
}

}  // namespace
}  // namespace sph::test
