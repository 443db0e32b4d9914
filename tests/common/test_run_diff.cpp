#include "common/run_diff.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

#include "common/frame_io.h"

namespace sph::io {
namespace {

namespace fs = std::filesystem;

class RunDiffTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("sph_run_diff_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Writes a run folder holding `frames` as frames/frame_%06d.<ext> plus frames.pvd.
  std::string write_run(const std::string& name, const std::vector<Frame>& frames, const std::string& ext = "vtp") {
    const fs::path run = dir_ / name;
    fs::create_directories(run / "frames");
    std::vector<std::pair<double, std::string>> list;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      char file[32];
      std::snprintf(file, sizeof file, "frame_%06zu.%s", k * 10, ext.c_str());
      write_frame((run / "frames" / file).string(), frames[k]);
      list.emplace_back(frames[k].time, std::string("frames/") + file);
    }
    write_pvd((run / "frames.pvd").string(), list);
    return run.string();
  }
  fs::path dir_;
};

// n particles with ids 100, 101, ...; `step` shifts values so frames differ from each other.
Frame make_frame(std::size_t n, int step) {
  Frame f;
  f.time = 0.01 * step;
  FrameArray vel{"velocity", 3, false, {}, {}}, dens{"density", 1, false, {}, {}}, id{"id", 1, true, {}, {}};
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) {
      f.points.push_back(0.1 * static_cast<double>(i) + d + step);
      vel.reals.push_back(-0.5 * static_cast<double>(i) * (d + 1) + step);
    }
    dens.reals.push_back(1000 + static_cast<double>(i) / 7);
    id.ints.push_back(100 + static_cast<std::int64_t>(i));
  }
  f.arrays = {vel, dens, id};
  return f;
}

std::vector<Frame> make_run(std::size_t n = 6, int frames = 3) {
  std::vector<Frame> r;
  for (int k = 0; k < frames; ++k) r.push_back(make_frame(n, k));
  return r;
}

FrameArray& array(Frame& f, const std::string& name) {
  for (auto& a : f.arrays)
    if (a.name == name) return a;
  throw std::logic_error("no array " + name);
}

TEST_F(RunDiffTest, IdenticalRunsAreEqual) {
  const auto a = write_run("a", make_run()), b = write_run("b", make_run());
  const DiffResult r = diff_runs(a, b, 0);
  EXPECT_TRUE(r.equal);
  EXPECT_TRUE(r.problems.empty());
  ASSERT_EQ(r.frames.size(), 3u);
  EXPECT_EQ(r.frames[1].file, "frame_000010.vtp");
  for (const auto& f : r.frames) {
    EXPECT_TRUE(f.equal);
    EXPECT_EQ(f.max_deviation, 0.0);
    EXPECT_EQ(f.worst_id, -1);
    EXPECT_EQ(f.array, "");
  }
}

TEST_F(RunDiffTest, PlyRunsAreComparedToo) {
  auto frames = make_run();
  const auto a = write_run("a", frames, "ply");
  array(frames[2], "density").reals[4] += 0.5;
  const auto b = write_run("b", frames, "ply");
  const DiffResult r = diff_runs(a, b, 0);
  EXPECT_FALSE(r.equal);
  ASSERT_EQ(r.frames.size(), 3u);
  EXPECT_EQ(r.frames[2].file, "frame_000020.ply");
  EXPECT_EQ(r.frames[2].worst_id, 104);
  EXPECT_EQ(r.frames[2].array, "density");
}

TEST_F(RunDiffTest, OneUlpIsFoundAtTolZeroOnly) {
  auto frames = make_run();
  const auto a = write_run("a", frames);
  double& v = array(frames[1], "velocity").reals[3 * 2 + 1];  // particle id 102, y
  v = std::nextafter(v, std::numeric_limits<double>::infinity());
  const auto b = write_run("b", frames);

  const DiffResult exact = diff_runs(a, b, 0);
  EXPECT_FALSE(exact.equal);
  EXPECT_TRUE(exact.problems.empty());  // a value difference, not a structural one
  EXPECT_TRUE(exact.frames[0].equal);
  EXPECT_FALSE(exact.frames[1].equal);
  EXPECT_EQ(exact.frames[1].differing, 1u);
  EXPECT_EQ(exact.frames[1].array, "velocity");
  EXPECT_EQ(exact.frames[1].worst_id, 102);
  // v = -0.5*2*2 + 1 = -1, one ulp up toward zero: 2^-53.
  EXPECT_EQ(exact.frames[1].max_deviation, std::ldexp(1.0, -53));

  const DiffResult loose = diff_runs(a, b, 1e-12);
  EXPECT_TRUE(loose.equal);
  EXPECT_EQ(loose.frames[1].differing, 0u);
  EXPECT_EQ(loose.frames[1].max_deviation, std::ldexp(1.0, -53));  // still reported
}

