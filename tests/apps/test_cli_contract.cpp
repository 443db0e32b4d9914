// The command-line contract of DESIGN.md: output folder rules, files, keys, exit codes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "cli_helpers.h"
#include "common/frame_io.h"
#include "runner/openmp_wait.h"

namespace sph::test {
namespace {

namespace fs = std::filesystem;
const std::string kScene = source_path("tests/scenes/small_box.json");

TEST(CliContract, RunWritesEveryFileOfTheContract) {
  TempDir dir("contract");
  const auto out = dir.path / "run";
  const auto r = run_sph("run " + kScene + " --out " + out.string() + " --steps 20 --every 10 --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  for (const char* f : {"summary.json", "stats.csv", "scene.json", "frames.pvd", "frames/frame_000000.vtp",
                        "frames/frame_000001.vtp", "frames/frame_000002.vtp"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_FALSE(fs::exists(out / "frames/frame_000003.vtp"));
  const auto summary = nlohmann::json::parse(read_text(out / "summary.json"));
  for (const char* key : {"scene", "version", "particles", "steps", "dt", "dt_min", "dt_max", "sim_time", "wall_s",
                          "ms_per_step", "threads", "broken_pairs", "disks", "pieces", "status"})
    EXPECT_TRUE(summary.contains(key)) << key;
  EXPECT_EQ(summary["steps"], 20);
  EXPECT_EQ(summary["status"], "ok");
  EXPECT_NEAR(summary["sim_time"].get<double>(), 20 * summary["dt"].get<double>(), 1e-12);
  const Csv stats = read_csv(out / "stats.csv");
  for (const char* col : {"step", "time", "dt", "kinetic_energy", "elastic_energy", "max_speed", "broken_pairs",
                          "disks", "pieces", "ms_step", "centre_x", "centre_y", "centre_z"})
    EXPECT_NE(std::find(stats.header.begin(), stats.header.end(), col), stats.header.end()) << col;
  EXPECT_EQ(stats.column("step"), (std::vector<double>{0, 10, 20}));
  // Frames carry the per-particle arrays and the persistent ids.
  const io::Frame f = io::read_vtp((out / "frames/frame_000002.vtp").string());
  EXPECT_EQ(f.size(), summary["particles"]["total"].get<std::size_t>());
  for (const char* a : {"velocity", "density", "pressure", "material", "id"}) EXPECT_NE(f.find(a), nullptr) << a;
  EXPECT_NEAR(f.time, summary["sim_time"].get<double>(), 1e-12);
  // The resolved scene runs again to the same result.
  const auto again = dir.path / "again";
  ASSERT_EQ(run_sph("run " + (out / "scene.json").string() + " --out " + again.string() + " --steps 20 --every 10 --quiet").exit_code, 0);
  EXPECT_EQ(run_sph("diff " + out.string() + " " + again.string()).exit_code, 0);
}

TEST(CliContract, NonEmptyOutputFolderIsRefusedUnlessForced) {
  TempDir dir("force");
  std::ofstream(dir.path / "keep.txt") << "user data";
  auto r = run_sph("run " + kScene + " --out " + dir.str() + " --steps 2 --quiet");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--force"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(dir.path / "keep.txt"));
  r = run_sph("run " + kScene + " --out " + dir.str() + " --steps 2 --quiet --force");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_FALSE(fs::exists(dir.path / "keep.txt"));
  EXPECT_TRUE(fs::exists(dir.path / "summary.json"));
}

TEST(CliContract, SetOverridesAValueBeforeValidation) {
  TempDir dir("set");
  auto r = run_sph("run " + kScene + " --out " + dir.str() + " --steps 3 --quiet --set solver.dt=0.0005");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto summary = nlohmann::json::parse(read_text(dir.path / "summary.json"));
  EXPECT_DOUBLE_EQ(summary["dt"].get<double>(), 0.0005);
  const auto resolved = nlohmann::json::parse(read_text(dir.path / "scene.json"));
  EXPECT_DOUBLE_EQ(resolved["solver"]["dt"].get<double>(), 0.0005);
  // A key the schema lacks cannot be created; a bad value is rejected with its path.
  TempDir other("set_bad");
  r = run_sph("run " + kScene + " --out " + other.str() + " --steps 3 --quiet --set solver.dtt=0.1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("solver.dtt"), std::string::npos) << r.out;
  r = run_sph("run " + kScene + " --out " + other.str() + " --steps 3 --quiet --set bodies.0.spacing=-1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("bodies.0.spacing"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(other.path / "summary.json"));
}

TEST(CliContract, VersionNamesCommitCompilerAndFlags) {
  const auto r = run_sph("--version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("commit"), std::string::npos);
  EXPECT_NE(r.out.find("-ffp-contract=off"), std::string::npos) << r.out;
}

// libgomp reads how idle threads wait before main: sph sets its short spin by starting again
// with it, keeping its arguments, and leaves a user's own setting alone (runner/openmp_wait.h).
TEST(CliContract, ChoosesHowIdleThreadsWaitUnlessTheUserDid) {
  const std::string unset = "env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT";
  auto r = run_sph("--version", unset + " OMP_DISPLAY_ENV=verbose");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find(std::string("openmp wait: GOMP_SPINCOUNT=") + kSphSpinCount + "\n"), std::string::npos) << r.out;
  // libgomp's own report of the spin it uses (OMP_DISPLAY_ENV), last printed by the process that
  // ran: a setenv inside main would leave it at libgomp's default.
  const std::size_t spin = r.out.rfind("GOMP_SPINCOUNT = ");
  ASSERT_NE(spin, std::string::npos) << r.out;
  EXPECT_EQ(r.out.substr(spin, 23), std::string("GOMP_SPINCOUNT = '") + kSphSpinCount + "'") << r.out;
  r = run_sph("--version", unset + " OMP_WAIT_POLICY=passive");
  EXPECT_NE(r.out.find("openmp wait: OMP_WAIT_POLICY=passive\n"), std::string::npos) << r.out;
  r = run_sph("--version", unset + " GOMP_SPINCOUNT=7");
  EXPECT_NE(r.out.find("openmp wait: GOMP_SPINCOUNT=7\n"), std::string::npos) << r.out;

  TempDir dir("openmp_wait");  // the re-started sph got every argument
  r = run_sph("run " + kScene + " --out " + dir.str() + " --steps 10 --every 5 --quiet", unset);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(nlohmann::json::parse(read_text(dir.path / "summary.json"))["steps"], 10) << r.out;
}

TEST(CliContract, DiffFindsADifferenceAndExitsFour) {
  TempDir dir("diff");
  const auto a = dir.path / "a", b = dir.path / "b";
  ASSERT_EQ(run_sph("run " + kScene + " --out " + a.string() + " --steps 10 --every 5 --quiet").exit_code, 0);
  ASSERT_EQ(run_sph("run " + kScene + " --out " + b.string() + " --steps 10 --every 5 --quiet --set solver.gravity=[0,0,-9.7]").exit_code, 0);
  const auto r = run_sph("diff " + a.string() + " " + b.string());
  EXPECT_EQ(r.exit_code, 4) << r.out;
  EXPECT_NE(r.out.find("frame_000002"), std::string::npos) << r.out;
  EXPECT_EQ(run_sph("diff " + a.string() + " " + b.string() + " --tol 1e6").exit_code, 0);  // density and pressure differ by more than 1
}

}  // namespace
}  // namespace sph::test
