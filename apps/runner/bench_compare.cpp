#include "runner/bench_compare.h"

#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <utility>

#include "common/types.h"
#include "runner/bench_report.h"

namespace sph::bench {

namespace {

struct RunFigures {
  double median = 0, p25 = 0, p75 = 0;
  long timed_steps = 0;
  long particles = 0;  // the case's (0 where the document does not say)
};

double number_at(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number())
    throw InputError(where, std::string("expected a number '") + key + "'");
  return j[key].get<double>();
}

// (case, threads) -> its figures, in the document's order.
std::vector<std::pair<std::pair<std::string, int>, RunFigures>> runs_of(const nlohmann::json& document,
                                                                        const std::string& label) {
  std::vector<std::pair<std::pair<std::string, int>, RunFigures>> out;
  const nlohmann::json& cases = document.at("cases");
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const nlohmann::json& one = cases[c];
    const std::string where = label + "cases[" + std::to_string(c) + "]";
    if (!one.is_object() || !one.contains("name") || !one["name"].is_string() || !one.contains("runs") ||
        !one["runs"].is_array())
      throw InputError(where, "expected a case with a 'name' and a list of 'runs'");
    const std::string name = one["name"].get<std::string>();
    const bool has_steps = one.contains("timed_steps") && one["timed_steps"].is_number();
    const long timed = has_steps ? one["timed_steps"].get<long>() : 0;
    const nlohmann::json* total = one.contains("particles") && one["particles"].is_object() &&
                                          one["particles"].contains("total") && one["particles"]["total"].is_number()
                                      ? &one["particles"]["total"]
                                      : nullptr;
    const long particles = total ? total->get<long>() : 0;
    for (std::size_t r = 0; r < one["runs"].size(); ++r) {
      const nlohmann::json& run = one["runs"][r];
      const std::string at = where + " (" + name + ").runs[" + std::to_string(r) + "]";
      RunFigures f;
      const int threads = static_cast<int>(number_at(run, "threads", at));
      f.median = number_at(run, "ms_per_step", at);
      if (!run.contains("spread_ms")) throw InputError(at, "expected 'spread_ms' with 'p25' and 'p75'");
      f.p25 = number_at(run["spread_ms"], "p25", at + ".spread_ms");
      f.p75 = number_at(run["spread_ms"], "p75", at + ".spread_ms");
      f.timed_steps = timed;
      f.particles = particles;
      out.push_back({{name, threads}, f});
    }
  }
  return out;
}

std::string run_label(const std::pair<std::string, int>& key) {
  return key.first + " (" + std::to_string(key.second) + (key.second == 1 ? " thread)" : " threads)");
}

std::string machine_field(const nlohmann::json& document, const char* key) {
  if (!document.contains("machine") || !document["machine"].is_object()) return "";
  const nlohmann::json& m = document["machine"];
  return m.contains(key) && m[key].is_string() ? m[key].get<std::string>() : "";
}

}  // namespace

nlohmann::json read_bench_document(const std::string& path, const std::string& option) {
  std::ifstream in(path);
  if (!in) throw InputError(option, "cannot read " + path);
  nlohmann::json document;
  try {
    document = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(option, path + " is not JSON (" + e.what() + ")");
  }
  if (!document.is_object() || !document.contains("cases") || !document["cases"].is_array())
    throw InputError(option, path + " is not an `sph bench --json` document (no list of 'cases')");
  return document;
}

void check_comparable(const nlohmann::json& document, const std::string& label) { runs_of(document, label + ": "); }

