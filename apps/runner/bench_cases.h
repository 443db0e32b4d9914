// The fixed cases of `sph bench` (docs/performance.md): scenes at fixed sizes, each a scene
// file of this source tree plus edits, so a case always builds the same particles.
#pragma once

#include <string>
#include <vector>

#include "common/scene.h"

namespace sph::bench {

struct BenchCase {
  std::string name;                    // e.g. "dam_break/16k"; what --cases matches
  std::string scene;                   // scene file, relative to the source tree
  std::vector<std::string> remove;     // dotted paths of keys removed before the overrides
  std::vector<std::string> overrides;  // --set style KEY=VALUE, applied in order
  long particles = 0;                  // what the scene must build (checked)
  long warmup_steps = 0;               // untimed steps first (past the start and the first reorder)
  long timed_steps = 0;                // default number of timed steps
  bool in_quick = false;               // part of the --quick subset
  bool scaling_sweep = false;          // a point of the 10k to 1M sweep (not a fixed case)
};

// The Figure 1 analogue with tearing and without: the pair whose ratio is tearing's cost.
inline constexpr const char* kTearingOnCase = "stylised_tear/24k/on";
inline constexpr const char* kTearingOffCase = "stylised_tear/24k/off";

// Every case, in the order they run and are reported.
const std::vector<BenchCase>& bench_cases();

// Warm-up and timed steps of every case under --quick.
constexpr long kQuickWarmupSteps = 2;
constexpr long kQuickTimedSteps = 5;

// The case's scene with its removals and overrides, validated: `root` is the source tree the
// scene paths are relative to. Throws InputError on bad input.
Scene load_case_scene(const BenchCase& c, const std::string& root);

}  // namespace sph::bench
