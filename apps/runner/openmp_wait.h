// How idle OpenMP threads wait, chosen before libgomp starts.
//
// libgomp reads OMP_WAIT_POLICY and GOMP_SPINCOUNT once, when the program is loaded (before
// main), so a setting made in main takes effect only in a program started again with it.
// Measured here (docs/performance.md, "Shared machines"): libgomp's default (spin about 3 ms
// at every wait, then sleep) makes two 2-thread programs on 2 cores 12 times slower than
// passive does (25 times the idle step), passive (sleep at once) costs 5-8% on an idle
// machine, and a short spin then sleep keeps the idle speed with most of passive's safety.
#pragma once

#include <string>

namespace sph {

// The spin sph chooses: about 30 µs of spinning (libgomp counts about 100 rounds a µs), then sleep.
inline constexpr const char* kSphSpinCount = "3000";

// When neither OMP_WAIT_POLICY nor GOMP_SPINCOUNT is set, sets `variable` to `value` and starts
// this program again (/proc/self/exe, the same arguments and the rest of the environment);
// that does not return. Returns without doing anything when the user set either variable, and
// returns after a failed re-start, the program then running with libgomp's default.
void choose_openmp_wait(char** argv, const char* variable, const char* value);

// The setting this process runs with, for reports: "OMP_WAIT_POLICY=passive",
// "GOMP_SPINCOUNT=3000", both, or "libgomp's default".
std::string openmp_wait_setting();

}  // namespace sph
