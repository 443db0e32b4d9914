#include "runner/version.h"

#include "runner/openmp_wait.h"

#include "runner/git_commit.h"  // generated at build time (apps/git_commit_stamp.cmake)

namespace sph {

nlohmann::json build_info() {
  return {{"version", SPH_VERSION},
          {"commit", SPH_GIT_COMMIT},
          {"compiler", SPH_COMPILER},
          {"flags", SPH_FLAGS},
          {"build_type", SPH_BUILD_TYPE}};
}

std::string version_text() {
  return std::string("sph ") + SPH_VERSION + " (commit " + SPH_GIT_COMMIT + ")\ncompiler: " + SPH_COMPILER +
         "\nflags: " + SPH_FLAGS + "\nbuild: " + SPH_BUILD_TYPE +
         "\nopenmp wait: " + openmp_wait_setting();
}

}  // namespace sph
