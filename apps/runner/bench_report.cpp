#include "runner/bench_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "runner/openmp_wait.h"
#include "runner/version.h"

namespace sph::bench {

namespace {

double ns_per_particle_step(const CaseRun& run) {
  return run.particles > 0 ? run.step_ms.median * 1e6 / static_cast<double>(run.particles) : 0;
}

double bytes_per_particle(const CaseRun& run) {
  return run.particles > 0 ? run.peak_bytes / static_cast<double>(run.particles) : 0;
}

// 1234567 -> "1,234,567".
std::string count_text(double value) {
  const std::string digits = std::to_string(static_cast<long long>(value + 0.5));
  std::string text;
  for (std::size_t k = 0; k < digits.size(); ++k) {
    if (k > 0 && (digits.size() - k) % 3 == 0) text += ',';
    text += digits[k];
  }
  return text;
}

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  in >> a >> b >> c;
  char s[64];
  std::snprintf(s, sizeof s, "%.2f %.2f %.2f", a, b, c);
  return s;
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm t{};
  gmtime_r(&now, &t);
  char s[32];
  std::strftime(s, sizeof s, "%Y-%m-%dT%H:%M:%SZ", &t);
  return s;
}

// "N x M": N of the timed steps rebuilt the neighbour candidates, taking M ms each on average
// ("-" without lists or rebuilds).
std::string rebuilds_text(const CaseRun& run) {
  if (run.rebuild_steps == 0) return "-";
  return std::to_string(run.rebuild_steps) + " x " + ms_text(run.rebuild_step_ms_mean);
}

}  // namespace

std::string ms_text(double ms, bool dash_for_zero) {
  if (dash_for_zero && ms < 0.0005) return "-";
  char s[32];
  if (ms >= 100)
    std::snprintf(s, sizeof s, "%.0f", ms);
  else if (ms >= 10)
    std::snprintf(s, sizeof s, "%.1f", ms);
  else if (ms >= 1)
    std::snprintf(s, sizeof s, "%.2f", ms);
  else
    std::snprintf(s, sizeof s, "%.3f", ms);
  return s;
}

std::string markdown_table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                           const std::vector<bool>& left) {
  auto is_left = [&](std::size_t c) { return c == 0 || (c < left.size() && left[c]); };
  std::vector<std::size_t> width(header.size());
  for (std::size_t c = 0; c < header.size(); ++c) {
    width[c] = header[c].size();
    for (const auto& row : rows) width[c] = std::max(width[c], row[c].size());
  }
  std::ostringstream out;
  auto line = [&](const std::vector<std::string>& cells) {
    out << "|";
    for (std::size_t c = 0; c < cells.size(); ++c) {
      // Text left, numbers right, as they read best.
      const std::string pad(width[c] - cells[c].size(), ' ');
      out << ' ' << (is_left(c) ? cells[c] + pad : pad + cells[c]) << " |";
    }
    out << "\n";
  };
  line(header);
  out << "|";
  for (std::size_t c = 0; c < header.size(); ++c)  // ":--" left-aligns the names and text, "--:" the numbers right
    out << (is_left(c) ? ":" : "") << std::string(width[c] + 1, '-') << (is_left(c) ? "" : ":") << "|";
  out << "\n";
  for (const auto& row : rows) line(row);
  return out.str();
}

const CaseRun& speedup_base(const CaseResult& r) {
  const auto one = std::find_if(r.runs.begin(), r.runs.end(), [](const CaseRun& run) { return run.threads == 1; });
  if (one != r.runs.end()) return *one;
  return *std::min_element(r.runs.begin(), r.runs.end(),
                           [](const CaseRun& a, const CaseRun& b) { return a.threads < b.threads; });
}

double speedup(const CaseResult& r, const CaseRun& run) {
  return run.step_ms.median > 0 ? speedup_base(r).step_ms.median / run.step_ms.median : 0.0;
}

