// `sph bench [--json FILE] [--cases REGEX] [--threads LIST] [--steps N] [--quick] [--memory]`: the fixed
// cases of runner/bench_cases.h, each at each thread count in a child process of its own;
// ms per step (median and spread), ns per particle-step, the phases, peak memory per
// particle and the speed-up over 1 thread, as a table and as JSON (docs/performance.md).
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
  std::string command_line;     // recorded in the JSON
};

// Returns the exit code of the command-line contract: 0, 1 (a case failed), 2 (bad input:
// an option, a regex matching no case, a scene that does not load). Where `document` is
// given, a run that measured its cases leaves there what --json writes (with or without
// --json), for the front end's charts.
int bench_command(const BenchOptions& options, nlohmann::json* document = nullptr);

}  // namespace sph