Comparison compare(const nlohmann::json& before, const nlohmann::json& after, const std::string& before_label,
                   const std::string& after_label) {
  Comparison out;
  const auto old_runs = runs_of(before, before_label + ": ");
  const auto new_runs = runs_of(after, after_label + ": ");
  std::map<std::pair<std::string, int>, RunFigures> old_by_key(old_runs.begin(), old_runs.end());
  std::set<std::pair<std::string, int>> matched;
  bool steps_differ = false;
  std::vector<std::string> resized;  // cases whose particle count changed, each once
  std::set<std::string> resized_names;
  for (const auto& [key, now] : new_runs) {
    const auto found = old_by_key.find(key);
    if (found == old_by_key.end()) {
      out.only_after.push_back(run_label(key));
      continue;
    }
    matched.insert(key);
    const RunFigures& then = found->second;
    Comparison::Row row{.name = key.first, .threads = key.second, .before_ms = then.median, .after_ms = now.median};
    row.ratio = then.median > 0 ? now.median / then.median : 0;
    if (now.p75 < then.p25)
      row.verdict = Comparison::Verdict::kFaster;
    else if (now.p25 > then.p75)
      row.verdict = Comparison::Verdict::kSlower;
    steps_differ = steps_differ || (then.timed_steps != now.timed_steps && then.timed_steps > 0 && now.timed_steps > 0);
    if (then.particles > 0 && now.particles > 0 && then.particles != now.particles &&
        resized_names.insert(key.first).second)
      resized.push_back(key.first + ": " + std::to_string(then.particles) + " particles before, " +
                        std::to_string(now.particles) + " after");
    out.rows.push_back(row);
  }
  for (const auto& [key, figures] : old_runs)
    if (!matched.count(key)) out.only_before.push_back(run_label(key));

  const std::string cpu_then = machine_field(before, "cpu"), cpu_now = machine_field(after, "cpu");
  if (cpu_then != cpu_now)
    out.warnings.push_back("The runs come from different machines (" + (cpu_then.empty() ? "unknown" : cpu_then) +
                           " before, " + (cpu_now.empty() ? "unknown" : cpu_now) +
                           " after): the ratios compare the machines as well as the code.");
  // Before stop 33 the documents recorded OMP_WAIT_POLICY alone.
  auto wait_of = [](const nlohmann::json& d) {
    const std::string wait = machine_field(d, "openmp_wait");
    if (!wait.empty()) return wait;
    const std::string policy = machine_field(d, "omp_wait_policy");
    return policy.empty() || policy == "(unset)" ? std::string("libgomp's default") : "OMP_WAIT_POLICY=" + policy;
  };
  if (wait_of(before) != wait_of(after))
    out.warnings.push_back("The runs waited differently between parallel regions (" + wait_of(before) + " before, " +
                           wait_of(after) + " after): up to 5% on the shortest steps (docs/performance.md).");
  if (steps_differ) out.warnings.push_back("Some cases timed other steps than before (--steps or --quick).");
  for (const std::string& r : resized)
    out.warnings.push_back("The case changed size (" + r + "): its ratio compares different work.");
  return out;
}

std::string format_comparison(const Comparison& comparison, const std::string& before_label,
                              const std::string& after_label) {
  std::vector<std::vector<std::string>> rows;
  int faster = 0, slower = 0;
  for (const Comparison::Row& r : comparison.rows) {
    char ratio[32];
    std::snprintf(ratio, sizeof ratio, "%.3f", r.ratio);
    const char* verdict = r.verdict == Comparison::Verdict::kFaster   ? "faster"
                          : r.verdict == Comparison::Verdict::kSlower ? "slower"
                                                                      : "within the spread";
    faster += r.verdict == Comparison::Verdict::kFaster;
    slower += r.verdict == Comparison::Verdict::kSlower;
    rows.push_back({r.name, std::to_string(r.threads), ms_text(r.before_ms), ms_text(r.after_ms), ratio, verdict});
  }
  std::string text = after_label + " against " + before_label +
                     " (median ms per step; faster or slower where the quartile ranges do not overlap):\n\n";
  if (rows.empty())
    text += "No case and thread count is in both.\n";
  else
    text += markdown_table({"case", "threads", "before", "after", "after / before", "verdict"}, rows,
                           {false, false, false, false, false, true}) +
            "\n" +
            std::to_string(faster) + " faster, " + std::to_string(slower) + " slower, " +
            std::to_string(comparison.rows.size() - faster - slower) + " within the spread.\n";
  auto list = [](const std::vector<std::string>& items) {
    std::string s;
    for (const std::string& item : items) s += (s.empty() ? "" : ", ") + item;
    return s;
  };
  if (!comparison.only_before.empty()) text += "Only in " + before_label + ": " + list(comparison.only_before) + ".\n";
  if (!comparison.only_after.empty()) text += "Only in " + after_label + ": " + list(comparison.only_after) + ".\n";
  for (const std::string& w : comparison.warnings) text += w + "\n";
  return text;
}

}  // namespace sph::bench
