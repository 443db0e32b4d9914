// `sph study`: the speed/accuracy trade study (issue 7). It sweeps particle spacing, the
// adaptive step's Courant number and the elastic neighbour cap over three experiments
// (study_cases.h), and writes each point's error and cost (ms per simulated second) as a
// table, JSON and a Pareto plot.
#pragma once

#include <string>
#include <vector>

#include "study/study_cases.h"

namespace sph::study {

struct StudyPoint {
  std::string experiment;  // "cantilever", "dam_break", "fibre_sheet"
  std::string knob;        // "spacing", "courant", "neighbours"
  std::string label;       // the setting in words: "6 across", "C = 0.8", "cap 12"
  Setting setting;
  Outcome outcome;
  Real error_vs_finest = NAN;  // dam break: the front against the finest run's (%)
};

// The points to run: `small` is the configuration the test suite runs (the cantilever at 3
// and 4 particles across, the dam break at 12, 16 and 24: about 15 s); otherwise the whole
// study.
std::vector<StudyPoint> study_plan(bool small);

struct StudyOptions {
  bool small = false;
  std::string out_dir = "out/study";
  std::string only;  // a regex on "experiment knob label"; "" all
  int threads = 0;   // 0: OpenMP default
  bool progress = true;
};

// Runs the plan, fills each outcome (and the dam break's self-convergence errors).
void run_study(std::vector<StudyPoint>& points, const std::string& source_dir, bool progress);

// Writes out_dir/study.json, out_dir/study.md and out_dir/pareto.png (error against cost,
// each experiment's Pareto front joined); returns the exit code.
int study_command(const StudyOptions& options);

}  // namespace sph::study
