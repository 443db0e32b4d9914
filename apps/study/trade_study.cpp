#include "study/trade_study.h"

#include <omp.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <regex>

#include "common/frame_io.h"
#include "common/quality.h"
#include "plot/scatter_plot.h"
#include "runner/version.h"

namespace sph::study {

namespace fs = std::filesystem;

namespace {

StudyPoint point(std::string experiment, std::string knob, std::string label, Setting s) {
  StudyPoint p;
  p.experiment = std::move(experiment), p.knob = std::move(knob), p.label = std::move(label), p.setting = s;
  return p;
}

std::string courant_label(Real c) {
  char text[32];
  std::snprintf(text, sizeof text, "C = %g", c);
  return text;
}

std::string across(Real n) {
  char text[32];
  std::snprintf(text, sizeof text, "%ld across", std::lround(n));
  return text;
}

}  // namespace

std::vector<StudyPoint> study_plan(bool small) {
  std::vector<StudyPoint> plan;
  // (a) The cantilever: 3, 4, 6 (the scene) and 8 particles across; C at 6 across; the cap at
  // a kernel support of 2 spacings (26 lattice neighbours: at the default 1.5 the support
  // holds 18, and every cap from 18 up is the same).
  const std::vector<Real> beam_factors = small ? std::vector<Real>{2.0, 1.5} : std::vector<Real>{2.0, 1.5, 1.0, 0.75};
  for (Real f : beam_factors)
    plan.push_back(point("cantilever", "spacing", across(6 / f), {f, 0.4, -1, 0}));
  if (!small) {
    for (Real c : {0.2, 0.8}) plan.push_back(point("cantilever", "courant", courant_label(c), {1.0, c, -1, 0}));
    for (int cap : {12, 18, 20, 26, 32, 0}) {
      char label[32];
      if (cap) std::snprintf(label, sizeof label, "cap %d (support 2)", cap);
      else std::snprintf(label, sizeof label, "all (support 2)");
      plan.push_back(point("cantilever", "neighbours", label, {1.0, 0.4, cap, 2.0}));
    }
  }
  // (b) The dam break: the lattice spacing times 2 ... 0.5 (12 to 48 particles across the
  // column; the finest is the self-convergence reference); C at the scene's spacing.
  const std::vector<Real> dam_factors =
      small ? std::vector<Real>{2.0, 1.5, 1.0} : std::vector<Real>{2.0, 1.5, 1.0, 0.75, 0.5};
  for (Real f : dam_factors)
    plan.push_back(point("dam_break", "spacing", across(24 / f), {f, 0.4, -1, 0}));
  if (!small) {
    for (Real c : {0.2, 0.8}) plan.push_back(point("dam_break", "courant", courant_label(c), {1.0, c, -1, 0}));
    // The force sum in floats (solver.fluid_precision "single") at 24 (the scene) and 32 across.
    for (Real f : {1.0, 0.75}) {
      Setting s{f, 0.4, -1, 0};
      s.single_precision = true;
      plan.push_back(point("dam_break", "precision", "single, " + across(24 / f), s));
    }
  }
  // (c) The fibre sheet: spacing 0.05, 0.025 (the scene), 0.0167, 0.0125 m; C at 0.025.
  if (!small) {
    for (Real f : {2.0, 1.0, 2.0 / 3, 0.5}) {
      char label[32];
      std::snprintf(label, sizeof label, "%.4g m", 0.025 * f);
      plan.push_back(point("fibre_sheet", "spacing", label, {f, 0.4, -1, 0}));
    }
    for (Real c : {0.2, 0.8}) plan.push_back(point("fibre_sheet", "courant", courant_label(c), {1.0, c, -1, 0}));
  }
  // The quality presets on each experiment at its scene's spacing (the preset scales it).
  if (!small)
    for (const char* experiment : {"cantilever", "dam_break", "fibre_sheet"})
      for (const QualityLevel& level : quality_levels()) {
        Setting s;
        s.quality = level.name;
        plan.push_back(point(experiment, "quality", level.name, s));
      }
  return plan;
}

void run_study(std::vector<StudyPoint>& points, const std::string& source_dir, bool progress) {
  for (std::size_t k = 0; k < points.size(); ++k) {
    StudyPoint& p = points[k];
    if (progress)
      std::fprintf(stderr, "[%zu/%zu] %s, %s ...", k + 1, points.size(), p.experiment.c_str(), p.label.c_str()),
          std::fflush(stderr);
    if (p.experiment == "cantilever") p.outcome = run_cantilever(source_dir, p.setting);
    else if (p.experiment == "dam_break") p.outcome = run_dam_break(source_dir, p.setting);
    else p.outcome = run_fibre_sheet(source_dir, p.setting);
    if (progress)
      std::fprintf(stderr, " %s, error %.3g %s, %.3g ms per simulated s (%.1f s)\n",
                   p.outcome.stable ? "ok" : "UNSTABLE", p.outcome.error, p.outcome.error_unit.c_str(),
                   p.outcome.ms_per_sim_second(), p.outcome.wall_s);
  }
  // Self-convergence: each dam break against the finest spacing that ran (converged SPH need
  // not match the experiment).
  const StudyPoint* finest = nullptr;
  for (const StudyPoint& p : points)
    if (p.experiment == "dam_break" && p.knob == "spacing" && p.outcome.stable &&
        (!finest || p.setting.spacing_factor < finest->setting.spacing_factor))
      finest = &p;
  if (finest)
    for (StudyPoint& p : points)
      if (p.experiment == "dam_break" && p.outcome.stable) p.error_vs_finest = front_difference(p.outcome, finest->outcome);
}

namespace {

// What the point's fluid ran in: its own knob, or what its quality preset chose.
std::string fluid_precision(const Setting& s) {
  if (const QualityLevel* level = s.quality.empty() ? nullptr : find_quality_level(s.quality))
    return level->fluid_precision;
  return s.single_precision ? "single" : "double";
}

nlohmann::json to_json(const StudyPoint& p) {
  const Outcome& o = p.outcome;
  nlohmann::json j = {
      {"experiment", p.experiment},
      {"knob", p.knob},
      {"label", p.label},
      {"spacing_factor", p.setting.spacing_factor},
      {"courant", p.setting.courant},
      {"neighbour_cap", p.setting.neighbour_cap},
      {"kernel_support", p.setting.kernel_support},
      {"fluid_precision", fluid_precision(p.setting)},
      {"quality", p.setting.quality},
      {"stable", o.stable},
      {"particles", o.particles},
      {"steps", o.steps},
      {"sim_time", o.sim_time},
      {"wall_s", o.wall_s},
      {"ms_per_sim_second", o.ms_per_sim_second()},
      {"mean_dt", o.steps ? o.sim_time / o.steps : 0.0},
      {"error", o.stable ? nlohmann::json(o.error) : nlohmann::json()},
      {"error_unit", o.error_unit},
      {"detail", o.detail},
  };
  if (!std::isnan(p.error_vs_finest)) j["error_vs_finest"] = p.error_vs_finest;
  return j;
}

std::string markdown_table(const std::vector<StudyPoint>& points) {
  std::string out =
      "| experiment | knob | setting | particles | steps | mean dt (s) | error | vs finest | ms / simulated s | measured |\n"
      "|---|---|---|---|---|---|---|---|---|---|\n";
  char row[640];
  for (const StudyPoint& p : points) {
    const Outcome& o = p.outcome;
    char error[48], finest[32];
    if (o.stable) std::snprintf(error, sizeof error, "%.3g %s", o.error, o.error_unit == "%" ? "%" : "deg");
    else std::snprintf(error, sizeof error, "unstable");
    finest[0] = '\0';
    if (!std::isnan(p.error_vs_finest)) std::snprintf(finest, sizeof finest, "%.3g %%", p.error_vs_finest);
    std::snprintf(row, sizeof row, "| %s | %s | %s | %ld | %ld | %.3g | %s | %s | %.4g | %s |\n", p.experiment.c_str(),
                  p.knob.c_str(), p.label.c_str(), o.particles, o.steps, o.steps ? o.sim_time / o.steps : 0.0, error,
                  finest, o.ms_per_sim_second(), o.detail.c_str());
    out += row;
  }
  return out;
}

// The error a point is plotted and ranked by: the dam break's against the finest run (the
// numerical trade; its error against the experiment does not converge to 0), else its own.
Real plotted_error(const StudyPoint& p) {
  if (!p.outcome.stable) return NAN;
  return p.experiment == "dam_break" ? p.error_vs_finest : p.outcome.error;
}

// Error against cost, one series per experiment with its Pareto front as a line. Points of
// zero error (the finest dam break, the reference) cannot sit on the log axes.
void write_pareto_plot(const std::vector<StudyPoint>& points, const fs::path& file) {
  struct Style {
    const char* experiment;
    const char* label;
    std::array<std::uint8_t, 3> colour;
    plot::Series::Marker marker;
  };
  const Style styles[] = {
      {"cantilever", "cantilever: deflection vs beam theory (%)", {200, 60, 40}, plot::Series::Marker::Circle},
      {"dam_break", "dam break: front vs finest run (%)", {40, 90, 200}, plot::Series::Marker::Square},
      {"fibre_sheet", "fibre sheet: crack vs fibres (degrees)", {40, 150, 60}, plot::Series::Marker::Triangle},
  };
  plot::ScatterPlot chart;
  chart.title = "Speed/accuracy trade study (sph study)";
  chart.x_label = "cost: ms of wall time per simulated second";
  chart.y_label = "error";
  for (const Style& style : styles) {
    plot::Series cloud;
    cloud.label = style.label, cloud.colour = style.colour, cloud.marker = style.marker;
    for (const StudyPoint& p : points) {
      const Real e = plotted_error(p);
      if (p.experiment != style.experiment || !(e > 0)) continue;
      cloud.x.push_back(p.outcome.ms_per_sim_second());
      cloud.y.push_back(e);
    }
    if (cloud.x.empty()) continue;
    plot::Series front;
    front.colour = style.colour, front.line = true, front.markers = false;
    for (std::size_t k : plot::pareto_front(cloud.x, cloud.y)) front.x.push_back(cloud.x[k]), front.y.push_back(cloud.y[k]);
    chart.series.push_back(std::move(front));
    chart.series.push_back(std::move(cloud));
  }
  if (!chart.series.empty()) plot::write_png(file.string(), chart);
}

}  // namespace

int study_command(const StudyOptions& options) {
  std::vector<StudyPoint> plan = study_plan(options.small);
  if (!options.only.empty()) {
    std::regex only;
    try {
      only = std::regex(options.only);
    } catch (const std::regex_error& e) {
      std::cerr << "sph: --only: not a regular expression: " << options.only << "\n";
      return 2;
    }
    std::vector<StudyPoint> kept;
    for (const StudyPoint& p : plan)
      if (std::regex_search(p.experiment + " " + p.knob + " " + p.label, only)) kept.push_back(p);
    if (kept.empty()) {
      std::cerr << "sph: --only '" << options.only << "' matches none of the " << plan.size() << " points\n";
      return 2;
    }
    plan = std::move(kept);
  }
  const fs::path dir(options.out_dir);
  try {
    fs::create_directories(dir);
  } catch (const std::exception& e) {
    std::cerr << "sph: " << options.out_dir << ": cannot create the output folder (" << e.what() << ")\n";
    return 2;
  }
  if (options.threads > 0) omp_set_num_threads(options.threads);
  const auto t0 = std::chrono::steady_clock::now();
  run_study(plan, SPH_SOURCE_DIR, options.progress);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  nlohmann::json j = {{"version", build_info()}, {"threads", omp_get_max_threads()}, {"wall_s", wall}, {"points", {}}};
  for (const StudyPoint& p : plan) j["points"].push_back(to_json(p));
  const std::string table = markdown_table(plan);
  io::write_file_atomically((dir / "study.json").string(), j.dump(2) + "\n");
  io::write_file_atomically((dir / "study.md").string(), table);
  write_pareto_plot(plan, dir / "pareto.png");
  std::cout << table;
  std::printf("sph study: %zu points in %.0f s, output in %s\n", plan.size(), wall, dir.string().c_str());
  return 0;
}

}  // namespace sph::study
