// `sph bench --compare FILE` (runner/bench_compare.h): each case and thread count found in
// both documents gets the ratio of the medians, and a verdict that is faster or slower only
// where the two runs' quartile ranges do not overlap; runs in one document only and differing
// machines are named. Bad files exit 2 before anything is measured.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_helpers.h"
#include "common/types.h"
#include "runner/bench_compare.h"

namespace sph::test {
namespace {

using nlohmann::json;
using Verdict = bench::Comparison::Verdict;

json run(int threads, double median, double p25, double p75) {
  return {{"threads", threads}, {"ms_per_step", median}, {"spread_ms", {{"p25", p25}, {"p75", p75}}}};
}

// (Lists as std::vector: a braced list of one json would be that json itself, not an array.)
json document(const std::string& cpu, const std::vector<json>& cases) {
  return {{"machine", {{"cpu", cpu}, {"openmp_wait", "GOMP_SPINCOUNT=3000"}}}, {"cases", cases}};
}

json one_case(const std::string& name, const std::vector<json>& runs) {
  return {{"name", name}, {"timed_steps", 100}, {"runs", runs}};
}

TEST(BenchCompare, RatioOfMediansAndAVerdictOnlyBeyondTheQuartiles) {
  const json before = document("cpu A", {one_case("a", {run(1, 2.0, 1.9, 2.1), run(2, 1.0, 0.95, 1.05)}),
                                         one_case("b", {run(2, 4.0, 3.9, 4.1)})});
  // a/1: 10% slower, quartiles apart; a/2: 4% faster, quartiles overlapping; b/2: 5% faster, apart.
  const json after = document("cpu A", {one_case("a", {run(1, 2.2, 2.11, 2.3), run(2, 0.96, 0.92, 0.951)}),
                                        one_case("b", {run(2, 3.8, 3.7, 3.89)})});
  const bench::Comparison c = bench::compare(before, after, "old.json", "new.json");
  ASSERT_EQ(c.rows.size(), 3u);
  EXPECT_EQ(c.rows[0].name, "a");
  EXPECT_EQ(c.rows[0].threads, 1);
  EXPECT_DOUBLE_EQ(c.rows[0].ratio, 2.2 / 2.0);
  EXPECT_EQ(c.rows[0].verdict, Verdict::kSlower);
  EXPECT_DOUBLE_EQ(c.rows[1].ratio, 0.96 / 1.0);
  EXPECT_EQ(c.rows[1].verdict, Verdict::kWithinSpread);  // 0.951 > 0.95: the ranges touch
  EXPECT_DOUBLE_EQ(c.rows[2].ratio, 3.8 / 4.0);
  EXPECT_EQ(c.rows[2].verdict, Verdict::kFaster);
  EXPECT_TRUE(c.only_before.empty());
  EXPECT_TRUE(c.only_after.empty());
  EXPECT_TRUE(c.warnings.empty());

  const std::string text = bench::format_comparison(c, "old.json", "new.json");
  EXPECT_NE(text.find("new.json against old.json"), std::string::npos) << text;
  EXPECT_NE(text.find(" 1.100 | slower "), std::string::npos) << text;
  EXPECT_NE(text.find("1 faster, 1 slower, 1 within the spread."), std::string::npos) << text;
}

TEST(BenchCompare, ARunComparedWithItselfIsWithinItsSpread) {
  const json d = document("cpu A", {one_case("a", {run(1, 2.0, 1.9, 2.1), run(2, 1.0, 1.0, 1.0)})});
  const bench::Comparison c = bench::compare(d, d, "x", "x");
  ASSERT_EQ(c.rows.size(), 2u);
  for (const auto& row : c.rows) {
    EXPECT_EQ(row.ratio, 1.0);
    EXPECT_EQ(row.verdict, Verdict::kWithinSpread);
  }
}

TEST(BenchCompare, NamesWhatOnlyOneHasAndDifferentMachines) {
  const json before =
      document("cpu A", {one_case("a", {run(1, 2, 2, 2), run(2, 1, 1, 1)}), one_case("gone", {run(1, 1, 1, 1)})});
  json after = document("cpu B", {one_case("a", {run(2, 1, 1, 1)}), one_case("new", {run(2, 1, 1, 1)})});
  after["machine"]["openmp_wait"] = "OMP_WAIT_POLICY=passive";
  const bench::Comparison c = bench::compare(before, after, "old", "new");
  ASSERT_EQ(c.rows.size(), 1u);
  EXPECT_EQ(c.rows[0].threads, 2);
  EXPECT_EQ(c.only_before, (std::vector<std::string>{"a (1 thread)", "gone (1 thread)"}));
  EXPECT_EQ(c.only_after, (std::vector<std::string>{"new (2 threads)"}));
  ASSERT_EQ(c.warnings.size(), 2u);
  EXPECT_NE(c.warnings[0].find("cpu A before, cpu B after"), std::string::npos) << c.warnings[0];
  EXPECT_NE(c.warnings[1].find("GOMP_SPINCOUNT=3000 before, OMP_WAIT_POLICY=passive after"), std::string::npos)
      << c.warnings[1];
  // A case that changed size compares different work.
  json bigger = before;
  bigger["cases"][0]["particles"] = {{"total", 16000}};
  json resized = before;
  resized["cases"][0]["particles"] = {{"total", 24000}};
  const auto size_warnings = bench::compare(bigger, resized, "old", "new").warnings;
  ASSERT_EQ(size_warnings.size(), 1u);  // once for the case, not per thread count
  EXPECT_NE(size_warnings[0].find("a: 16000 particles before, 24000 after"), std::string::npos) << size_warnings[0];
  // Documents from before stop 33 name the policy alone.
  json older = before;
  older["machine"].erase("openmp_wait");
  older["machine"]["omp_wait_policy"] = "passive";
  EXPECT_EQ(bench::compare(older, after, "old", "new").warnings.size(), 1u);  // the machines only
}

TEST(BenchCompare, ARunWithoutItsFiguresIsRefusedByName) {
  json d = document("cpu A", {one_case("a", {run(1, 2, 2, 2)})});
  d["cases"][0]["runs"][0]["spread_ms"].erase("p75");
  try {
    bench::check_comparable(d, "old.json");
    FAIL() << "accepted a run without p75";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("old.json: cases[0] (a).runs[0].spread_ms"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'p75'"), std::string::npos) << e.what();
  }
}

// The command line: a run against a file, two files against each other, and bad files.
TEST(BenchCompare, FromTheCommandLine) {
  TempDir dir("bench_compare");
  const std::string old_file = (dir.path / "old.json").string(), slow_file = (dir.path / "slow.json").string();
  auto r = run_sph("bench --quick --cases 'scaling/10k$' --threads 1 --steps 3 --json " + old_file);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  // Its spread narrowed to the median (three steps on a loaded machine can spread more than
  // 2x, and the verdict below compares quartiles), then the same document with every step
  // twice as long.
  json old = json::parse(read_text(old_file));
  for (auto& c : old["cases"])
    for (auto& run : c["runs"])
      for (auto& [key, value] : run["spread_ms"].items()) value = run["ms_per_step"];
  write_text(old_file, old.dump());
  json slow = old;
  for (auto& c : slow["cases"])
    for (auto& run : c["runs"]) {
      run["ms_per_step"] = 2 * run["ms_per_step"].get<double>();
      for (auto& [key, value] : run["spread_ms"].items()) value = 2 * value.get<double>();
    }
  write_text(slow_file, slow.dump());
  r = run_sph("bench --from " + slow_file + " --compare " + old_file);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("| dam_break_scaling/10k |       1 |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("|          2.000 |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0 faster, 1 slower, 0 within the spread."), std::string::npos) << r.out;

  // A run measured now, against the file.
  r = run_sph("bench --quick --cases 'scaling/10k$' --threads 1 --steps 3 --compare " + slow_file);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("this run against " + slow_file), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| dam_break_scaling/10k |"), std::string::npos) << r.out;

  // Bad files are told before anything runs.
  const std::string not_json = (dir.path / "not.json").string();
  write_text(not_json, "{ nope");
  for (const std::string& bad : {(dir.path / "missing.json").string(), not_json}) {
    r = run_sph("bench --quick --cases 'scaling/10k$' --threads 1 --steps 3 --compare " + bad);
    EXPECT_EQ(r.exit_code, 2) << r.out;
    EXPECT_NE(r.out.find("--compare"), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("sph bench [1/"), std::string::npos) << r.out;  // nothing measured
    EXPECT_EQ(run_sph("bench --from " + old_file + " --compare " + bad).exit_code, 2);
  }
  r = run_sph("bench --from " + old_file);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("--compare FILE"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace sph::test
