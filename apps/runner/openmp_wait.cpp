#include "runner/openmp_wait.h"

#include <unistd.h>

#include <cstdlib>

namespace sph {

void choose_openmp_wait(char** argv, const char* variable, const char* value) {
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT")) return;  // the user's choice
  if (::setenv(variable, value, 0) != 0) return;
  ::execv("/proc/self/exe", argv);
  ::unsetenv(variable);  // not re-started: this process keeps libgomp's default, so say so
}

std::string openmp_wait_setting() {
  std::string out;
  for (const char* name : {"OMP_WAIT_POLICY", "GOMP_SPINCOUNT"})
    if (const char* v = std::getenv(name)) {
      if (!out.empty()) out += ' ';
      out.append(name).append("=").append(v);
    }
  return out.empty() ? "libgomp's default" : out;
}

}  // namespace sph
