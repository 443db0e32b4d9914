// The three experiments of the speed/accuracy trade study (`sph study`, issue 7): each runs a
// shipped scene at one setting of the knobs users trade (particle spacing, the adaptive step's
// Courant number, the elastic neighbour cap, the fluid's precision) and returns its error
// against a reference and its cost.
#pragma once

#include <string>
#include <vector>

#include "common/types.h"

namespace sph::study {

// The knobs of one point of the study.
struct Setting {
  Real spacing_factor = 1;  // the scene's particle spacing (and h, radii) times this
  Real courant = 0.4;       // C of the adaptive step (solver.dt_policy "adaptive")
  int neighbour_cap = -1;   // elastic nearest-N cap: -1 the scene's, 0 all within the support
  Real kernel_support = 0;  // elastic kernel support in spacings: 0 the scene's
  bool single_precision = false;  // the fluid's force sum in floats (solver.fluid_precision)
  // A quality preset (common/quality.h): when set, it alone chooses the spacing scale, the
  // step policy, the fluid's precision and the elastic cap (the knobs above stay at their
  // defaults).
  std::string quality;
};

struct Outcome {
  bool stable = true;       // finite, bounded state and the measurement possible
  long particles = 0, steps = 0;
  Real sim_time = 0;        // s
  Real wall_s = 0;          // stepping only (building excluded)
  Real error = 0;           // in `error_unit`
  std::string error_unit;   // "%" or "degrees"
  std::vector<Real> samples;  // what the error was taken from (front positions, ...)
  std::string detail;       // one line: the measured quantity against its reference
  Real ms_per_sim_second() const { return sim_time > 0 ? 1000 * wall_s / sim_time : 0; }
};

// (a) scenes/elastic/cantilever.json released under gravity for 0.3 s: the static tip
// deflection fitted from its first-mode swing against Euler-Bernoulli (error in %).
// spacing_factor 1 is 6 particles across the 5 cm section.
Outcome run_cantilever(const std::string& source_dir, const Setting& s);

// (b) scenes/validation/dam_break_martin_moyce.json: the surge front Z = x / a at
// T = t sqrt(2 g / a) = 1.219, 1.997, 2.547, against Martin & Moyce 1952 (mean relative error in
// %); `samples` holds the three Z, for the self-convergence error against the finest run.
Outcome run_dam_break(const std::string& source_dir, const Setting& s);
// Mean relative difference (%) of two runs' fronts.
Real front_difference(const Outcome& run, const Outcome& reference);

// (c) scenes/tearing/fibre_peel_fine.json, peeled slowly with fibres at 45 degrees and
// beta = 0: the angle (degrees) between the crack direction and the fibres.
Outcome run_fibre_sheet(const std::string& source_dir, const Setting& s);

}  // namespace sph::study