nlohmann::json machine_info() {
  std::string cpu = "unknown", family, model;
  long logical = 0;
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  // The value after "key<tabs>: ", when the line holds exactly that key.
  auto value_of = [&](const char* key, std::string& out) {
    const auto colon = line.find(':');
    if (!out.empty() || colon == std::string::npos || line.rfind(key, 0) != 0) return;
    if (line.find_first_not_of(" \t", std::string(key).size()) != colon) return;  // a longer key
    const auto start = line.find_first_not_of(' ', colon + 1);
    if (start != std::string::npos) out = line.substr(start);
  };
  std::string name;
  while (std::getline(in, line)) {
    if (line.rfind("processor", 0) == 0) ++logical;
    value_of("model name", name);
    value_of("cpu family", family);
    value_of("model", model);
  }
  if (!name.empty()) cpu = name;
  // Hosts that call themselves the same ("AMD EPYC") differ in speed by 1.5x and more here:
  // the family and model tell them apart.
  if (!family.empty() && !model.empty()) cpu += " (family " + family + ", model " + model + ")";
  if (logical == 0) logical = static_cast<long>(std::thread::hardware_concurrency());
  const char* wait_policy = std::getenv("OMP_WAIT_POLICY");
  return {{"cpu", cpu},
          {"logical_cpus", logical},
          {"omp_wait_policy", wait_policy ? wait_policy : "(unset)"},
          {"openmp_wait", openmp_wait_setting()},
          {"load_average", load_average()}};
}

std::string machine_line(const nlohmann::json& machine) {
  const nlohmann::json build = build_info();
  return machine["cpu"].get<std::string>() + ", " + std::to_string(machine["logical_cpus"].get<long>()) +
         " logical CPUs, load " + machine["load_average"].get<std::string>() + ", " +
         machine["openmp_wait"].get<std::string>() + "; sph " + build["version"].get<std::string>() + " (commit " +
         build["commit"].get<std::string>() + ", " + build["build_type"].get<std::string>() + ")";
}

std::string format_table(const std::vector<CaseResult>& results) {
  const std::vector<std::string> header = {"case",      "particles", "threads",  "ms/step",    "p25-p75",
                                           "min-max",   "rebuilds",  "ns/p-step", "hash",       "density",
                                           "state",     "topology",  "forces",    "integrate",  "emit",
                                           "B/particle", "speed-up"};
  std::vector<std::vector<std::string>> rows;
  for (const CaseResult& r : results) {
    const CaseRun& base = speedup_base(r);
    for (const CaseRun& run : r.runs) {
      const StepSpread& s = run.step_ms;
      const PhaseMs& p = run.phase_ms;
      char speedup_text[32] = "-";
      if (&run != &base && s.median > 0) std::snprintf(speedup_text, sizeof speedup_text, "%.2fx", speedup(r, run));
      rows.push_back({r.bench_case->name, count_text(static_cast<double>(run.particles)), std::to_string(run.threads),
                      ms_text(s.median), ms_text(s.p25) + "-" + ms_text(s.p75), ms_text(s.min) + "-" + ms_text(s.max),
                      rebuilds_text(run), count_text(ns_per_particle_step(run)), ms_text(p.hash, true),
                      ms_text(p.density, true), ms_text(p.state, true), ms_text(p.topology, true),
                      ms_text(p.forces, true), ms_text(p.integrate, true), ms_text(p.emit, true),
                      count_text(bytes_per_particle(run)), speedup_text});
    }
  }
  return markdown_table(header, rows);
}

std::string format_memory_table(const std::vector<CaseResult>& results) {
  std::vector<std::string> header = {"array (bytes per particle)"};
  std::vector<const CaseRun*> runs;
  std::map<std::string, std::vector<double>> per_particle;  // name -> one value per case
  for (const CaseResult& r : results) {
    const CaseRun& run = *std::max_element(r.runs.begin(), r.runs.end(),
                                           [](const CaseRun& a, const CaseRun& b) { return a.threads < b.threads; });
    header.push_back(r.bench_case->name + " (" + std::to_string(run.threads) + "t)");
    for (const auto& [name, bytes] : run.held_bytes) {
      std::vector<double>& row = per_particle[name];
      row.resize(results.size(), 0.0);
      row[runs.size()] = run.particles > 0 ? bytes / static_cast<double>(run.particles) : 0;
    }
    runs.push_back(&run);
  }
  std::vector<std::vector<std::string>> rows;
  for (auto& [name, values] : per_particle) {
    values.resize(runs.size(), 0.0);
    if (*std::max_element(values.begin(), values.end()) < 0.5) continue;
    std::vector<std::string> row = {name};
    for (std::size_t c = 0; c < values.size(); ++c) row.push_back(values[c] < 0.5 ? "-" : count_text(values[c]));
    rows.push_back(row);
  }
  std::vector<std::string> total = {"all arrays"}, peak = {"peak resident growth"};
  for (std::size_t c = 0; c < runs.size(); ++c) {
    double all = 0;
    for (const auto& [name, values] : per_particle) all += values[c];
    total.push_back(count_text(all));
    peak.push_back(count_text(bytes_per_particle(*runs[c])));
  }
  rows.push_back(total);
  rows.push_back(peak);
  return markdown_table(header, rows);
}

