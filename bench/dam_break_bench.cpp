// The FLUIDS dam break at 16,000 and 64,000 fluid particles, on 1 and 2 threads, in double
// and with the force sum in floats ("/single"): ms per step (median over the timed steps,
// and the mean), ms per simulated second and the phase breakdown (docs/performance.md).
// `make bench`.
//
// The particle counts come from a wider and longer tank, not a finer lattice: spacing 1.25
// and h = 2.5 scene units (2 spacings, ~30 neighbours) as in scenes/fluids/dam_break.json,
// so every particle does the same work as in the shipped scene.
//   16,000 = 20 x 32 x 25: column [0,25]x[0,40]x[0,31.25] in a 75 x 40 x 50 domain
//   64,000 = 40 x 64 x 25: column [0,50]x[0,80]x[0,31.25] in a 150 x 80 x 50 domain
// Both time steps 20 to 320 (the column collapsing onto the floor), after 20 warm-up steps.
#include <benchmark/benchmark.h>
#include <omp.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "common/scene_parse.h"
#include "runner/build.h"
#include "cases.h"

namespace sph_bench {
namespace {

struct Case {
  long particles;
  std::vector<std::string> overrides;
  long warmup_steps, timed_steps;
};

const Case& dam_break_case(int which) {
  static const Case cases[] = {
      {16000, {"bodies.0.shape.max=[25,40,31.25]", "domain.max=[75,40,50]"}, 20, 300},
      {64000, {"bodies.0.shape.max=[50,80,31.25]", "domain.max=[150,80,50]"}, 20, 300},
  };
  return cases[which];
}

// single: the force sum's pair terms in floats (solver.fluid_precision "single").
void BM_DamBreak(benchmark::State& state, int which, int threads, bool single) {
  const Case& c = dam_break_case(which);
  omp_set_num_threads(threads);
  const std::string path = std::string(SPH_SOURCE_DIR) + "/scenes/fluids/dam_break.json";
  std::vector<std::string> overrides = c.overrides;
  if (single) overrides.push_back("solver.fluid_precision=\"single\"");
  const sph::Scene scene = sph::load_scene(path, sph::default_material_registry(), overrides);
  std::unique_ptr<sph::System> system = sph::build_system(scene);
  const long n = static_cast<long>(system->particles().size());
  if (n != c.particles) {
    state.SkipWithError(("expected " + std::to_string(c.particles) + " particles, got " + std::to_string(n)).c_str());
    return;
  }
  for (long s = 0; s < c.warmup_steps; ++s) system->step();  // past the first reorder and the start

  // Per-step phase times; the counters are medians over the timed steps, which keeps a step
  // that another process on these shared cores interrupted from skewing the figures.
  std::vector<double> total, hash, density, forces, integrate;
  for (auto _ : state) {
    const sph::PhaseTimes before = system->phase_times();
    system->step();
    const sph::PhaseTimes& after = system->phase_times();
    total.push_back(after.total() - before.total());
    hash.push_back(after.hash - before.hash);
    density.push_back(after.density - before.density);
    forces.push_back(after.forces - before.forces);
    integrate.push_back(after.integrate - before.integrate);
  }
  state.counters["ms_per_step_mean"] = mean_ms(total);
  state.counters["hash_ms_mean"] = mean_ms(hash);
  const double step_ms = median_ms(total);
  state.counters["particles"] = static_cast<double>(n);
  state.counters["threads"] = threads;
  state.counters["ms_per_step"] = step_ms;
  state.counters["ns_per_particle_step"] = step_ms * 1e6 / static_cast<double>(n);
  state.counters["ms_per_sim_second"] = step_ms / system->dt();  // 1/dt steps per simulated second
  state.counters["hash_ms"] = median_ms(hash);
  state.counters["density_ms"] = median_ms(density);
  state.counters["forces_ms"] = median_ms(forces);
  state.counters["integrate_ms"] = median_ms(integrate);
}

}  // namespace

void register_dam_break_cases() {
  for (bool single : {false, true})
    for (int which : {0, 1})
      for (int threads : {1, 2}) {
        const Case& c = dam_break_case(which);
        benchmark::RegisterBenchmark(("dam_break/" + std::to_string(c.particles) + (single ? "/single" : "") +
                                      "/threads:" + std::to_string(threads))
                                         .c_str(),
                                     [which, threads, single](benchmark::State& state) {
                                       BM_DamBreak(state, which, threads, single);
                                     })
            ->Iterations(c.timed_steps)
            ->Unit(benchmark::kMillisecond)
            ->UseRealTime();
      }
}

}  // namespace sph_bench