TEST_F(RunDiffTest, ReportsTheLargestDeviationAndItsParticle) {
  auto frames = make_run();
  const auto a = write_run("a", frames);
  frames[2].points[3 * 1 + 0] += 0.25;         // id 101, x: 0.25
  array(frames[2], "density").reals[5] -= 3;   // id 105: 3 (the largest)
  array(frames[2], "velocity").reals[0] += 2;  // id 100: 2
  frames[0].points[3 * 3 + 2] += 1e-3;         // frame 0, id 103: 1e-3
  const auto b = write_run("b", frames);
  const DiffResult r = diff_runs(a, b, 0.5);
  EXPECT_FALSE(r.equal);
  ASSERT_EQ(r.frames.size(), 3u);
  EXPECT_TRUE(r.frames[0].equal);  // 1e-3 <= 0.5
  EXPECT_NEAR(r.frames[0].max_deviation, 1e-3, 1e-15);
  EXPECT_EQ(r.frames[0].worst_id, 103);
  EXPECT_EQ(r.frames[0].array, "points");
  EXPECT_TRUE(r.frames[1].equal);
  EXPECT_EQ(r.frames[1].max_deviation, 0.0);
  EXPECT_FALSE(r.frames[2].equal);
  EXPECT_EQ(r.frames[2].differing, 2u);  // 3 and 2 exceed 0.5; 0.25 does not
  EXPECT_EQ(r.frames[2].max_deviation, 3.0);
  EXPECT_EQ(r.frames[2].worst_id, 105);
  EXPECT_EQ(r.frames[2].array, "density");

  std::ostringstream out;
  print_diff(out, r, 0.5);
  EXPECT_NE(out.str().find("frame_000020.vtp  max deviation 3 (density, id 105)  2 value(s) beyond tol"),
            std::string::npos)
      << out.str();
  EXPECT_NE(out.str().find("different (tol 0.5)"), std::string::npos);
}

TEST_F(RunDiffTest, ReorderedParticlesAreEqual) {
  auto frames = make_run(6, 2);
  const auto a = write_run("a", frames);
  const std::vector<std::size_t> perm = {3, 0, 5, 1, 4, 2};  // new slot k holds old particle perm[k]
  for (auto& f : frames) {
    Frame g = f;
    for (std::size_t k = 0; k < perm.size(); ++k) {
      for (int d = 0; d < 3; ++d) g.points[3 * k + d] = f.points[3 * perm[k] + d];
      for (std::size_t m = 0; m < f.arrays.size(); ++m) {
        const auto& src = f.arrays[m];
        auto& dst = g.arrays[m];
        for (int d = 0; d < src.components; ++d) {
          const std::size_t from = perm[k] * src.components + d, to = k * src.components + d;
          if (src.integer) dst.ints[to] = src.ints[from];
          else dst.reals[to] = src.reals[from];
        }
      }
    }
    f = g;
  }
  const auto b = write_run("b", frames);
  const DiffResult r = diff_runs(a, b, 0);
  EXPECT_TRUE(r.equal);
  EXPECT_TRUE(r.problems.empty());
}

