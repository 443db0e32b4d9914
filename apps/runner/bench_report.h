// What `sph bench` reports: the table on standard output and the JSON document of --json,
// with the machine the figures were measured on.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "runner/bench_cases.h"
#include "runner/bench_measure.h"

namespace sph::bench {

// One case's measurements, one per thread count in the order given.
struct CaseResult {
  const BenchCase* bench_case = nullptr;
  std::vector<CaseRun> runs;
};

// About three significant digits, never in exponent form; with dash_for_zero, "-" under
// 0.5 us (a phase that did not run: what it shows then is the cost of reading the clock).
std::string ms_text(double ms, bool dash_for_zero = false);
// A Markdown table with its columns padded to line up: the first column (names) and those
// `left` marks (text) to the left, the others (numbers) to the right.
std::string markdown_table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                           const std::vector<bool>& left = {});

// The run the speed-ups are relative to: 1 thread if measured, else the fewest threads.
const CaseRun& speedup_base(const CaseResult& r);
// The base run's median over this run's (0 where the run has no median).
double speedup(const CaseResult& r, const CaseRun& run);

// CPU model (/proc/cpuinfo), logical CPUs, how idle OpenMP threads wait (OMP_WAIT_POLICY as
// set, and openmp_wait_setting()) and the load average now.
nlohmann::json machine_info();

// One line for the top of the table: the machine and the build.
std::string machine_line(const nlohmann::json& machine);

// A Markdown table, one row per case and thread count, columns padded to line up.
std::string format_table(const std::vector<CaseResult>& results);

// Where the bytes per particle go: one row per array name (System::memory_usage) and one
// column per case (its run with the most threads), in bytes per particle; then their sum,
// and the peak resident growth the main table shows. Arrays under 0.5 bytes per particle in
// every case are left out.
std::string format_memory_table(const std::vector<CaseResult>& results);

// What the table adds up to, where its cases ran: what tearing adds to the step
// (kTearingOnCase against kTearingOffCase, medians) and to each phase's mean, how far the
// sweep's cost per particle-step spreads, and the smallest and largest speed-up, per thread
// count.
struct Summary {
  struct Tearing {
    int threads;
    double on_ms, off_ms, added;  // added = on / off - 1
    // Where the difference goes: the mean steps' (with rebuilds) and each phase's mean, with
    // tearing less without.
    double mean_added_ms;
    PhaseMs phases_added_ms;
  };
  struct Sweep {
    int threads;
    double min_ns, max_ns, ratio;  // ns per particle-step over the sweep's points (two at least)
  };
  struct Speedup {
    int threads;
    double min, max;
    std::string min_case, max_case;
  };
  std::vector<Tearing> tearing;
  std::vector<Sweep> sweep;
  std::vector<Speedup> speedup;  // the thread counts other than each case's base
};
Summary summarise(const std::vector<CaseResult>& results);
// The summary in sentences, one per line (nothing where no line applies).
std::string format_summary(const Summary& summary);

// The --json document: machine, build (as summary.json), date, options, every case and the
// summary.
nlohmann::json bench_json(const std::vector<CaseResult>& results, const nlohmann::json& machine,
                          const nlohmann::json& options);

}  // namespace sph::bench
