#include "charts/bench_charts.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <stdexcept>

namespace sph::charts {
namespace {

// The phases of PhaseMs (runner/bench_measure.h), in the order of a step, and the
// bookkeeping around them.
struct Phase {
  const char* key;
  plot::Colour colour;
};
constexpr Phase kPhases[] = {{"hash", {140, 105, 75}},      {"density", {60, 140, 210}}, {"state", {235, 150, 40}},
                             {"topology", {200, 55, 55}},  {"forces", {70, 170, 90}},   {"integrate", {150, 100, 190}},
                             {"emit", {225, 200, 60}}};
constexpr plot::Colour kOther{215, 215, 215};

const nlohmann::json& field(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key))
    throw std::invalid_argument("bench document: " + where + " has no \"" + key + "\"");
  return j.at(key);
}

double number(const nlohmann::json& j, const char* key, const std::string& where) {
  const nlohmann::json& v = field(j, key, where);
  if (!v.is_number()) throw std::invalid_argument("bench document: " + where + "'s \"" + key + "\" is not a number");
  return v.get<double>();
}

const nlohmann::json& cases_of(const nlohmann::json& bench) {
  const nlohmann::json& cases = field(bench, "cases", "the document");
  if (!cases.is_array()) throw std::invalid_argument("bench document: \"cases\" is not a list");
  return cases;
}

std::string case_name(const nlohmann::json& c) {
  const nlohmann::json& name = field(c, "name", "a case");
  if (!name.is_string()) throw std::invalid_argument("bench document: a case's \"name\" is not a string");
  return name.get<std::string>();
}

const nlohmann::json& runs_of(const nlohmann::json& c, const std::string& name) {
  const nlohmann::json& runs = field(c, "runs", name);
  if (!runs.is_array()) throw std::invalid_argument("bench document: " + name + "'s \"runs\" is not a list");
  return runs;
}

// The case's particle count ("particles": {"total": N, ...}).
double particles_of(const nlohmann::json& c, const std::string& name) {
  const double total = number(field(c, "particles", name), "total", name + "'s particles");
  if (!(total > 0)) throw std::invalid_argument("bench document: " + name + " has no particles");
  return total;
}

// The case's run with the most threads (nullptr: none).
const nlohmann::json* widest_run(const nlohmann::json& c, const std::string& name) {
  const nlohmann::json* widest = nullptr;
  for (const nlohmann::json& run : runs_of(c, name))
    if (!widest || number(run, "threads", name) > number(*widest, "threads", name)) widest = &run;
  return widest;
}

// 3160.4 -> "3,160".
std::string thousands(double v) {
  std::string digits = std::to_string(static_cast<long long>(std::llround(v)));
  for (int at = static_cast<int>(digits.size()) - 3; at > 0; at -= 3) digits.insert(static_cast<std::size_t>(at), ",");
  return digits;
}

std::string threads_text(long threads) { return std::to_string(threads) + (threads == 1 ? " thread" : " threads"); }

std::string title_of(const nlohmann::json& bench, const std::string& what) {
  std::string title = "sph bench: " + what;
  if (bench.contains("machine") && bench["machine"].contains("cpu") && bench["machine"]["cpu"].is_string())
    title += "; " + bench["machine"]["cpu"].get<std::string>();
  if (bench.contains("date") && bench["date"].is_string()) title += ", " + bench["date"].get<std::string>();
  return title;
}

}  // namespace

bool is_scaling_sweep(const nlohmann::json& bench_case) {
  if (bench_case.contains("scaling_sweep") && bench_case["scaling_sweep"].is_boolean())
    return bench_case["scaling_sweep"].get<bool>();
  return case_name(bench_case).rfind("dam_break_scaling/", 0) == 0;
}

plot::StackedBarChart phase_chart(const nlohmann::json& bench) {
  plot::StackedBarChart chart;
  chart.title = title_of(bench, "where each case's step goes (mean step, by phase)");
  chart.x_label = "ns per particle-step (phase means; the mark: the median step; beside it, ms per step and speed-up)";
  for (const Phase& p : kPhases) chart.segments.push_back(p.key), chart.colours.push_back(p.colour);
  chart.segments.push_back("other");
  chart.colours.push_back(kOther);
  chart.marker_label = "median step";
  for (const nlohmann::json& c : cases_of(bench)) {
    if (is_scaling_sweep(c)) continue;
    const std::string name = case_name(c);
    bool first = true;
    const double particles = particles_of(c, name);
    // The run the speed-ups are relative to (files without the field: none is noted).
    const long base = c.contains("speedup_base_threads") && c["speedup_base_threads"].is_number()
                          ? c["speedup_base_threads"].get<long>()
                          : -1;
    for (const nlohmann::json& run : runs_of(c, name)) {
      const long threads = static_cast<long>(number(run, "threads", name));
      const std::string where = name + " at " + threads_text(threads);
      const double to_ns = 1e6 / particles;  // ms per step -> ns per particle-step
      const nlohmann::json& phases = field(run, "phase_ms_per_step", where);
      plot::StackedBar bar;
      bar.label = name + ", " + threads_text(threads);
      for (const Phase& p : kPhases) bar.values.push_back(std::max(0.0, number(phases, p.key, where)) * to_ns);
      bar.values.push_back(std::max(0.0, number(run, "other_ms_per_step", where)) * to_ns);
      const double median = number(run, "ms_per_step", where);
      bar.marker = median * to_ns;
      char note[64];
      if (threads != base && base > 0 && run.contains("speedup") && run["speedup"].is_number())
        std::snprintf(note, sizeof note, "%.3g ms (%.2fx)", median, run["speedup"].get<double>());
      else
        std::snprintf(note, sizeof note, "%.3g ms", median);
      bar.note = note;
      bar.gap_before = first;
      first = false;
      chart.bars.push_back(std::move(bar));
    }
  }
  if (chart.bars.empty()) throw std::invalid_argument("bench document: no fixed case to draw");
  return chart;
}

