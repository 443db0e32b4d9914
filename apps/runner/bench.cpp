#include "runner/bench.h"

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <regex>
#include <set>

#include "common/frame_io.h"
#include "runner/bench_cases.h"
#include "runner/bench_compare.h"
#include "runner/bench_measure.h"
#include "runner/bench_report.h"
#include "runner/run.h"

namespace fs = std::filesystem;

namespace sph {

namespace {

// "1,2" -> {1, 2}: positive, each once.
std::vector<int> parse_thread_list(const std::string& text) {
  std::vector<int> threads;
  std::set<int> seen;
  std::string::size_type start = 0;
  for (;;) {
    const auto comma = text.find(',', start);
    const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    std::size_t used = 0;
    long n = 0;
    try {
      n = std::stol(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || n < 1 || n > 1024)
      throw InputError("--threads", "expected a comma-separated list of thread counts from 1 to 1024 (\"1,2\"), got '" +
                                        text + "'");
    if (!seen.insert(static_cast<int>(n)).second)
      throw InputError("--threads", "thread count " + item + " is listed twice in '" + text + "'");
    threads.push_back(static_cast<int>(n));
    if (comma == std::string::npos) return threads;
    start = comma + 1;
  }
}

std::vector<const bench::BenchCase*> select_cases(const BenchOptions& o) {
  std::vector<const bench::BenchCase*> chosen;
  if (o.cases.empty()) {
    for (const auto& c : bench::bench_cases())
      if (!o.quick || c.in_quick) chosen.push_back(&c);
    return chosen;
  }
  std::regex pattern;
  try {
    pattern = std::regex(o.cases);
  } catch (const std::regex_error& e) {
    throw InputError("--cases", "'" + o.cases + "' is not a regular expression (" + e.what() + ")");
  }
  std::string names;
  for (const auto& c : bench::bench_cases()) {
    if (std::regex_search(c.name, pattern)) chosen.push_back(&c);
    names += (names.empty() ? "" : ", ") + c.name;
  }
  if (chosen.empty()) throw InputError("--cases", "'" + o.cases + "' matches no case; the cases are " + names);
  return chosen;
}

// The JSON file's folder must exist before hours of measuring, not after.
void check_json_path(const std::string& path) {
  if (path.empty()) return;
  const fs::path p(path);
  if (fs::is_directory(p)) throw InputError("--json", path + " is a folder");
  const fs::path folder = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(folder)) throw InputError("--json", "no such folder: " + folder.string());
}

void list_cases() {
  for (const auto& c : bench::bench_cases())
    std::printf("%-24s %9ld particles  %3ld + %3ld steps%s\n", c.name.c_str(), c.particles, c.warmup_steps,
                c.timed_steps, c.in_quick ? "  (quick)" : "");
}

// `line_open`: a progress line on standard error awaits its end (an error message starts a new line).
int run_bench(const BenchOptions& o, bool& line_open, nlohmann::json* document) {
  if (o.list) {
    list_cases();
    return kExitOk;
  }
  const std::vector<int> threads = parse_thread_list(o.threads);
  const std::vector<const bench::BenchCase*> cases = select_cases(o);
  check_json_path(o.json_path);
  const std::string root = o.root.empty() ? std::string(SPH_SOURCE_DIR) : o.root;
  if (!fs::is_directory(fs::path(root) / "scenes"))
    throw InputError("--root", root + " has no scenes/ folder (the source tree the cases' scenes come from)");
  // Read before measuring: a wrong file is told at once, not after the runs.
  nlohmann::json before;
  if (!o.compare_path.empty()) {
    before = bench::read_bench_document(o.compare_path, "--compare");
    bench::check_comparable(before, o.compare_path);
  }

  const nlohmann::json machine = bench::machine_info();
  std::vector<bench::CaseResult> results;
  const std::size_t total = cases.size() * threads.size();
  std::size_t done = 0;
  for (const bench::BenchCase* c : cases) {
    bench::CaseResult result{.bench_case = c};
    const long warmup = o.quick ? bench::kQuickWarmupSteps : c->warmup_steps;
    const long timed = o.steps ? *o.steps : o.quick ? bench::kQuickTimedSteps : c->timed_steps;
    for (int t : threads) {
      std::fprintf(stderr, "sph bench [%zu/%zu] %s, %d thread%s, %ld + %ld steps: ", ++done, total, c->name.c_str(), t,
                   t == 1 ? "" : "s", warmup, timed);
      std::fflush(stderr);
      line_open = true;
      const bench::CaseRun run = bench::measure_case(*c, root, t, warmup, timed);
      line_open = false;
      std::fprintf(stderr, "%.4g ms/step (%.4g-%.4g), %.0f B/particle, load %.2f\n", run.step_ms.median, run.step_ms.min,
                   run.step_ms.max, run.particles > 0 ? run.peak_bytes / static_cast<double>(run.particles) : 0.0,
                   run.load_average);
      result.runs.push_back(run);
    }
    results.push_back(std::move(result));
  }

  std::printf("%s\n\n%s", bench::machine_line(machine).c_str(), bench::format_table(results).c_str());
  if (const std::string summary = bench::format_summary(bench::summarise(results)); !summary.empty())
    std::printf("\n%s", summary.c_str());
  if (o.memory) std::printf("\n%s", bench::format_memory_table(results).c_str());
  if (!o.json_path.empty() || document || !o.compare_path.empty()) {
    const nlohmann::json options = {{"command", o.command_line},
                                    {"cases", o.cases},
                                    {"threads", threads},
                                    {"steps", o.steps ? nlohmann::json(*o.steps) : nlohmann::json()},
                                    {"quick", o.quick}};
    nlohmann::json j = bench::bench_json(results, machine, options);
    if (!o.json_path.empty()) io::write_file_atomically(o.json_path, j.dump(2) + "\n");
    if (!o.compare_path.empty()) {
      const bench::Comparison comparison = bench::compare(before, j, o.compare_path, "this run");
      std::printf("\n%s", bench::format_comparison(comparison, o.compare_path, "this run").c_str());
    }
    if (document) *document = std::move(j);
  }
  return kExitOk;
}

}  // namespace

int bench_command(const BenchOptions& options, nlohmann::json* document) {
  bool line_open = false;
  try {
    return run_bench(options, line_open, document);
  } catch (const std::exception& e) {
    if (line_open) std::fprintf(stderr, "\n");
    std::cerr << "sph bench: " << e.what() << "\n";
    return dynamic_cast<const InputError*>(&e) ? kExitBadInput : kExitFailure;
  }
}

int compare_command(const std::string& before_path, const std::string& after_path) {
  try {
    const nlohmann::json after = bench::read_bench_document(after_path, "--from");
    const nlohmann::json before = bench::read_bench_document(before_path, "--compare");
    std::printf("%s", bench::format_comparison(bench::compare(before, after, before_path, after_path), before_path,
                                               after_path)
                          .c_str());
    return kExitOk;
  } catch (const std::exception& e) {
    std::cerr << "sph bench: " << e.what() << "\n";
    return dynamic_cast<const InputError*>(&e) ? kExitBadInput : kExitFailure;
  }
}

}  // namespace sph
