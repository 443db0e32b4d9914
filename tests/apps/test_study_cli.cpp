// `sph study`'s bad options: exit 2 with a message, before anything runs.
#include <gtest/gtest.h>

#include "cli_helpers.h"

namespace sph::test {
namespace {

TEST(StudyCommand, BadOptionsExitTwoBeforeRunning) {
  TempDir out("study_bad");
  CommandResult r = run_sph("study --only '[' --out " + out.str());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("--only: not a regular expression"), std::string::npos) << r.out;
  r = run_sph("study --only 'no such point' --out " + out.str());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("matches none of the 36 points"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(out.path / "study.json"));
}

}  // namespace
}  // namespace sph::test