namespace {
// The kinds of array memory_chart gathers System::memory_usage()'s names into: the first
// whose prefix a name starts with ("" takes the rest).
struct ArrayKind {
  const char* label;
  std::vector<const char*> prefixes;
  plot::Colour colour;
};
const std::vector<ArrayKind>& array_kinds() {
  static const std::vector<ArrayKind> kinds = {
      {"particles", {"particles."}, {60, 140, 210}},
      {"Verlet candidates", {"neighbours.verlet."}, {140, 105, 75}},
      {"this step's neighbours", {"neighbours.within_h."}, {190, 150, 110}},
      {"hash", {"hash."}, {120, 120, 120}},
      {"fluid passes", {"fluid_passes."}, {70, 170, 90}},
      {"elastic, per pair", {"elastic.entry_kernel_data", "elastic.pair_forces", "elastic.pair_kernel_data",
                             "elastic.pair_lists", "elastic.pairs", "elastic.visibility"}, {235, 150, 40}},
      {"elastic, per slot", {"elastic."}, {245, 200, 120}},
      {"tearing", {"tearing."}, {200, 55, 55}},
      {"other arrays", {""}, {150, 100, 190}}};
  return kinds;
}
}  // namespace

plot::StackedBarChart memory_chart(const nlohmann::json& bench) {
  plot::StackedBarChart chart;
  chart.title = title_of(bench, "where each case's bytes per particle go (its run with the most threads)");
  chart.x_label = "bytes per particle (the arrays held at the end, by kind; the bar's end: the peak resident growth)";
  for (const ArrayKind& k : array_kinds()) chart.segments.push_back(k.label), chart.colours.push_back(k.colour);
  chart.segments.push_back("build, allocator, transients");
  chart.colours.push_back({215, 215, 215});
  for (const nlohmann::json& c : cases_of(bench)) {
    if (is_scaling_sweep(c)) continue;
    const std::string name = case_name(c);
    const double particles = particles_of(c, name);
    const nlohmann::json* widest = widest_run(c, name);
    if (!widest || !widest->contains("held_bytes")) continue;
    const long threads = static_cast<long>(number(*widest, "threads", name));
    const std::string where = name + " at " + threads_text(threads);
    const nlohmann::json& held = field(*widest, "held_bytes", where);
    if (!held.is_object())
      throw std::invalid_argument("bench document: " + where + "'s \"held_bytes\" is not an object");
    plot::StackedBar bar;
    bar.label = name + ", " + threads_text(threads);
    bar.values.assign(array_kinds().size() + 1, 0);
    double arrays = 0;
    for (const auto& [array, bytes] : held.items()) {
      if (!bytes.is_number() || !(bytes.get<double>() >= 0))
        throw std::invalid_argument("bench document: " + where + "'s held bytes of " + array + " are not a size");
      std::size_t k = 0;
      while (k + 1 < array_kinds().size()) {
        bool match = false;
        for (const char* prefix : array_kinds()[k].prefixes) match = match || array.rfind(prefix, 0) == 0;
        if (match) break;
        ++k;
      }
      bar.values[k] += bytes.get<double>() / particles;
      arrays += bytes.get<double>() / particles;
    }
    const double peak = number(*widest, "bytes_per_particle", where);
    bar.values.back() = std::max(0.0, peak - arrays);
    bar.note = thousands(std::max(peak, arrays)) + " B";
    chart.bars.push_back(std::move(bar));
  }
  if (chart.bars.empty()) throw std::invalid_argument("bench document: no fixed case with its arrays' bytes to draw");
  return chart;
}

