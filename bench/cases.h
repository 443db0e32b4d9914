// The benchmark cases of `make bench` (sph_bench), one registration function per file.
#pragma once

#include <algorithm>
#include <vector>

namespace sph_bench {

// Median and mean, in milliseconds, of per-step times in seconds. Medians keep a step that
// another process on these shared cores interrupted from skewing the figures; means count
// the steps that rebuild the neighbour lists (every few steps), which medians leave out.
inline double median_ms(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2] * 1e3;
}
inline double mean_ms(const std::vector<double>& v) {
  double sum = 0;
  for (double x : v) sum += x;
  return v.empty() ? 0.0 : sum / static_cast<double>(v.size()) * 1e3;
}

void register_dam_break_cases();  // dam_break_bench.cpp
void register_tearing_cases();    // tearing_bench.cpp
void register_neighbour_walk_cases();  // neighbour_walk_bench.cpp
}  // namespace sph_bench
