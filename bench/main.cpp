// sph_bench: Google Benchmark front end over the cases in this folder (docs/performance.md).
#include <benchmark/benchmark.h>

#include "cases.h"
#include "runner/openmp_wait.h"

int main(int argc, char** argv) {
  sph::choose_openmp_wait(argv, "GOMP_SPINCOUNT", sph::kSphSpinCount);  // as sph does
  sph_bench::register_dam_break_cases();
  sph_bench::register_tearing_cases();
  sph_bench::register_neighbour_walk_cases();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