TEST_F(RunDiffTest, MissingParticleIsADifference) {
  auto frames = make_run(5, 2);
  const auto a = write_run("a", frames);
  Frame& f = frames[1];  // drop id 102 (index 2)
  f.points.erase(f.points.begin() + 6, f.points.begin() + 9);
  auto& vel = array(f, "velocity").reals;
  vel.erase(vel.begin() + 6, vel.begin() + 9);
  auto& dens = array(f, "density").reals;
  dens.erase(dens.begin() + 2);
  auto& ids = array(f, "id").ints;
  ids.erase(ids.begin() + 2);
  const auto b = write_run("b", frames);
  const DiffResult r = diff_runs(a, b, 1);
  EXPECT_FALSE(r.equal);
  ASSERT_EQ(r.problems.size(), 1u);
  EXPECT_EQ(r.problems[0], "frame_000010.vtp: 1 particle(s) only in run A (id 102)");
  EXPECT_FALSE(r.frames[1].equal);
  EXPECT_EQ(r.frames[1].max_deviation, 0.0);  // the particles both have still agree
}

TEST_F(RunDiffTest, ExtraFrameIsADifference) {
  const auto a = write_run("a", make_run(4, 3)), b = write_run("b", make_run(4, 4));
  const DiffResult r = diff_runs(a, b, 0);
  EXPECT_FALSE(r.equal);
  EXPECT_EQ(r.frames.size(), 3u);
  ASSERT_FALSE(r.problems.empty());
  EXPECT_EQ(r.problems[0], "frame frame_000030.vtp only in run B");
}

TEST_F(RunDiffTest, DifferentTimeIsADifference) {
  auto frames = make_run(4, 2);
  const auto a = write_run("a", frames);
  frames[1].time = std::nextafter(frames[1].time, 1.0);
  const auto b = write_run("b", frames);
  const DiffResult r = diff_runs(a, b, 0);
  EXPECT_FALSE(r.equal);
  ASSERT_EQ(r.problems.size(), 1u);
  EXPECT_EQ(r.problems[0].rfind("frame_000010.vtp: time", 0), 0u) << r.problems[0];
}

TEST_F(RunDiffTest, ArrayInOneRunOnlyIsNotADifference) {
  auto frames = make_run(4, 2);
  const auto a = write_run("a", frames);
  for (auto& f : frames) f.arrays.push_back({"pressure", 1, false, std::vector<double>(f.size(), 7.0), {}});
  const auto b = write_run("b", frames);
  EXPECT_TRUE(diff_runs(a, b, 0).equal);
}

TEST_F(RunDiffTest, NanEqualsOnlyTheSameNan) {
  auto frames = make_run(3, 1);
  const double nan1 = std::bit_cast<double>(std::uint64_t{0x7ff8000000000001});
  const double nan2 = std::bit_cast<double>(std::uint64_t{0x7ff8000000000002});
  array(frames[0], "density").reals[1] = nan1;
  const auto a = write_run("a", frames);
  const auto same = write_run("same", frames);
  array(frames[0], "density").reals[1] = nan2;
  const auto other = write_run("other", frames);
  array(frames[0], "density").reals[1] = 1000;
  const auto number = write_run("number", frames);

  EXPECT_TRUE(diff_runs(a, same, 0).equal);
  const DiffResult r = diff_runs(a, other, 1e9);
  EXPECT_FALSE(r.equal);
  EXPECT_EQ(r.frames[0].worst_id, 101);
  const DiffResult n = diff_runs(a, number, 1e9);
  EXPECT_FALSE(n.equal);
  EXPECT_EQ(n.frames[0].max_deviation, std::numeric_limits<double>::infinity());
}

TEST_F(RunDiffTest, NegativeZeroDiffersOnlyAtTolZero) {
  auto frames = make_run(3, 1);
  frames[0].points[4] = 0.0;
  const auto a = write_run("a", frames);
  frames[0].points[4] = -0.0;
  const auto b = write_run("b", frames);
  const DiffResult exact = diff_runs(a, b, 0);
  EXPECT_FALSE(exact.equal);
  EXPECT_EQ(exact.frames[0].worst_id, 101);
  EXPECT_EQ(exact.frames[0].array, "points");
  EXPECT_TRUE(diff_runs(a, b, 1e-300).equal);
}

TEST_F(RunDiffTest, NotARunFolderIsBadInput) {
  const auto a = write_run("a", make_run(2, 1));
  EXPECT_THROW(diff_runs(a, (dir_ / "nope").string(), 0), InputError);
  fs::create_directories(dir_ / "empty");
  EXPECT_THROW(diff_runs(a, (dir_ / "empty").string(), 0), InputError);
}

}  // namespace
}  // namespace sph::io
