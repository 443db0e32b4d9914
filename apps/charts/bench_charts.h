// Pictures of `sph bench`'s results (its --json document; docs/performance.md): where each
// fixed case's step goes, phase by phase, where its bytes per particle go, and how the cost
// per particle-step holds from 10k to 1M particles. Drawn from the document alone, so an earlier run's file can be
// drawn again (`sph bench --from FILE --plot DIR`).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "plot/bar_chart.h"
#include "plot/scatter_plot.h"

namespace sph::charts {

// Whether a case of the document is a point of the scaling sweep (its "scaling_sweep"
// field; in files written before that field, a name under dam_break_scaling/).
bool is_scaling_sweep(const nlohmann::json& bench_case);

// One bar per fixed case (the sweep left out) and thread count, in the document's order:
// the mean step split into its phases and the step's own bookkeeping ("other"), in ns per
// particle-step so that cases of every size share the axis; the median step marked across
// it and noted with the speed-up beside it. Throws std::invalid_argument where the document
// lacks what a bar needs, or has no fixed case.
plot::StackedBarChart phase_chart(const nlohmann::json& bench);

// Where each case's bytes per particle go (its run with the most threads; the sweep left
// out): the arrays it holds at the end of its timed steps ("held_bytes"), gathered by kind,
// and the rest of its peak resident growth ("bytes_per_particle") beyond them: what the
// build, the allocator and a step's transients took. Cases without held_bytes (files
// written before them) are left out; throws std::invalid_argument where none is left.
plot::StackedBarChart memory_chart(const nlohmann::json& bench);

// The sweep's median ns per particle-step against particles, one series per thread count,
// each with the line 1.25 times its cheapest point (issue 7: flat within 25%). No series
// when the document has no sweep case.
plot::ScatterPlot scaling_chart(const nlohmann::json& bench);

// Writes DIR/phases.png and DIR/memory.png where the document has a fixed case (memory.png
// where one has held_bytes), and DIR/scaling.png where it has sweep points (DIR must
// exist); returns the files written.
std::vector<std::string> write_bench_charts(const nlohmann::json& bench, const std::string& dir);

// `sph bench --plot DIR [--from FILE]`, with the command line's exit codes (0 ok, 1 the
// charts could not be drawn or written, 2 bad input); messages go to standard error.
// prepare_chart_folder makes DIR where it is missing (before a run, not after it);
// draw_charts writes the charts of a document and prints their paths; draw_charts_from_file
// reads an earlier run's --json file first (2 where it is missing or not such a document).
int prepare_chart_folder(const std::string& dir);
int draw_charts(const nlohmann::json& document, const std::string& dir);
int draw_charts_from_file(const std::string& json_path, const std::string& dir);

}  // namespace sph::charts
