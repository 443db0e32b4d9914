// `sph bench`: the JSON of a --quick run has every field docs/performance.md describes, and
// its figures keep the invariants that hold whatever the machine's speed (no wall-clock
// limits here): positive step times, ordered percentiles, ns per particle-step consistent with
// ms per step, phases inside the step, and particle counts equal to what each case's scene
// builds. Bad options exit 2.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli_helpers.h"
#include "runner/bench_cases.h"
#include "runner/build.h"

namespace sph::test {
namespace {

using nlohmann::json;

// The system of what a case's JSON says it ran, rebuilt here.
std::unique_ptr<System> rebuilt_system(const json& c) {
  const bench::BenchCase rebuilt{.name = c["name"].get<std::string>(),
                                 .scene = c["scene"].get<std::string>(),
                                 .remove = c["remove"].get<std::vector<std::string>>(),
                                 .overrides = c["overrides"].get<std::vector<std::string>>()};
  return build_system(bench::load_case_scene(rebuilt, SPH_SOURCE_DIR));
}

// It gives the particle count the case reports.
long particles_built(const json& c) { return static_cast<long>(rebuilt_system(c)->particles().size()); }

// The steps with and without a rebuild of the neighbour candidates split the timed steps,
// and their means weigh up to the mean step.
void expect_rebuild_split(const json& run, long timed) {
  const long rebuilds = run["rebuild_steps"].get<long>();
  EXPECT_GE(rebuilds, 0);
  EXPECT_LE(rebuilds, timed);
  const double with = run["rebuild_step_ms_mean"].get<double>();
  const double without = run["no_rebuild_step_ms_mean"].get<double>();
  if (rebuilds == 0) {
    EXPECT_EQ(with, 0);
  }
  if (rebuilds == timed) {
    EXPECT_EQ(without, 0);
  }
  const double mean = run["ms_per_step_mean"].get<double>();
  EXPECT_NEAR(with * rebuilds + without * (timed - rebuilds), mean * timed, 1e-9 * mean * timed);
}

TEST(Bench, QuickRunWritesTheTableAndAConsistentJson) {
  TempDir dir("bench");
  const std::string file = (dir.path / "bench.json").string();
  const auto r = run_sph("bench --quick --threads 1,2 --json " + file);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json j = json::parse(read_text(file));

  for (const char* key : {"machine", "version", "date", "options", "cases"}) EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_FALSE(j["machine"]["cpu"].get<std::string>().empty());
  EXPECT_GE(j["machine"]["logical_cpus"].get<long>(), 1);
  for (const char* key : {"version", "commit", "compiler", "flags", "build_type"})  // as in summary.json
    EXPECT_TRUE(j["version"].contains(key)) << key;
  EXPECT_EQ(j["options"]["threads"], json::array({1, 2}));

  // --quick without --cases runs the quick subset, in the order of the case list.
  std::vector<std::string> expected_names;
  for (const auto& c : bench::bench_cases())
    if (c.in_quick) expected_names.push_back(c.name);
  ASSERT_EQ(j["cases"].size(), expected_names.size());

  for (std::size_t k = 0; k < expected_names.size(); ++k) {
    const json& c = j["cases"][k];
    const std::string name = c["name"].get<std::string>();
    SCOPED_TRACE(name);
    EXPECT_EQ(name, expected_names[k]);
    const long n = c["particles"]["total"].get<long>();
    EXPECT_EQ(n, particles_built(c));
    long by_material = 0;
    for (const auto& [key, value] : c["particles"].items())
      if (key != "total") by_material += value.get<long>();
    EXPECT_EQ(by_material, n);
    EXPECT_EQ(c["warmup_steps"], bench::kQuickWarmupSteps);
    EXPECT_EQ(c["timed_steps"], bench::kQuickTimedSteps);
    EXPECT_EQ(c["speedup_base_threads"], 1);
    // One row per case and thread count on standard output.
    EXPECT_NE(r.out.find("| " + name + " "), std::string::npos);

    ASSERT_EQ(c["runs"].size(), 2u);
    double base_ms = 0;
    for (std::size_t t = 0; t < 2; ++t) {
      const json& run = c["runs"][t];
      SCOPED_TRACE("threads " + std::to_string(t + 1));
      EXPECT_EQ(run["threads"], static_cast<int>(t + 1));
      const double ms = run["ms_per_step"].get<double>(), mean = run["ms_per_step_mean"].get<double>();
      const json& s = run["spread_ms"];
      EXPECT_GT(ms, 0);
      const double ordered[] = {s["min"].get<double>(), s["p10"].get<double>(), s["p25"].get<double>(), ms,
                                s["p75"].get<double>(), s["p90"].get<double>(), s["max"].get<double>()};
      for (std::size_t q = 1; q < std::size(ordered); ++q) EXPECT_LE(ordered[q - 1], ordered[q]) << q;
      EXPECT_GE(mean, s["min"].get<double>());
      EXPECT_LE(mean, s["max"].get<double>());
      EXPECT_NEAR(run["ns_per_particle_step"].get<double>(), ms * 1e6 / static_cast<double>(n), 1e-9 * ms * 1e6 / n);

      // The phases are timed inside the step, so their means fit in the mean step (which the
      // bench times around it).
      double phases = 0;
      for (const char* phase : {"hash", "density", "state", "topology", "forces", "integrate", "emit"}) {
        const double p = run["phase_ms_per_step"][phase].get<double>();
        EXPECT_GE(p, 0) << phase;
        phases += p;
      }
      EXPECT_LE(phases, mean * (1 + 1e-3));
      EXPECT_NEAR(run["other_ms_per_step"].get<double>(), mean - phases, 1e-9 * mean);
      expect_rebuild_split(run, c["timed_steps"].get<long>());
      if (name == "elastic_block/24k") {
        EXPECT_EQ(run["rebuild_steps"], 0);  // no neighbour lists to rebuild
      }

      EXPECT_GT(run["peak_bytes"].get<double>(), 0);
      const double peak = run["peak_bytes"].get<double>();
      EXPECT_NEAR(run["bytes_per_particle"].get<double>(), peak / n, 1e-9 * peak);
      EXPECT_LE(run["resident_bytes"].get<double>(), run["peak_bytes"].get<double>());
      EXPECT_GE(run["build_s"].get<double>(), 0);
      if (t == 0) base_ms = ms;
      EXPECT_NEAR(run["speedup"].get<double>(), base_ms / ms, 1e-12 * base_ms / ms);
    }
  }
  // Tearing on and off in the same run, and the off case without a tearing pass to time.
  for (const auto& c : j["cases"]) {
    if (c["name"] != "stylised_tear/24k/off") continue;
    for (const auto& run : c["runs"]) EXPECT_LT(run["phase_ms_per_step"]["topology"].get<double>(), 0.01);
  }
}

TEST(Bench, CasesAndStepsCanBeChosen) {
  TempDir dir("bench_cases");
  const std::string file = (dir.path / "b.json").string();
  const auto r = run_sph("bench --quick --cases 'scaling/10k$' --threads 2 --steps 3 --memory --json " + file);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json j = json::parse(read_text(file));
  ASSERT_EQ(j["cases"].size(), 1u);
  // --memory: the arrays' table after the main one; the JSON holds the same bytes, each
  // array at least what its contents need (10,000 positions of 24 bytes).
  EXPECT_NE(r.out.find("| particles.position "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| all arrays "), std::string::npos) << r.out;
  const json& held = j["cases"][0]["runs"][0]["held_bytes"];
  EXPECT_GE(held["particles.position"].get<double>(), 10000 * 24.0);
  EXPECT_GE(held["neighbours.within_h.index"].get<double>(), 10000 * 10 * 4.0);  // a dam break: > 10 neighbours each
  EXPECT_EQ(j["cases"][0]["name"], "dam_break_scaling/10k");
  EXPECT_EQ(j["cases"][0]["timed_steps"], 3);
  EXPECT_EQ(j["cases"][0]["speedup_base_threads"], 2);  // no 1-thread run: relative to the fewest threads
  ASSERT_EQ(j["cases"][0]["runs"].size(), 1u);
  EXPECT_EQ(j["cases"][0]["runs"][0]["speedup"], 1.0);
}

// 120 steps of the collapsing 10k column rebuild its candidates at least once (the step
// after the lists' skin is used up); the table says how many and how long they took.
TEST(Bench, CountsTheStepsThatRebuildTheNeighbourLists) {
  TempDir dir("bench_rebuilds");
  const std::string file = (dir.path / "b.json").string();
  const auto r = run_sph("bench --quick --cases 'scaling/10k$' --threads 1 --steps 120 --json " + file);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json j = json::parse(read_text(file));
  ASSERT_EQ(j["cases"].size(), 1u);
  const json& run = j["cases"][0]["runs"][0];
  const long rebuilds = run["rebuild_steps"].get<long>();
  EXPECT_GE(rebuilds, 1);
  EXPECT_LT(rebuilds, 120);
  expect_rebuild_split(run, 120);
  // The same steps stepped here rebuild the lists as often (the verdicts do not depend on the
  // thread count): a count of the wrong steps, say those without a rebuild, fails.
  const std::unique_ptr<System> system = rebuilt_system(j["cases"][0]);
  for (long s = 0; s < j["cases"][0]["warmup_steps"].get<long>(); ++s) system->step();
  const long before = system->skin_lists().rebuilds();
  for (int s = 0; s < 120; ++s) system->step();
  EXPECT_EQ(rebuilds, system->skin_lists().rebuilds() - before);
  const std::string cell = std::to_string(rebuilds) + " x ";
  EXPECT_NE(r.out.find(cell), std::string::npos) << r.out;
}

// The summary under the table, and in the JSON, is what the cases' own figures give: tearing's
// share from the two tear cases' medians, the sweep's spread from its points' ns per
// particle-step, the extreme speed-ups from the cases' own.
TEST(Bench, TheSummaryIsWhatTheCasesFiguresGive) {
  TempDir dir("bench_summary");
  const std::string file = (dir.path / "b.json").string();
  const auto r = run_sph("bench --quick --cases 'stylised|scaling/(10k|30k)$' --threads 1,2 --steps 3 --json " + file);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json j = json::parse(read_text(file));
  std::map<std::string, std::map<int, json>> runs;  // case -> threads -> run
  for (const auto& c : j["cases"])
    for (const auto& run : c["runs"]) runs[c["name"]][run["threads"].get<int>()] = run;
  const json& summary = j["summary"];
  ASSERT_EQ(summary["tearing"].size(), 2u);
  for (const auto& t : summary["tearing"]) {
    const int threads = t["threads"].get<int>();
    const double on = runs[bench::kTearingOnCase][threads]["ms_per_step"].get<double>();
    const double off = runs[bench::kTearingOffCase][threads]["ms_per_step"].get<double>();
    EXPECT_DOUBLE_EQ(t["on_ms"].get<double>(), on);
    EXPECT_DOUBLE_EQ(t["off_ms"].get<double>(), off);
    EXPECT_NEAR(t["added"].get<double>(), on / off - 1, 1e-12);
    // Where the mean step's difference goes: each phase's mean with tearing less without,
    // and those plus the difference of the steps' own bookkeeping make up the whole of it.
    const json &run_on = runs[bench::kTearingOnCase][threads], &run_off = runs[bench::kTearingOffCase][threads];
    const double mean_added = run_on["ms_per_step_mean"].get<double>() - run_off["ms_per_step_mean"].get<double>();
    EXPECT_DOUBLE_EQ(t["mean_added_ms"].get<double>(), mean_added);
    double phases = 0;
    for (const char* phase : {"hash", "density", "state", "topology", "forces", "integrate", "emit"}) {
      const double added = t["phases_added_ms"][phase].get<double>();
      EXPECT_DOUBLE_EQ(added, run_on["phase_ms_per_step"][phase].get<double>() -
                                  run_off["phase_ms_per_step"][phase].get<double>())
          << phase;
      phases += added;
    }
    EXPECT_GT(t["phases_added_ms"]["topology"].get<double>(), 0);  // the tearing pass runs only with tearing
    const double other = run_on["other_ms_per_step"].get<double>() - run_off["other_ms_per_step"].get<double>();
    EXPECT_NEAR(phases + other, mean_added, 1e-9 * std::abs(mean_added) + 1e-12);
  }
  ASSERT_EQ(summary["sweep"].size(), 2u);
  for (const auto& w : summary["sweep"]) {
    const int threads = w["threads"].get<int>();
    const double a = runs["dam_break_scaling/10k"][threads]["ns_per_particle_step"].get<double>();
    const double b = runs["dam_break_scaling/30k"][threads]["ns_per_particle_step"].get<double>();
    EXPECT_DOUBLE_EQ(w["min_ns"].get<double>(), std::min(a, b));
    EXPECT_DOUBLE_EQ(w["max_ns"].get<double>(), std::max(a, b));
    EXPECT_NEAR(w["ratio"].get<double>(), std::max(a, b) / std::min(a, b), 1e-12);
  }
  ASSERT_EQ(summary["speedup"].size(), 1u);  // 2 threads only: 1 is every case's base
  const json& x = summary["speedup"][0];
  EXPECT_EQ(x["threads"], 2);
  double lo = 1e300, hi = 0;
  for (auto& [name, by_threads] : runs) {
    lo = std::min(lo, by_threads[2]["speedup"].get<double>());
    hi = std::max(hi, by_threads[2]["speedup"].get<double>());
  }
  EXPECT_NEAR(x["min"].get<double>(), lo, 1e-12 * lo);
  EXPECT_NEAR(x["max"].get<double>(), hi, 1e-12 * hi);
  EXPECT_DOUBLE_EQ(runs[x["min_case"].get<std::string>()][2]["speedup"].get<double>(), x["min"].get<double>());
  EXPECT_DOUBLE_EQ(runs[x["max_case"].get<std::string>()][2]["speedup"].get<double>(), x["max"].get<double>());
  // The same figures in words under the table.
  char line[160];
  std::snprintf(line, sizeof line, "Tearing adds %.0f%% to the step at 2 threads",
                100 * summary["tearing"][1]["added"].get<double>());
  EXPECT_NE(r.out.find(line), std::string::npos) << r.out;
  std::snprintf(line, sizeof line, "With tearing the mean step (rebuild steps included) changes by %+.2f ms: ",
                summary["tearing"][1]["mean_added_ms"].get<double>());
  EXPECT_NE(r.out.find(line), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" (the phases' means).\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("The sweep at 1 thread: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Speed-up at 2 threads: "), std::string::npos) << r.out;
  // A run of one case and thread count has nothing to sum up.
  const auto one = run_sph("bench --quick --cases 'scaling/10k$' --threads 2 --steps 3");
  ASSERT_EQ(one.exit_code, 0) << one.out;
  EXPECT_EQ(one.out.find("Tearing adds"), std::string::npos) << one.out;
  EXPECT_EQ(one.out.find("With tearing the mean step"), std::string::npos) << one.out;
  EXPECT_EQ(one.out.find("The sweep"), std::string::npos) << one.out;
  EXPECT_EQ(one.out.find("Speed-up at"), std::string::npos) << one.out;
}

// --plot draws the run into a folder; --from draws an earlier run's JSON the same, pixel
// for pixel (the charts come from the document alone).
TEST(Bench, PlotDrawsTheRunAndTheSameFromItsJson) {
  TempDir dir("bench_plot");
  const std::string file = (dir.path / "b.json").string(), drawn = (dir.path / "drawn").string();
  const auto r = run_sph("bench --quick --cases 'scaling/10k$|^elastic_block' --threads 1 --steps 3 --json " + file +
                         " --plot " + drawn);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  for (const char* name : {"phases.png", "memory.png", "scaling.png"}) {
    const auto path = std::filesystem::path(drawn) / name;
    EXPECT_NE(r.out.find("chart: " + path.string()), std::string::npos) << r.out;
    EXPECT_GT(std::filesystem::file_size(path), 1000u) << name;
  }
  const json j = json::parse(read_text(file));
  ASSERT_EQ(j["cases"].size(), 2u);
  for (const auto& c : j["cases"])
    EXPECT_EQ(c["scaling_sweep"].get<bool>(), c["name"] == "dam_break_scaling/10k") << c["name"];
  const std::string again = (dir.path / "again").string();
  const auto from = run_sph("bench --from " + file + " --plot " + again);
  ASSERT_EQ(from.exit_code, 0) << from.out;
  EXPECT_EQ(from.out.find("sph bench ["), std::string::npos) << "a case ran\n" << from.out;
  for (const char* name : {"phases.png", "memory.png", "scaling.png"})
    EXPECT_EQ(read_text(std::filesystem::path(again) / name), read_text(std::filesystem::path(drawn) / name)) << name;
}

TEST(Bench, BadOptionsExitTwoBeforeRunningAnything) {
  TempDir dir("bench_bad");
  const std::string file = (dir.path / "b.json").string();
  const struct {
    std::string args, message;
  } cases[] = {
      {"--cases no_such_case", "matches no case"},
      {"--cases '('", "not a regular expression"},
      {"--threads 1,x", "--threads"},
      {"--threads 0", "--threads"},
      {"--threads 1,,2", "--threads"},
      {"--threads 2,2", "listed twice"},
      {"--steps 0", "--steps"},
      {"--json " + (dir.path / "missing" / "b.json").string(), "no such folder"},
      {"--json " + dir.str(), "is a folder"},
      {"--root " + dir.str(), "no scenes/ folder"},
  };
  for (const auto& c : cases) {
    const auto r = run_sph("bench --quick " + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.message), std::string::npos) << c.args << "\n" << r.out;
    EXPECT_EQ(r.out.find("sph bench ["), std::string::npos) << c.args << ": a case ran\n" << r.out;
  }
  EXPECT_FALSE(std::filesystem::exists(file));
  // --plot and --from: the folder must be possible, the file a bench document.
  write_text(dir.path / "not_json.json", "{\"cases\"");
  write_text(dir.path / "no_cases.json", "{\"cases\": 3}");
  const struct {
    std::string args, message;
  } plots[] = {
      {"--quick --plot " + (dir.path / "not_json.json" / "charts").string(), "cannot make the folder"},
      {"--from " + file, "--from needs --plot"},
      {"--from " + (dir.path / "missing.json").string() + " --plot " + dir.str(), "cannot read"},
      {"--from " + (dir.path / "not_json.json").string() + " --plot " + dir.str(), "is not JSON"},
      {"--from " + (dir.path / "no_cases.json").string() + " --plot " + dir.str(), "\"cases\" is not a list"},
      {"--from " + (dir.path / "no_cases.json").string() + " --plot " + dir.str() + " --quick", "excludes"},
  };
  for (const auto& c : plots) {
    const auto r = run_sph("bench " + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.message), std::string::npos) << c.args << "\n" << r.out;
    EXPECT_EQ(r.out.find("sph bench ["), std::string::npos) << c.args << ": a case ran\n" << r.out;
  }
  EXPECT_FALSE(std::filesystem::exists(dir.path / "phases.png"));
  const auto list = run_sph("bench --list");
  EXPECT_EQ(list.exit_code, 0) << list.out;
  for (const auto& c : bench::bench_cases()) EXPECT_NE(list.out.find(c.name), std::string::npos) << c.name;
}

}  // namespace
}  // namespace sph::test
