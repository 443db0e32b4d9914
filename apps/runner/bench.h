// `sph bench [--json FILE] [--cases REGEX] [--threads LIST] [--steps N] [--quick] [--memory]`: the fixed
// cases of runner/bench_cases.h, each at each thread count in a child process of its own;
// ms per step (median and spread), ns per particle-step, the phases, peak memory per
// particle and the speed-up over 1 thread, as a table and as JSON (docs/performance.md).
// `--compare FILE` sets this run against an earlier --json document (runner/bench_compare.h).
// (`--plot DIR` and `--from FILE`, its charts, are the front end's: charts/bench_charts.h.)
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace sph {

struct BenchOptions {
  std::string json_path;        // "" -> no JSON file
  std::string cases;            // ECMAScript regex searched in the case names; "" -> every case
  std::string threads = "1,2";  // comma-separated thread counts, run in this order
  std::optional<long> steps;    // timed steps of every case (default: each case's own)
  bool quick = false;           // few steps; without --cases, the light subset
  bool list = false;            // print the cases and run nothing
  bool memory = false;          // also print the arrays' bytes per particle (format_memory_table)
  std::string root;             // source tree holding the scenes ("" -> the one this binary was built from)
  std::string compare_path;     // an earlier --json document to compare this run with ("" -> none)
  std::string command_line;     // recorded in the JSON
};

// Returns the exit code of the command-line contract: 0, 1 (a case failed), 2 (bad input:
// an option, a regex matching no case, a scene that does not load). Where `document` is
// given, a run that measured its cases leaves there what --json writes (with or without
// --json), for the front end's charts.
int bench_command(const BenchOptions& options, nlohmann::json* document = nullptr);

// `sph bench --from AFTER --compare BEFORE`: prints how the runs of the --json document AFTER
// compare with those of BEFORE (runner/bench_compare.h), running nothing. 0, or 2 where a
// file cannot be read or is not such a document.
int compare_command(const std::string& before_path, const std::string& after_path);

}  // namespace sph
