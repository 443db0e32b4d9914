// The fuzz targets' seeds and every input that once crashed one (tests/fuzz/), fed through the
// same code as the fuzzers in the regular build: the seeds and the default scene are accepted,
// half a scene is refused, and the regression inputs do not crash.
#include <gtest/gtest.h>

#include <filesystem>

#include "../fuzz/fuzz_inputs.h"
#include "cli_helpers.h"

namespace sph::test {
namespace {

namespace fs = std::filesystem;

using Target = bool (*)(const std::uint8_t*, std::size_t);

// Runs every file of tests/fuzz/FOLDER/TARGET through `target`; returns how many there were
// and how many it accepted.
std::pair<int, int> replay(const std::string& folder, const std::string& target, Target run) {
  int files = 0, accepted = 0;
  const fs::path dir = fs::path(SPH_SOURCE_DIR) / "tests" / "fuzz" / folder / target;
  if (!fs::exists(dir)) return {0, 0};
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string bytes = read_text(e.path());
    ++files;
    accepted += run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  return {files, accepted};
}

TEST(FuzzInputs, TheSeedsAreValidInputs) {
  for (const auto& [target, run] : {std::pair<std::string, Target>{"fuzz_particle_file", fuzz::particle_file_input},
                                    {"fuzz_mesh_file", fuzz::mesh_file_input}}) {
    const auto [files, accepted] = replay("corpus", target, run);
    EXPECT_GE(files, 4) << target;
    EXPECT_EQ(accepted, files) << target;
  }
  const std::string scene = read_text(source_path("scenes/default.json"));
  EXPECT_TRUE(fuzz::scene_input(reinterpret_cast<const std::uint8_t*>(scene.data()), scene.size()));
  const std::string broken = scene.substr(0, scene.size() / 2);
  EXPECT_FALSE(fuzz::scene_input(reinterpret_cast<const std::uint8_t*>(broken.data()), broken.size()));
  // Inputs that once crashed (none yet): refused or accepted, never a crash.
  replay("regressions", "fuzz_scene", fuzz::scene_input);
  replay("regressions", "fuzz_particle_file", fuzz::particle_file_input);
  replay("regressions", "fuzz_mesh_file", fuzz::mesh_file_input);
}

}  // namespace
}  // namespace sph::test
