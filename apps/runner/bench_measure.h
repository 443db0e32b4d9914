// One measurement of `sph bench`: a case built and stepped at one thread count, in a child
// process of its own, so its peak memory is its own and each thread count starts from a
// fresh OpenMP runtime.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "runner/bench_cases.h"

namespace sph::bench {

// Distribution of the timed steps' wall-clock times, milliseconds. Percentiles interpolate
// linearly between the sorted times, so min <= p10 <= p25 <= median <= p75 <= p90 <= max.
struct StepSpread {
  double min = 0, p10 = 0, p25 = 0, median = 0, p75 = 0, p90 = 0, max = 0, mean = 0;
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(StepSpread, min, p10, p25, median, p75, p90, max, mean)
StepSpread spread_of(std::vector<double> ms);

// System::phase_times() of the timed steps, milliseconds per step (means: unlike medians,
// they add up to at most the mean step).
struct PhaseMs {
  double hash = 0, density = 0, state = 0, topology = 0, forces = 0, integrate = 0, emit = 0;
  double sum() const { return hash + density + state + topology + forces + integrate + emit; }
  PhaseMs operator-(const PhaseMs& o) const {  // phase by phase
    return {hash - o.hash,         density - o.density, state - o.state, topology - o.topology,
            forces - o.forces,     integrate - o.integrate, emit - o.emit};
  }
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(PhaseMs, hash, density, state, topology, forces, integrate, emit)

struct CaseRun {
  int threads = 1;
  long particles = 0;
  std::map<std::string, long> particles_by_material;
  long warmup_steps = 0, timed_steps = 0;
  StepSpread step_ms;
  PhaseMs phase_ms;
  // The timed steps that rebuilt the neighbour candidates (Verlet lists; 0 in a scene without
  // lists), and the mean step with and without a rebuild, milliseconds (0 where there is none):
  // why the mean lies above the median where a few steps rebuild.
  long rebuild_steps = 0;
  double rebuild_step_ms_mean = 0, no_rebuild_step_ms_mean = 0;
  double build_s = 0;  // loading and building the system
  // Growth of the resident set's peak from just before the system was built to the end of
  // the timed steps (everything the system and its steps allocate, as the kernel counts it).
  double peak_bytes = 0;
  // Growth of the resident set itself over the same span: what the system holds at the end,
  // without the transients of building it (memory the allocator kept counts as held).
  double resident_bytes = 0;
  double load_average = 0;  // the machine's 1-minute load when the run started (the cores are shared)
  // What the system's arrays hold at the end of the timed steps, by name
  // (System::memory_usage): where the resident bytes go.
  std::map<std::string, double> held_bytes;
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(CaseRun, threads, particles, particles_by_material, warmup_steps, timed_steps,
                                   step_ms, phase_ms, rebuild_steps, rebuild_step_ms_mean, no_rebuild_step_ms_mean,
                                   build_s, peak_bytes, resident_bytes, load_average, held_bytes)

// Builds case `c` from the source tree `root` and runs `warmup` then `timed` steps on
// `threads` OpenMP threads, in a forked child. The calling process must not have used OpenMP
// before (a forked child cannot use a runtime whose threads the parent started). Throws
// InputError when the scene is bad input, std::runtime_error for any other failure (a wrong
// particle count, a run that went non-finite, a child that crashed).
CaseRun measure_case(const BenchCase& c, const std::string& root, int threads, long warmup, long timed);

}  // namespace sph::bench