plot::ScatterPlot scaling_chart(const nlohmann::json& bench) {
  plot::ScatterPlot chart;
  chart.title = title_of(bench, "the scaling sweep (median step)");
  chart.x_label = "particles";
  chart.y_label = "ns per particle-step";
  chart.log_x = true;
  chart.log_y = false;
  std::map<long, plot::Series> by_threads;  // in ascending thread count
  for (const nlohmann::json& c : cases_of(bench)) {
    if (!is_scaling_sweep(c)) continue;
    const std::string name = case_name(c);
    const double particles = particles_of(c, name);
    for (const nlohmann::json& run : runs_of(c, name)) {
      const long threads = static_cast<long>(number(run, "threads", name));
      const std::string where = name + " at " + threads_text(threads);
      plot::Series& s = by_threads[threads];
      s.x.push_back(particles);
      s.y.push_back(number(run, "ns_per_particle_step", where));
    }
  }
  // A point that draws nothing, so that the axis starts at zero and two heights compare as
  // their costs do.
  plot::Series zero;
  zero.line = zero.markers = false;
  constexpr plot::Colour kColours[] = {{200, 60, 40}, {40, 90, 200}, {40, 150, 70}, {150, 90, 180}};
  constexpr plot::Series::Marker kMarkers[] = {plot::Series::Marker::Circle, plot::Series::Marker::Square,
                                               plot::Series::Marker::Triangle, plot::Series::Marker::Cross};
  std::size_t k = 0;
  for (auto& [threads, s] : by_threads) {
    s.label = threads_text(threads);
    s.colour = kColours[k % 4];
    s.marker = kMarkers[k % 4];
    s.line = true;
    ++k;
    // The cheapest point times 1.25, across the sweep: every point under it is flat within 25%.
    double cheapest = std::numeric_limits<double>::infinity(), lo = cheapest, hi = 0;
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      if (!(std::isfinite(s.y[i]) && s.y[i] > 0)) continue;
      cheapest = std::min(cheapest, s.y[i]), lo = std::min(lo, s.x[i]), hi = std::max(hi, s.x[i]);
    }
    plot::Series limit;
    if (std::isfinite(cheapest)) {
      limit.label = s.label + ": 1.25 x its cheapest";
      for (int c = 0; c < 3; ++c) limit.colour[c] = static_cast<std::uint8_t>((s.colour[c] + 2 * 255) / 3);  // paler
      limit.x = {lo, hi};
      limit.y = {1.25 * cheapest, 1.25 * cheapest};
      limit.line = true;
      limit.markers = false;
    }
    if (zero.x.empty() && std::isfinite(lo)) zero.x = {lo}, zero.y = {0};
    chart.series.push_back(s);
    if (!limit.x.empty()) chart.series.push_back(limit);
  }
  if (!zero.x.empty()) chart.series.push_back(zero);
  return chart;
}

std::vector<std::string> write_bench_charts(const nlohmann::json& bench, const std::string& dir) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw std::invalid_argument("no such folder: " + dir);
  std::vector<std::string> written;
  bool fixed = false, held = false;
  for (const nlohmann::json& c : cases_of(bench)) {
    if (is_scaling_sweep(c)) continue;
    fixed = true;
    const nlohmann::json* widest = widest_run(c, case_name(c));  // (the run memory_chart draws)
    held = held || (widest && widest->contains("held_bytes"));
  }
  if (fixed) {
    const std::string path = (fs::path(dir) / "phases.png").string();
    plot::write_png(path, phase_chart(bench), 1100);
    written.push_back(path);
  }
  if (held) {
    const std::string path = (fs::path(dir) / "memory.png").string();
    plot::write_png(path, memory_chart(bench), 1100);
    written.push_back(path);
  }
  const plot::ScatterPlot scaling = scaling_chart(bench);
  if (!scaling.series.empty()) {
    const std::string path = (fs::path(dir) / "scaling.png").string();
    plot::write_png(path, scaling, 800, 500);
    written.push_back(path);
  }
  return written;
}

int prepare_chart_folder(const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error || !std::filesystem::is_directory(dir)) {
    std::fprintf(stderr, "sph bench: --plot: cannot make the folder %s%s%s\n", dir.c_str(), error ? ": " : "",
                 error ? error.message().c_str() : "");
    return 2;
  }
  return 0;
}

namespace {
// bad_input: the code for a document that cannot be drawn (a bad --from file: 2; the
// run's own document: 1).
int draw(const nlohmann::json& document, const std::string& dir, int bad_input, const std::string& source) {
  try {
    for (const std::string& path : write_bench_charts(document, dir)) std::printf("chart: %s\n", path.c_str());
    return 0;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "sph bench: --plot: %s%s\n", source.c_str(), e.what());
    return bad_input;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sph bench: --plot: %s\n", e.what());
    return 1;
  }
}

}  // namespace

int draw_charts(const nlohmann::json& document, const std::string& dir) { return draw(document, dir, 1, ""); }

int draw_charts_from_file(const std::string& json_path, const std::string& dir) {
  std::ifstream in(json_path);
  if (!in) {
    std::fprintf(stderr, "sph bench: --from: cannot read %s\n", json_path.c_str());
    return 2;
  }
  nlohmann::json document;
  try {
    document = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    std::fprintf(stderr, "sph bench: --from: %s is not JSON (%s)\n", json_path.c_str(), e.what());
    return 2;
  }
  return draw(document, dir, 2, json_path + ": ");
}

}  // namespace sph::charts