Summary summarise(const std::vector<CaseResult>& results) {
  Summary out;
  const CaseResult *on = nullptr, *off = nullptr;
  for (const CaseResult& r : results) {
    if (r.bench_case->name == kTearingOnCase) on = &r;
    if (r.bench_case->name == kTearingOffCase) off = &r;
  }
  if (on && off)
    for (const CaseRun& a : on->runs)
      for (const CaseRun& b : off->runs)
        if (a.threads == b.threads && b.step_ms.median > 0) {
          const double with = a.step_ms.median, without = b.step_ms.median;
          out.tearing.push_back({a.threads, with, without, with / without - 1, a.step_ms.mean - b.step_ms.mean,
                                 a.phase_ms - b.phase_ms});
        }
  // Per thread count, in the order first met.
  std::vector<int> threads;
  for (const CaseResult& r : results)
    for (const CaseRun& run : r.runs)
      if (std::find(threads.begin(), threads.end(), run.threads) == threads.end()) threads.push_back(run.threads);
  for (int t : threads) {
    std::vector<double> ns;
    Summary::Speedup extremes{t, 0, 0, "", ""};
    for (const CaseResult& r : results) {
      const CaseRun& base = speedup_base(r);
      for (const CaseRun& run : r.runs) {
        if (run.threads != t) continue;
        if (r.bench_case->scaling_sweep) ns.push_back(ns_per_particle_step(run));
        if (&run == &base || !(run.step_ms.median > 0)) continue;
        const double x = speedup(r, run);
        if (extremes.min_case.empty() || x < extremes.min) extremes.min = x, extremes.min_case = r.bench_case->name;
        if (extremes.max_case.empty() || x > extremes.max) extremes.max = x, extremes.max_case = r.bench_case->name;
      }
    }
    if (ns.size() >= 2) {
      const auto [lo, hi] = std::minmax_element(ns.begin(), ns.end());
      if (*lo > 0) out.sweep.push_back({t, *lo, *hi, *hi / *lo});
    }
    if (!extremes.min_case.empty()) out.speedup.push_back(extremes);
  }
  return out;
}

