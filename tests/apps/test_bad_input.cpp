// Every malformed scene in tests/scenes/bad/ makes `sph validate` and `sph run` exit 2 with
// a message naming the file, the JSON path and what was expected, and leaves no output
// folder that looks like a finished run.
#include <gtest/gtest.h>

#include <fstream>

#include "cli_helpers.h"

namespace sph::test {
namespace {

namespace fs = std::filesystem;

struct BadScene {
  std::string file, expected;
};

std::vector<BadScene> bad_scenes() {
  std::vector<BadScene> list;
  std::ifstream in(source_path("tests/scenes/bad/expected.txt"));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto gap = line.find("  ");
    std::string expected = line.substr(gap + 2);
    const auto comment = expected.find("  #");
    if (comment != std::string::npos) expected.resize(comment);
    list.push_back({line.substr(0, gap), expected});
  }
  return list;
}

TEST(BadInput, AtLeastTwentyMalformedScenesAreListed) { EXPECT_GE(bad_scenes().size(), 20u); }

TEST(BadInput, ValidateAndRunExitTwoNamingFilePathAndExpectation) {
  for (const BadScene& bad : bad_scenes()) {
    SCOPED_TRACE(bad.file);
    const std::string scene = source_path("tests/scenes/bad/" + bad.file);
    const auto v = run_sph("validate " + scene);
    EXPECT_EQ(v.exit_code, 2) << v.out;
    EXPECT_NE(v.out.find(bad.file), std::string::npos) << "message does not name the file: " << v.out;
    EXPECT_NE(v.out.find(bad.expected), std::string::npos) << "expected '" << bad.expected << "' in: " << v.out;

    TempDir parent("bad_run");
    const fs::path out = parent.path / "out";
    const auto r = run_sph("run " + scene + " --out " + out.string() + " --quiet");
    EXPECT_EQ(r.exit_code, 2) << r.out;
    EXPECT_NE(r.out.find(bad.expected), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(out / "summary.json"));
    EXPECT_FALSE(fs::exists(out / "frames"));
    EXPECT_EQ(r.out.find("Segmentation"), std::string::npos);
  }
}

TEST(BadInput, BadCommandLineIsExitTwo) {
  EXPECT_EQ(run_sph("run").exit_code, 2);
  EXPECT_EQ(run_sph("run " + source_path("tests/scenes/small_box.json") + " --steps -3").exit_code, 2);
  EXPECT_EQ(run_sph("run /nonexistent/scene.json").exit_code, 2);
  EXPECT_EQ(run_sph("frobnicate").exit_code, 2);
  TempDir dir("bad_format");
  EXPECT_EQ(run_sph("run " + source_path("tests/scenes/small_box.json") + " --out " + dir.str() + " --format xyz").exit_code, 2);
}

}  // namespace
}  // namespace sph::test
