// Checkpoint and resume: a run killed with SIGKILL and resumed from its last checkpoint ends
// with the same bits as a run never stopped, and nothing it wrote after the checkpoint stays.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_helpers.h"
#include "common/run_diff.h"

namespace fs = std::filesystem;

namespace sph::test {
namespace {

// stats.csv without its timing column (ms_step), which no two runs share.
std::string stats_without_timing(const fs::path& run) {
  std::ifstream in(run / "stats.csv");
  std::string line, out;
  while (std::getline(in, line)) {
    std::stringstream cells(line);
    std::string cell;
    for (int c = 0; std::getline(cells, cell, ','); ++c)
      if (c != 12) out += cell + ',';
    out += '\n';
  }
  return out;
}

std::size_t frame_files(const fs::path& run) {
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(run / "frames")) n += e.path().extension() == ".vtp";
  return n;
}

// `sph ARGS` with SPH_TEST_KILL_AFTER_STEP set: the run kills itself with SIGKILL after that
// step, as a crash or an out-of-memory kill would.
CommandResult run_killed_after(long step, const std::string& args) {
  ::setenv("SPH_TEST_KILL_AFTER_STEP", std::to_string(step).c_str(), 1);
  CommandResult r = run_sph(args);
  ::unsetenv("SPH_TEST_KILL_AFTER_STEP");
  return r;
}

// Runs `scene` for `steps` straight through, and again killed after `kill_at` and resumed
// (on another thread count), both with checkpoints every `every_checkpoint` steps; the two
// must agree bit for bit: frames, stats rows, tears and breaks, the final state's hash.
void expect_resume_equals_uninterrupted(const std::string& scene, long steps, long kill_at, long every_checkpoint,
                                        const std::string& extra = "") {
  SCOPED_TRACE(scene);
  TempDir a("ckpt_a"), b("ckpt_b");
  const std::string common = source_path(scene) + " --steps " + std::to_string(steps) + " --every 20 --checkpoint-every " +
                             std::to_string(every_checkpoint) + " --quiet " + extra;
  ASSERT_EQ(run_sph("run " + common + " --force --out " + a.str()).exit_code, 0);
  const CommandResult killed = run_killed_after(kill_at, "run " + common + " --threads 1 --force --out " + b.str());
  ASSERT_NE(killed.exit_code, 0) << "the run was meant to be killed at step " << kill_at;
  ASSERT_FALSE(fs::exists(b.path / "summary.json"));
  // The killed run got past its last checkpoint: it left frames the resume must remove.
  const long checkpoint_step = kill_at / every_checkpoint * every_checkpoint;
  const std::size_t frames_at_checkpoint = checkpoint_step / 20 + 1;
  ASSERT_GT(frame_files(b.path), frames_at_checkpoint);
  ASSERT_TRUE(fs::exists(b.path / "checkpoint.bin"));
  EXPECT_FALSE(fs::exists(b.path / "checkpoint.bin.tmp"));

  const CommandResult resumed = run_sph("resume " + b.str() + " --threads 2 --quiet");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.out;

  const io::DiffResult diff = io::diff_runs(a.str(), b.str(), 0);
  EXPECT_TRUE(diff.equal) << "frames differ after the resume";
  EXPECT_EQ(stats_without_timing(a.path), stats_without_timing(b.path));
  for (const char* file : {"tears.csv", "breaks.csv"}) {
    if (fs::exists(a.path / file)) {
      EXPECT_EQ(read_text(a.path / file), read_text(b.path / file)) << file;
    }
  }
  const auto summary_a = nlohmann::json::parse(read_text(a.path / "summary.json"));
  const auto summary_b = nlohmann::json::parse(read_text(b.path / "summary.json"));
  EXPECT_EQ(summary_a["state_hash"], summary_b["state_hash"]);
  EXPECT_EQ(summary_a["steps"], summary_b["steps"]);
  EXPECT_EQ(summary_b["resumed_from_step"], checkpoint_step);
  EXPECT_EQ(summary_a["broken_pairs"], summary_b["broken_pairs"]);
}

// Tearing with fibres, cuts and disks still growing at the checkpoint; the pair topology,
// visibility, rotations, strain-rate means and crack-opening flags all travel.
TEST(Checkpoint, KilledTearingRunResumesToTheSameBits) {
  expect_resume_equals_uninterrupted("scenes/tearing/fibrous_block.json", 300, 187, 80);
}

// A fluid with an emitter (accumulators, random state, particles appended) and the particles
// renumbered every few steps (the Verlet candidates' positions travel).
TEST(Checkpoint, KilledEmitterRunResumesToTheSameBits) {
  expect_resume_equals_uninterrupted("scenes/fluids/swirl_stream.json", 300, 161, 70);
}

// Fluid and jelly together: the elastic state beside the fluid's.
TEST(Checkpoint, KilledMixedRunResumesToTheSameBits) {
  expect_resume_equals_uninterrupted("scenes/elastic/jelly_in_pool.json", 200, 147, 60);
}

// The adaptive step (at 10 ms asked, the fluid's sound speed and the flow set each step): the
// steps taken so far and the one before travel, so the resumed steps are the same.
TEST(Checkpoint, KilledAdaptiveStepRunResumesToTheSameBits) {
  expect_resume_equals_uninterrupted("scenes/elastic/jelly_in_pool.json", 200, 147, 60,
                                     "--set 'solver.dt_policy=\"adaptive\"' --set solver.dt=0.01");
}

// An adaptive run of a given duration (its end is a time, not a step count) resumes to its
// end time with the same bits.
TEST(Checkpoint, KilledAdaptiveRunOfADurationResumesToItsEndTime) {
  TempDir a("ckpt_time_a"), b("ckpt_time_b");
  const std::string args = source_path("scenes/elastic/cantilever.json") +
                           " --quiet --every 200 --checkpoint-every 1000 --set solver.dt=0.005 --set solver.duration=0.05"
                           " --set 'solver.dt_policy=\"adaptive\"'";
  ASSERT_EQ(run_sph("run " + args + " --out " + a.str()).exit_code, 0);
  ASSERT_NE(run_killed_after(1500, "run " + args + " --out " + b.str()).exit_code, 0);
  ASSERT_EQ(run_sph("resume " + b.str() + " --quiet").exit_code, 0);
  EXPECT_TRUE(io::diff_runs(a.str(), b.str(), 0).equal);
  EXPECT_EQ(stats_without_timing(a.path), stats_without_timing(b.path));
  const auto summary = nlohmann::json::parse(read_text(b.path / "summary.json"));
  EXPECT_DOUBLE_EQ(summary["sim_time"].get<double>(), 0.05);
  EXPECT_EQ(summary["resumed_from_step"], 1000);
  EXPECT_EQ(summary["state_hash"], nlohmann::json::parse(read_text(a.path / "summary.json"))["state_hash"]);
}

// A finished run with checkpoints can be taken further: the last checkpoint is at its end.
TEST(Checkpoint, AFinishedRunIsExtended) {
  TempDir a("ckpt_long"), b("ckpt_ext");
  const std::string scene = source_path("scenes/tearing/peeled_sheet.json") + " --every 20 --quiet";
  ASSERT_EQ(run_sph("run " + scene + " --steps 300 --out " + a.str()).exit_code, 0);
  ASSERT_EQ(run_sph("run " + scene + " --steps 200 --checkpoint-every 1000 --out " + b.str()).exit_code, 0);
  const CommandResult extended = run_sph("resume " + b.str() + " --steps 300 --quiet");
  ASSERT_EQ(extended.exit_code, 0) << extended.out;
  EXPECT_TRUE(io::diff_runs(a.str(), b.str(), 0).equal);
  EXPECT_EQ(stats_without_timing(a.path), stats_without_timing(b.path));
}

TEST(Checkpoint, BadResumesAreRefusedClearly) {
  TempDir run("ckpt_bad");
  const std::string scene = source_path("scenes/tearing/peeled_sheet.json") + " --every 20 --quiet --force";
  // No checkpoint.
  ASSERT_EQ(run_sph("run " + scene + " --steps 40 --out " + run.str()).exit_code, 0);
  CommandResult r = run_sph("resume " + run.str());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("no checkpoint"), std::string::npos) << r.out;
  // Not a run folder.
  r = run_sph("resume " + (run.path / "nowhere").string());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("no such run folder"), std::string::npos) << r.out;
  // A total before the checkpoint.
  ASSERT_EQ(run_sph("run " + scene + " --steps 40 --checkpoint-every 20 --out " + run.str()).exit_code, 0);
  r = run_sph("resume " + run.str() + " --steps 10");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("at step 40"), std::string::npos) << r.out;
  // A truncated checkpoint (a copy cut short: the run itself renames only whole files).
  const fs::path file = run.path / "checkpoint.bin";
  fs::resize_file(file, fs::file_size(file) / 2);
  r = run_sph("resume " + run.str());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("checkpoint.bin"), std::string::npos) << r.out;
  // Not a checkpoint at all.
  std::ofstream(file, std::ios::trunc) << "{\"not\": \"a checkpoint\"}";
  r = run_sph("resume " + run.str());
  EXPECT_EQ(r.exit_code, 2) << r.out;
}

}  // namespace
}  // namespace sph::test
