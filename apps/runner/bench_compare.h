// `sph bench --compare FILE`: this run (or, with --from, another file) against an earlier
// --json document, case by case and thread count by thread count: the median steps, their
// ratio, and whether the change is larger than the runs' own spread.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace sph::bench {

struct Comparison {
  enum class Verdict { kFaster, kSlower, kWithinSpread };
  struct Row {
    std::string name;
    int threads = 0;
    double before_ms = 0, after_ms = 0;  // medians
    double ratio = 0;                    // after / before
    // Faster or slower only where the two runs' quartile ranges (p25 to p75) do not overlap:
    // a change smaller than a run's own step-to-step spread is not told apart from noise.
    Verdict verdict = Verdict::kWithinSpread;
  };
  std::vector<Row> rows;                       // in the order of `after`
  std::vector<std::string> only_before, only_after;  // "case (N threads)"
  std::vector<std::string> warnings;  // machines, wait settings, steps or case sizes that differ
};

// A --json document from `path`; InputError, naming `option`, when it cannot be read, is not
// JSON or holds no list of cases.
nlohmann::json read_bench_document(const std::string& path, const std::string& option);

// Throws what compare() would for `document` (a run without its threads, median or
// quartiles), so that a bad file is refused before anything is measured.
void check_comparable(const nlohmann::json& document, const std::string& label);

// `before` and `after` are --json documents, named by their labels ("/tmp/old.json", "this
// run"); InputError, naming the label and the field, where a run lacks its threads, median
// or quartiles.
Comparison compare(const nlohmann::json& before, const nlohmann::json& after, const std::string& before_label,
                   const std::string& after_label);

// The comparison as a Markdown table under a line saying what is compared, then the runs
// found in one document only and the warnings.
std::string format_comparison(const Comparison& comparison, const std::string& before_label,
                              const std::string& after_label);

}  // namespace sph::bench
