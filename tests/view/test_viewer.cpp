// sph-view in a real window under Xvfb, driven by --script: a grab pulls a soft body toward
// the cursor, the scalpel cuts it, the help overlay and screenshots work.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "render/png_io.h"

namespace {

namespace fs = std::filesystem;

struct Session {
  fs::path dir;
  int exit_code = -1;
};

// Runs sph-view on a weightless jelly block (scenes/elastic/jelly_drop.json, gravity off),
// 5 steps per frame, with the given script (its file names relative to a fresh folder).
Session run_viewer(const std::string& name, const std::string& script, int display) {
  Session s;
  s.dir = fs::temp_directory_path() / ("sph_view_test_" + name);
  fs::remove_all(s.dir);
  fs::create_directories(s.dir);
  std::string text = script;
  for (std::size_t at; (at = text.find("@/")) != std::string::npos;) text.replace(at, 2, s.dir.string() + "/");
  std::ofstream(s.dir / "script.txt") << text;
  // Each test starts its search for a free display elsewhere: ctest runs two at once. Without a
  // wait setting of its own, as a user starts it (the viewer then chooses one).
  const std::string cmd = "env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT OMP_DISPLAY_ENV=verbose xvfb-run -a -n " +
                          std::to_string(display) + " -s '-screen 0 1024x768x24' " + std::string(SPH_VIEW) + " " +
                          SPH_SOURCE_DIR +
                          "/scenes/elastic/jelly_drop.json --set 'solver.gravity=[0,0,0]' --steps-per-frame 5 "
                          "--script " + (s.dir / "script.txt").string() + " > " + (s.dir / "log.txt").string() + " 2>&1";
  s.exit_code = std::system(cmd.c_str());
  return s;
}

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

Eigen::Vector3d vec(const nlohmann::json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

TEST(Viewer, AGrabPullsTheBodyTowardTheCursor) {
  ASSERT_EQ(std::system("command -v xvfb-run > /dev/null"), 0) << "xvfb-run missing (scripts/debian-packages.txt lists xvfb)";
  const Session s = run_viewer("grab", R"(0 report @/before.json
1 key g
2 press-on 0
3 move-by 40 0
4 move-by 40 0
5 move-by 0 -40
6 report @/grabbed.json
40 report @/after.json
40 screenshot @/shot.png
41 up
42 quit
)", 91);
  ASSERT_EQ(s.exit_code, 0) << std::ifstream(s.dir / "log.txt").rdbuf();
  const auto before = read_json(s.dir / "before.json"), grabbed = read_json(s.dir / "grabbed.json"),
             after = read_json(s.dir / "after.json");
  ASSERT_EQ(after["grabbed_id"], 0);
  ASSERT_GT(after["grabbed"].get<int>(), 1);  // a patch, not one particle
  const Eigen::Vector3d start = vec(grabbed["grabbed_position"]), target = vec(after["grab_target"]);
  const Eigen::Vector3d end = vec(after["grabbed_position"]);
  // The spring has brought the grabbed particle most of the way to the cursor point.
  EXPECT_LT((end - target).norm(), 0.2 * (start - target).norm());
  // Only the spring pushes this weightless body, so its centre of mass moves along the pull.
  const Eigen::Vector3d moved = vec(after["centre_of_mass"]) - vec(before["centre_of_mass"]);
  EXPECT_GT(moved.normalized().dot((target - start).normalized()), 0.8) << moved.transpose();
  EXPECT_EQ(after["pieces"].get<double>(), 1);  // a gentle pull tears nothing
  // The viewer had libgomp sleep at once (a spin count of 0), set before libgomp started: the
  // runtime's own report of its settings (OMP_DISPLAY_ENV), last printed by the process that ran.
  const std::string log = (std::stringstream() << std::ifstream(s.dir / "log.txt").rdbuf()).str();
  const std::size_t spin = log.rfind("GOMP_SPINCOUNT = ");
  ASSERT_NE(spin, std::string::npos) << log;
  EXPECT_EQ(log.substr(spin, 20), "GOMP_SPINCOUNT = '0'") << log;
  int w = 0, h = 0;
  const auto rgba = sph::render::read_png((s.dir / "shot.png").string(), &w, &h);
  EXPECT_EQ(w, 960);
  EXPECT_EQ(h, 540);
  std::size_t differing = 0;
  for (std::size_t k = 0; k + 3 < rgba.size(); k += 4)
    differing += rgba[k] != rgba[0] || rgba[k + 1] != rgba[1] || rgba[k + 2] != rgba[2];
  EXPECT_GT(differing, rgba.size() / 4 / 20);  // the body and the overlay, not a blank window
  fs::remove_all(s.dir);
}

TEST(Viewer, AScalpelStrokeCutsTheBody) {
  const Session s = run_viewer("cut", R"(1 key c
2 press-on 0
3 move-by 0 -20
4 move-by 0 -20
5 move-by 0 -20
6 move-by 0 -20
7 up
30 report @/after.json
31 quit
)", 95);
  ASSERT_EQ(s.exit_code, 0) << std::ifstream(s.dir / "log.txt").rdbuf();
  const auto after = read_json(s.dir / "after.json");
  EXPECT_EQ(after["cuts"].get<int>(), 4);  // one disk per 20-pixel segment
  EXPECT_EQ(after["disks"].get<double>(), 4);
  EXPECT_GT(after["broken_pairs"].get<double>(), 0);
  fs::remove_all(s.dir);
}

TEST(Viewer, AMalformedScriptIsRefusedWithItsLine) {
  const Session s = run_viewer("bad", "1 key g\n2 jump 3\n", 99);
  EXPECT_NE(s.exit_code, 0);
  std::ifstream log(s.dir / "log.txt");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("script.txt:2: unknown event 'jump'"), std::string::npos) << text;
  fs::remove_all(s.dir);
}

TEST(Viewer, LiveKeysChangeTheMaterialUnderTheCursor) {
  std::string script = "1 hover-on 0\n2 report @/before.json\n3 key E\n3 key y\n3 key y\n4 report @/after.json\n";
  for (int k = 0; k < 12; ++k) script += "5 key E\n";
  script += "6 report @/capped.json\n7 quit\n";
  const Session s = run_viewer("live", script, 103);
  ASSERT_EQ(s.exit_code, 0) << std::ifstream(s.dir / "log.txt").rdbuf();
  const auto before = read_json(s.dir / "before.json"), after = read_json(s.dir / "after.json"),
             capped = read_json(s.dir / "capped.json");
  ASSERT_EQ(before["hover_id"], 0);
  EXPECT_DOUBLE_EQ(before["hover_youngs_modulus"].get<double>(), 1e5);  // the scene's
  EXPECT_DOUBLE_EQ(after["hover_youngs_modulus"].get<double>(), 1.25e5);
  EXPECT_NEAR(after["hover_rigidity"].get<double>(), before["hover_rigidity"].get<double>() - 0.2, 1e-12);
  // Raised past it, E stops where the P-wave speed c_p = sqrt(E (1 - nu) / (rho (1 + nu)
  // (1 - 2 nu))) gives a Courant number c_p dt / spacing of 0.5 (jelly: rho 1000, nu 0.3;
  // dt 2e-4 s, spacing 0.01 m).
  const double c = 0.5 * 0.01 / 2e-4;
  EXPECT_NEAR(capped["hover_youngs_modulus"].get<double>(), 1000 * 1.3 * 0.4 / 0.7 * c * c, 1e-6);
  fs::remove_all(s.dir);
}

}  // namespace
