// The charts of `sph bench` (apps/charts/bench_charts): each bar is its run's phases in ns
// per particle-step with the median step marked, the sweep is left to the scaling chart,
// which plots its points against particles with the 25% line; the files are written where
// asked; a document that lacks what a chart needs is refused, naming the case.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "charts/bench_charts.h"
#include "render/png_io.h"

namespace sph::charts {
namespace {

using nlohmann::json;

json run(int threads, double median_ms, double speedup, double hash, double forces, double other,
         double ns = 0) {
  return {{"threads", threads},
          {"ms_per_step", median_ms},
          {"speedup", speedup},
          {"ns_per_particle_step", ns},
          {"other_ms_per_step", other},
          {"phase_ms_per_step",
           {{"hash", hash}, {"density", 0.5}, {"state", 0.0}, {"topology", 0.0}, {"forces", forces},
            {"integrate", 0.1}, {"emit", 0.0}}}};
}

// (Speed-ups relative to the fewest threads, as sph bench writes them.)
json bench_case(const std::string& name, long particles, std::vector<json> runs, json sweep = nullptr) {
  int base = 0;
  for (const json& r : runs)
    if (base == 0 || r["threads"].get<int>() < base) base = r["threads"].get<int>();
  json c = {{"name", name}, {"particles", {{"total", particles}}}, {"speedup_base_threads", base}, {"runs", runs}};
  if (!sweep.is_null()) c["scaling_sweep"] = sweep;
  return c;
}

json document() {
  return {{"machine", {{"cpu", "test CPU"}}},
          {"date", "2026-12-23T00:00:00Z"},
          {"cases",
           {bench_case("dam_break/16k", 16000, {run(1, 3.0, 1.0, 0.2, 2.0, 0.01), run(2, 1.6, 1.875, 0.1, 1.0, 0.01)},
                       false),
            bench_case("dam_break_scaling/10k", 10000,
                       {run(1, 1.9, 1.0, 0, 1, 0, 190), run(2, 1.0, 1.9, 0, 0.5, 0, 100)}, true),
            bench_case("dam_break_scaling/1m", 1000000,
                       {run(1, 190, 1.0, 0, 100, 0, 190), run(2, 105, 1.81, 0, 50, 0, 105)}),  // (no field: by name)
            bench_case("stylised_tear/24k/on", 24000, {run(2, 5.5, 1.0, 0.7, 1.4, 0.02)})}}};
}

TEST(BenchCharts, APhaseBarPerFixedRunInNanosecondsPerParticleStep) {
  const plot::StackedBarChart chart = phase_chart(document());
  ASSERT_EQ(chart.segments.size(), 8u);  // seven phases and "other"
  EXPECT_EQ(chart.segments.front(), "hash");
  EXPECT_EQ(chart.segments.back(), "other");
  ASSERT_EQ(chart.bars.size(), 3u);  // the 16k dam break at 1 and 2 threads, the tear: no sweep point
  EXPECT_EQ(chart.bars[0].label, "dam_break/16k, 1 thread");
  EXPECT_EQ(chart.bars[1].label, "dam_break/16k, 2 threads");
  EXPECT_EQ(chart.bars[2].label, "stylised_tear/24k/on, 2 threads");
  // ms per step -> ns per particle-step: 1e6 / particles.
  const double to_ns = 1e6 / 16000;
  EXPECT_DOUBLE_EQ(chart.bars[1].values[0], 0.1 * to_ns);    // hash
  EXPECT_DOUBLE_EQ(chart.bars[1].values[1], 0.5 * to_ns);    // density
  EXPECT_DOUBLE_EQ(chart.bars[1].values[4], 1.0 * to_ns);    // forces
  EXPECT_DOUBLE_EQ(chart.bars[1].values[5], 0.1 * to_ns);    // integrate
  EXPECT_DOUBLE_EQ(chart.bars[1].values[7], 0.01 * to_ns);   // other
  EXPECT_DOUBLE_EQ(chart.bars[1].marker, 1.6 * to_ns);       // the median step
  EXPECT_DOUBLE_EQ(chart.bars[2].marker, 5.5 * 1e6 / 24000);
  EXPECT_EQ(chart.bars[0].note, "3 ms");
  EXPECT_EQ(chart.bars[1].note, "1.6 ms (1.88x)");
  EXPECT_EQ(chart.bars[2].note, "5.5 ms");  // its only run is its base: no speed-up
  // A gap above each case's first bar only.
  EXPECT_TRUE(chart.bars[0].gap_before);
  EXPECT_FALSE(chart.bars[1].gap_before);
  EXPECT_TRUE(chart.bars[2].gap_before);
  EXPECT_NE(chart.title.find("test CPU"), std::string::npos);
}

// The 16k dam break's 2-thread run holds these arrays, 100 bytes per particle of them, and
// peaked at 130 (its 1-thread run holds none); the tear's run holds arrays of most kinds.
json with_held_bytes() {
  json doc = document();
  json& fluid = doc["cases"][0]["runs"][1];
  fluid["held_bytes"] = {{"particles.position", 16000 * 24.0},
                         {"neighbours.verlet.candidates.index", 16000 * 40.0},
                         {"neighbours.within_h.index", 16000 * 30.0},
                         {"handles", 16000 * 6.0}};
  fluid["bytes_per_particle"] = 130.0;
  json& tear = doc["cases"][3]["runs"][0];
  tear["held_bytes"] = {{"particles.mass", 24000 * 8.0}, {"elastic.pair_forces", 24000 * 300.0},
                        {"elastic.slots", 24000 * 70.0}, {"tearing.disks", 24000 * 2.0},
                        {"hash.sorted", 24000 * 4.0}, {"fluid_passes.force_input", 24000 * 64.0},
                        {"elastic.visibility", 24000 * 80.0}};
  tear["bytes_per_particle"] = 500.0;  // (less than the arrays: no rest is drawn)
  doc["cases"][1]["runs"][1]["held_bytes"] = {{"particles.position", 240000.0}};  // a sweep point: not drawn
  doc["cases"][1]["runs"][1]["bytes_per_particle"] = 30.0;
  return doc;
}

TEST(BenchCharts, AMemoryBarPerFixedCaseGathersItsArraysByKind) {
  const plot::StackedBarChart chart = memory_chart(with_held_bytes());
  const std::vector<std::string> kinds = {"particles", "Verlet candidates", "this step's neighbours",
                                          "hash", "fluid passes", "elastic, per pair",
                                          "elastic, per slot", "tearing", "other arrays",
                                          "build, allocator, transients"};
  ASSERT_EQ(chart.segments, kinds);
  ASSERT_EQ(chart.bars.size(), 2u);  // the sweep's points and the runs without arrays left out
  EXPECT_EQ(chart.bars[0].label, "dam_break/16k, 2 threads");  // the run with the most threads
  EXPECT_EQ(chart.bars[0].values, (std::vector<double>{24, 40, 30, 0, 0, 0, 0, 0, 6, 30}));
  EXPECT_EQ(chart.bars[0].note, "130 B");
  EXPECT_EQ(chart.bars[1].label, "stylised_tear/24k/on, 2 threads");
  EXPECT_EQ(chart.bars[1].values, (std::vector<double>{8, 0, 0, 4, 64, 380, 70, 2, 0, 0}));
  EXPECT_EQ(chart.bars[1].note, "528 B");  // the arrays, where the peak is less
  EXPECT_TRUE(std::isnan(chart.bars[0].marker));
  // Without any arrays' bytes there is nothing to draw; a size that is not one is refused.
  EXPECT_THROW(memory_chart(document()), std::invalid_argument);
  json bad = with_held_bytes();
  bad["cases"][0]["runs"][1]["held_bytes"]["handles"] = -1;
  EXPECT_THROW(memory_chart(bad), std::invalid_argument);
}

TEST(BenchCharts, TheScalingChartPlotsTheSweepWithItsTwentyFivePercentLine) {
  const plot::ScatterPlot chart = scaling_chart(document());
  EXPECT_TRUE(chart.log_x);
  EXPECT_FALSE(chart.log_y);
  // Per thread count: the points and the line 1.25 times the cheapest; then the zero point.
  ASSERT_EQ(chart.series.size(), 5u);
  const plot::Series &one = chart.series[0], &one_limit = chart.series[1], &two = chart.series[2],
                     &two_limit = chart.series[3];
  EXPECT_EQ(one.label, "1 thread");
  EXPECT_EQ(two.label, "2 threads");
  EXPECT_EQ(one.x, (std::vector<double>{10000, 1000000}));
  EXPECT_EQ(one.y, (std::vector<double>{190, 190}));
  EXPECT_EQ(two.y, (std::vector<double>{100, 105}));
  EXPECT_EQ(two_limit.y, (std::vector<double>{125, 125}));
  EXPECT_EQ(two_limit.x, (std::vector<double>{10000, 1000000}));
  EXPECT_EQ(one_limit.y, (std::vector<double>{237.5, 237.5}));
  EXPECT_FALSE(one_limit.markers);
  EXPECT_EQ(chart.series[4].y, (std::vector<double>{0}));  // the axis from zero
  EXPECT_FALSE(chart.series[4].line || chart.series[4].markers);
  // Without sweep points: no series.
  json fixed = document();
  fixed["cases"].erase(2);
  fixed["cases"].erase(1);
  EXPECT_TRUE(scaling_chart(fixed).series.empty());
}

TEST(BenchCharts, TheSweepIsKnownByItsFieldOrElseByName) {
  EXPECT_TRUE(is_scaling_sweep(bench_case("anything", 1, {}, true)));
  EXPECT_FALSE(is_scaling_sweep(bench_case("dam_break_scaling/10k", 1, {}, false)));
  EXPECT_TRUE(is_scaling_sweep(bench_case("dam_break_scaling/10k", 1, {})));
  EXPECT_FALSE(is_scaling_sweep(bench_case("dam_break/16k", 1, {})));
}

TEST(BenchCharts, WritesThePicturesThereAre) {
  const auto dir = std::filesystem::temp_directory_path() / ("sph_bench_charts_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  EXPECT_THROW(write_bench_charts(document(), dir.string()), std::invalid_argument);  // no such folder
  std::filesystem::create_directories(dir);
  EXPECT_EQ(write_bench_charts(document(), dir.string()).size(), 2u);  // no arrays' bytes: no memory.png
  EXPECT_FALSE(std::filesystem::exists(dir / "memory.png"));
  const auto written = write_bench_charts(with_held_bytes(), dir.string());
  ASSERT_EQ(written.size(), 3u);
  for (const char* name : {"phases.png", "memory.png", "scaling.png"}) {
    int width = 0, height = 0;
    EXPECT_FALSE(render::read_png((dir / name).string(), &width, &height).empty()) << name;
    EXPECT_GT(width, 0);
    EXPECT_GT(height, 0);
  }
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  json sweep_only = document();
  sweep_only["cases"].erase(3);
  sweep_only["cases"].erase(0);
  EXPECT_EQ(write_bench_charts(sweep_only, dir.string()), std::vector<std::string>{(dir / "scaling.png").string()});
  std::filesystem::remove_all(dir);
}

TEST(BenchCharts, ADocumentWithoutWhatAChartNeedsIsRefused) {
  auto refused = [](const json& doc, const std::string& words) {
    try {
      phase_chart(doc);
      ADD_FAILURE() << "accepted: " << doc.dump();
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  refused(json::object(), "no \"cases\"");
  refused({{"cases", 3}}, "\"cases\" is not a list");
  json no_phases = document();
  no_phases["cases"][0]["runs"][1].erase("phase_ms_per_step");
  refused(no_phases, "dam_break/16k at 2 threads has no \"phase_ms_per_step\"");
  json text = document();
  text["cases"][3]["runs"][0]["ms_per_step"] = "fast";
  refused(text, "stylised_tear/24k/on at 2 threads's \"ms_per_step\" is not a number");
  json empty = document();
  empty["cases"][0]["particles"]["total"] = 0;
  refused(empty, "dam_break/16k has no particles");
  json sweep_only = document();
  sweep_only["cases"].erase(3);
  sweep_only["cases"].erase(0);
  refused(sweep_only, "no fixed case");
}

}  // namespace
}  // namespace sph::charts