namespace {
// "With tearing the mean step (rebuild steps included) changes by +1.53 ms: forces +0.44,
// hash +0.40, ... (the phases' means)": the phases largest first, those under 5 us left out
// (the clock's noise).
std::string phases_added_text(const Summary::Tearing& t) {
  const PhaseMs& d = t.phases_added_ms;
  std::vector<std::pair<double, const char*>> phases = {
      {d.forces, "forces"},     {d.hash, "hash"},           {d.state, "state"}, {d.topology, "topology"},
      {d.density, "density"}, {d.integrate, "integrate"}, {d.emit, "emit"}};
  std::stable_sort(phases.begin(), phases.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  char part[96];
  std::snprintf(part, sizeof part, "With tearing the mean step (rebuild steps included) changes by %+.2f ms:",
                t.mean_added_ms);
  std::string out = part;
  const char* separator = " ";
  for (const auto& [ms, name] : phases) {
    if (std::abs(ms) < 0.005) continue;
    std::snprintf(part, sizeof part, "%s%s %+.2f", separator, name, ms);
    out += part;
    separator = ", ";
  }
  return out + " (the phases' means).";
}
}  // namespace

std::string format_summary(const Summary& summary) {
  std::string out;
  char line[256];
  auto threads_text = [](int t) { return std::to_string(t) + (t == 1 ? " thread" : " threads"); };
  for (const Summary::Tearing& t : summary.tearing) {
    std::snprintf(line, sizeof line,
                  "Tearing adds %.0f%% to the step at %s (%s %s ms against %s ms without; medians).\n", 100 * t.added,
                  threads_text(t.threads).c_str(), kTearingOnCase, ms_text(t.on_ms).c_str(), ms_text(t.off_ms).c_str());
    out += line;
    out += phases_added_text(t) + "\n";
  }
  for (const Summary::Sweep& s : summary.sweep) {
    std::snprintf(line, sizeof line, "The sweep at %s: %.0f to %.0f ns per particle-step (%.2fx).\n",
                  threads_text(s.threads).c_str(), s.min_ns, s.max_ns, s.ratio);
    out += line;
  }
  for (const Summary::Speedup& s : summary.speedup) {
    std::snprintf(line, sizeof line, "Speed-up at %s: %.2fx (%s) to %.2fx (%s).\n", threads_text(s.threads).c_str(),
                  s.min, s.min_case.c_str(), s.max, s.max_case.c_str());
    out += line;
  }
  return out;
}

nlohmann::json bench_json(const std::vector<CaseResult>& results, const nlohmann::json& machine,
                          const nlohmann::json& options) {
  nlohmann::json cases = nlohmann::json::array();
  for (const CaseResult& r : results) {
    const BenchCase& c = *r.bench_case;
    const CaseRun& base = speedup_base(r);
    nlohmann::json runs = nlohmann::json::array();
    for (const CaseRun& run : r.runs) {
      const StepSpread& s = run.step_ms;
      runs.push_back({{"threads", run.threads},
                      {"ms_per_step", s.median},
                      {"ms_per_step_mean", s.mean},
                      {"spread_ms", {{"min", s.min}, {"p10", s.p10}, {"p25", s.p25}, {"p75", s.p75}, {"p90", s.p90},
                                     {"max", s.max}}},
                      {"ns_per_particle_step", ns_per_particle_step(run)},
                      {"phase_ms_per_step", run.phase_ms},
                      {"rebuild_steps", run.rebuild_steps},
                      {"rebuild_step_ms_mean", run.rebuild_step_ms_mean},
                      {"no_rebuild_step_ms_mean", run.no_rebuild_step_ms_mean},
                      // The mean step less its phases: the step's own bookkeeping and timer reads.
                      {"other_ms_per_step", s.mean - run.phase_ms.sum()},
                      {"peak_bytes", run.peak_bytes},
                      {"bytes_per_particle", bytes_per_particle(run)},
                      {"resident_bytes", run.resident_bytes},
                      {"held_bytes", run.held_bytes},
                      {"resident_bytes_per_particle",
                       run.particles > 0 ? run.resident_bytes / static_cast<double>(run.particles) : 0.0},
                      {"build_s", run.build_s},
                      {"load_average", run.load_average},
                      {"speedup", speedup(r, run)}});
    }
    const CaseRun& first = r.runs.front();
    nlohmann::json particles = {{"total", first.particles}};
    for (const auto& [material, n] : first.particles_by_material) particles[material] = n;
    cases.push_back({{"name", c.name},
                     {"scene", c.scene},
                     {"remove", c.remove},
                     {"overrides", c.overrides},
                     {"particles", particles},
                     {"warmup_steps", first.warmup_steps},
                     {"timed_steps", first.timed_steps},
                     {"speedup_base_threads", base.threads},
                     {"scaling_sweep", c.scaling_sweep},
                     {"runs", runs}});
  }
  nlohmann::json end_machine = machine;
  end_machine["load_average_end"] = load_average();
  const Summary summary = summarise(results);
  nlohmann::json tearing = nlohmann::json::array(), sweep = nlohmann::json::array(), speedup = nlohmann::json::array();
  for (const auto& t : summary.tearing)
    tearing.push_back({{"threads", t.threads},
                       {"on_ms", t.on_ms},
                       {"off_ms", t.off_ms},
                       {"added", t.added},
                       {"mean_added_ms", t.mean_added_ms},
                       {"phases_added_ms", t.phases_added_ms}});
  for (const auto& w : summary.sweep)
    sweep.push_back({{"threads", w.threads}, {"min_ns", w.min_ns}, {"max_ns", w.max_ns}, {"ratio", w.ratio}});
  for (const auto& x : summary.speedup)
    speedup.push_back({{"threads", x.threads}, {"min", x.min}, {"min_case", x.min_case}, {"max", x.max},
                       {"max_case", x.max_case}});
  return {{"machine", end_machine},
          {"version", build_info()},
          {"date", utc_now()},
          {"options", options},
          {"cases", cases},
          {"summary", {{"tearing", tearing}, {"sweep", sweep}, {"speedup", speedup}}}};
}

}  // namespace sph::bench
