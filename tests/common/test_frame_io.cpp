#include "common/frame_io.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>

namespace sph::io {
namespace {

namespace fs = std::filesystem;

// A fresh folder per test, removed afterwards.
class FrameIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("sph_frame_io_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A frame of n particles with awkward values: negative zero, subnormals, huge and tiny
// magnitudes, and (when `special`) NaN with a payload and infinity.
Frame sample_frame(std::size_t n, bool special = true) {
  Frame f;
  f.time = 0.1 + 0.2;  // 0.30000000000000004: checks the time survives to the last bit
  for (std::size_t i = 0; i < n; ++i) {
    f.points.push_back(static_cast<double>(i) / 3.0);
    f.points.push_back(-1e300 * static_cast<double>(i % 2));
    f.points.push_back(i == 0 ? -0.0 : std::nextafter(1.0, 2.0) * static_cast<double>(i));
  }
  FrameArray vel{"velocity", 3, false, {}, {}};
  for (std::size_t i = 0; i < 3 * n; ++i) vel.reals.push_back(std::sin(static_cast<double>(i)) * 1e-310);
  FrameArray dens{"density", 1, false, {}, {}};
  for (std::size_t i = 0; i < n; ++i) dens.reals.push_back(1000.0 + static_cast<double>(i) * 1e-13);
  if (special && n >= 2) {
    dens.reals[0] = std::bit_cast<double>(std::uint64_t{0x7ff8000000000123});  // NaN with payload
    dens.reals[1] = -std::numeric_limits<double>::infinity();
  }
  FrameArray id{"id", 1, true, {}, {}};
  for (std::size_t i = 0; i < n; ++i) id.ints.push_back((std::int64_t{1} << 40) - static_cast<std::int64_t>(i));
  FrameArray mat{"material", 1, true, {}, {}};
  for (std::size_t i = 0; i < n; ++i) mat.ints.push_back(static_cast<std::int64_t>(i % 3) - 1);
  f.arrays = {vel, dens, id, mat};
  return f;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

void expect_bitwise_equal(const Frame& a, const Frame& b) {
  EXPECT_EQ(std::bit_cast<std::uint64_t>(a.time), std::bit_cast<std::uint64_t>(b.time));
  EXPECT_TRUE(same_bits(a.points, b.points));
  ASSERT_EQ(a.arrays.size(), b.arrays.size());
  for (std::size_t k = 0; k < a.arrays.size(); ++k) {
    const FrameArray &x = a.arrays[k], &y = b.arrays[k];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.components, y.components) << x.name;
    EXPECT_EQ(x.integer, y.integer) << x.name;
    EXPECT_TRUE(same_bits(x.reals, y.reals)) << x.name;
    EXPECT_EQ(x.ints, y.ints) << x.name;
  }
}

TEST_F(FrameIoTest, VtpRoundTripIsBitwise) {
  const Frame f = sample_frame(7);
  write_vtp(file("a.vtp"), f);
  const Frame g = read_vtp(file("a.vtp"));
  ASSERT_EQ(g.size(), 7u);
  expect_bitwise_equal(f, g);
  EXPECT_EQ(g.find("id")->ints[0], std::int64_t{1} << 40);
  EXPECT_FALSE(fs::exists(file("a.vtp.tmp")));
}

TEST_F(FrameIoTest, VtpRoundTripOfEmptyFrame) {
  Frame f = sample_frame(0);
  f.time = 2.5;
  write_vtp(file("e.vtp"), f);
  const Frame g = read_vtp(file("e.vtp"));
  EXPECT_EQ(g.size(), 0u);
  expect_bitwise_equal(f, g);
}

TEST_F(FrameIoTest, PlyRoundTripIsBitwise) {
  const Frame f = sample_frame(7);
  write_ply(file("a.ply"), f);
  const Frame g = read_ply(file("a.ply"));
  ASSERT_EQ(g.size(), 7u);
  expect_bitwise_equal(f, g);
}

TEST_F(FrameIoTest, PlyRoundTripOfEmptyFrame) {
  const Frame f = sample_frame(0);
  write_ply(file("e.ply"), f);
  expect_bitwise_equal(f, read_ply(file("e.ply")));
}

TEST_F(FrameIoTest, PlyHeaderDeclaresDoublesAndMarksIntegers) {
  const Frame f = sample_frame(2);
  write_ply(file("h.ply"), f);
  const std::string s = slurp(file("h.ply"));
  const std::string header = s.substr(0, s.find("end_header\n") + 11);
  EXPECT_EQ(header,
            "ply\nformat binary_little_endian 1.0\ncomment TimeValue 0.30000000000000004\n"
            "comment sph_integer id\ncomment sph_integer material\nelement vertex 2\n"
            "property double x\nproperty double y\nproperty double z\n"
            "property double velocity_x\nproperty double velocity_y\nproperty double velocity_z\n"
            "property double density\nproperty double id\nproperty double material\nend_header\n");
  // 2 vertices x 9 doubles follow the header, nothing else.
  EXPECT_EQ(s.size(), header.size() + 2 * 9 * 8);
}

TEST_F(FrameIoTest, PlyRefusesIntegersBeyondDoublePrecision) {
  Frame f = sample_frame(1);
  f.find("id");
  for (auto& a : f.arrays)
    if (a.name == "id") a.ints[0] = (std::int64_t{1} << 53) + 1;
  EXPECT_THROW(write_ply(file("big.ply"), f), std::invalid_argument);
  EXPECT_FALSE(fs::exists(file("big.ply")));
}

// Checks the VTP header independently of read_vtp: well-formed tags, the attributes we
// promise, and every appended block exactly where its offset says, sized as declared.
TEST_F(FrameIoTest, VtpHeaderMatchesTheData) {
  const std::size_t n = 5;
  const Frame f = sample_frame(n);
  write_vtp(file("h.vtp"), f);
  const std::string s = slurp(file("h.vtp"));
  const std::string marker = "<AppendedData encoding=\"raw\">\n   _";
  const auto m = s.find(marker);
  ASSERT_NE(m, std::string::npos);
  const std::string header = s.substr(0, m);
  const std::size_t bin = m + marker.size();
  const std::string tail = "\n  </AppendedData>\n</VTKFile>\n";
  ASSERT_EQ(s.compare(s.size() - tail.size(), tail.size(), tail), 0);
  const std::size_t bin_size = s.size() - tail.size() - bin;

  // Well-formed: every start tag is closed in order (AppendedData and VTKFile by the tail).
  std::vector<std::string> stack;
  const std::regex tag(R"(<(/?)([A-Za-z]+)([^<>]*?)(/?)>)");
  for (std::sregex_iterator it(header.begin(), header.end(), tag), end; it != end; ++it) {
    const auto& t = *it;
    if (t[1] == "/") {
      ASSERT_FALSE(stack.empty());
      EXPECT_EQ(stack.back(), t[2].str());
      stack.pop_back();
    } else if (t[4] != "/") {
      stack.push_back(t[2]);
    }
  }
  EXPECT_EQ(stack, std::vector<std::string>{"VTKFile"});
  EXPECT_NE(header.find("<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"),
            std::string::npos);
  EXPECT_NE(header.find("NumberOfPoints=\"5\" NumberOfVerts=\"5\""), std::string::npos);

  // Blocks in file order: TimeValue (1 double), velocity (3n), density (n), id (n),
  // material (n), Points (3n), connectivity (n), offsets (n).
  const std::regex array(R"re(<DataArray type="(\w+)" Name="(\w+)"(?: NumberOfTuples="1")?(?: NumberOfComponents="(\d)")? format="appended" offset="(\d+)"/>)re");
  struct Block { std::string type, name; std::size_t values, offset; };
  std::vector<Block> blocks;
  for (std::sregex_iterator it(header.begin(), header.end(), array), end; it != end; ++it) {
    const auto& a = *it;
    const std::size_t comps = a[3].matched ? std::stoul(a[3]) : 1;
    const std::size_t tuples = a[2] == "TimeValue" ? 1 : n;
    blocks.push_back({a[1], a[2], comps * tuples, std::stoul(a[4])});
  }
  const std::vector<std::string> names = {"TimeValue", "velocity", "density", "id", "material",
                                          "Points", "connectivity", "offsets"};
  ASSERT_EQ(blocks.size(), names.size());
  std::size_t expected_offset = 0;
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    EXPECT_EQ(blocks[k].name, names[k]);
    EXPECT_EQ(blocks[k].offset, expected_offset) << blocks[k].name;
    std::uint64_t bytes = 0;
    std::memcpy(&bytes, s.data() + bin + blocks[k].offset, 8);
    EXPECT_EQ(bytes, blocks[k].values * 8) << blocks[k].name;
    expected_offset += 8 + bytes;
  }
  EXPECT_EQ(expected_offset, bin_size);  // the last block ends where the tail begins

  // Spot-check the bytes: the time, and the id of particle 4, straight from the file.
  double t = 0;
  std::memcpy(&t, s.data() + bin + 8, 8);
  EXPECT_EQ(t, f.time);
  std::int64_t id4 = 0;
  std::memcpy(&id4, s.data() + bin + blocks[3].offset + 8 + 4 * 8, 8);
  EXPECT_EQ(id4, (std::int64_t{1} << 40) - 4);
  EXPECT_EQ(blocks[5].type, "Float64");
  EXPECT_EQ(blocks[3].type, "Int64");
}

TEST_F(FrameIoTest, FailedWriteLeavesNoFile) {
  const std::string bad = (dir_ / "no_such_folder" / "f.vtp").string();
  EXPECT_THROW(write_vtp(bad, sample_frame(3)), std::runtime_error);
  EXPECT_FALSE(fs::exists(bad));
  EXPECT_FALSE(fs::exists(bad + ".tmp"));
  EXPECT_THROW(write_ply((dir_ / "no_such_folder" / "f.ply").string(), sample_frame(3)), std::runtime_error);
  EXPECT_THROW(write_pvd((dir_ / "no_such_folder" / "frames.pvd").string(), {}), std::runtime_error);
}

TEST_F(FrameIoTest, FailedOverwriteKeepsTheOldCompleteFile) {
  const Frame old_frame = sample_frame(4);
  write_vtp(file("f.vtp"), old_frame);
  const std::string before = slurp(file("f.vtp"));
  fs::create_directory(file("f.vtp.tmp"));  // the temporary file cannot be created
  EXPECT_THROW(write_vtp(file("f.vtp"), sample_frame(9)), std::runtime_error);
  EXPECT_EQ(slurp(file("f.vtp")), before);
}

TEST_F(FrameIoTest, ReadVtpRejectsMalformedFiles) {
  EXPECT_THROW(read_vtp(file("missing.vtp")), InputError);
  write_vtp(file("good.vtp"), sample_frame(6));
  const std::string good = slurp(file("good.vtp"));
  auto write = [&](const std::string& name, const std::string& bytes) {
    std::ofstream(file(name), std::ios::binary) << bytes;
    return file(name);
  };
  // Truncated in the binary part, in the header, and empty.
  EXPECT_THROW(read_vtp(write("t1.vtp", good.substr(0, good.size() - 60))), InputError);
  EXPECT_THROW(read_vtp(write("t2.vtp", good.substr(0, 200))), InputError);
  EXPECT_THROW(read_vtp(write("t3.vtp", "")), InputError);
  EXPECT_THROW(read_vtp(write("t4.vtp", "not xml at all")), InputError);
  // A declared point count that disagrees with the blocks.
  std::string wrong_n = good;
  wrong_n.replace(wrong_n.find("NumberOfPoints=\"6\""), 18, "NumberOfPoints=\"7\"");
  EXPECT_THROW(read_vtp(write("n.vtp", wrong_n)), InputError);
  // An offset past the end.
  std::string far = good;
  far.replace(far.find("offset=\"0\""), 10, "offset=\"999999\"");
  EXPECT_THROW(read_vtp(write("o.vtp", far)), InputError);
  // Another encoding.
  std::string b64 = good;
  b64.replace(b64.find("encoding=\"raw\""), 14, "encoding=\"base64\"");
  EXPECT_THROW(read_vtp(write("b.vtp", b64)), InputError);
}

TEST_F(FrameIoTest, ReadPlyRejectsMalformedFiles) {
  EXPECT_THROW(read_ply(file("missing.ply")), InputError);
  write_ply(file("good.ply"), sample_frame(6));
  const std::string good = slurp(file("good.ply"));
  std::ofstream(file("t.ply"), std::ios::binary) << good.substr(0, good.size() - 1);
  EXPECT_THROW(read_ply(file("t.ply")), InputError);
  std::ofstream(file("h.ply"), std::ios::binary) << "ply\nformat ascii 1.0\nelement vertex 1\nproperty double x\n";
  EXPECT_THROW(read_ply(file("h.ply")), InputError);  // no end_header
  std::ofstream(file("noz.ply"), std::ios::binary)
      << "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n";
  EXPECT_THROW(read_ply(file("noz.ply")), InputError);  // no z
}

// A PLY file from another tool: ascii, float coordinates, uchar colours, a face element.
TEST_F(FrameIoTest, ReadPlyFromAnotherTool) {
  std::ofstream(file("other.ply"), std::ios::binary)
      << "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nelement vertex 2\r\nproperty float x\r\n"
         "property float y\r\nproperty float z\r\nproperty float normal_x\r\nproperty float normal_y\r\n"
         "property float normal_z\r\nproperty uchar red\r\nelement face 1\r\n"
         "property list uchar int vertex_indices\r\nend_header\r\n"
         "0.5 1 2 0 0 1 255\r\n-3 4e2 0.25 1 0 0 7\r\n3 0 1 1\r\n";
  const Frame f = read_ply(file("other.ply"));
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f.time, 0.0);
  EXPECT_EQ(f.points, (std::vector<double>{0.5, 1, 2, -3, 400, 0.25}));
  ASSERT_EQ(f.arrays.size(), 2u);
  EXPECT_EQ(f.arrays[0].name, "normal");
  EXPECT_EQ(f.arrays[0].components, 3);
  EXPECT_EQ(f.arrays[0].reals, (std::vector<double>{0, 0, 1, 1, 0, 0}));
  EXPECT_EQ(f.arrays[1].name, "red");
  EXPECT_TRUE(f.arrays[1].integer);
  EXPECT_EQ(f.arrays[1].ints, (std::vector<std::int64_t>{255, 7}));
}

TEST_F(FrameIoTest, FrameDispatchByExtension) {
  const Frame f = sample_frame(3);
  write_frame(file("a.vtp"), f);
  write_frame(file("a.ply"), f);
  expect_bitwise_equal(read_frame(file("a.vtp")), read_frame(file("a.ply")));
  EXPECT_THROW(write_frame(file("a.txt"), f), std::invalid_argument);
}

TEST_F(FrameIoTest, WritersRejectInconsistentFrames) {
  Frame f = sample_frame(3);
  f.arrays[1].reals.pop_back();  // density: 2 values for 3 particles
  EXPECT_THROW(write_vtp(file("x.vtp"), f), std::invalid_argument);
  EXPECT_FALSE(fs::exists(file("x.vtp")));
}

TEST_F(FrameIoTest, PvdListsFramesWithTimes) {
  const std::vector<std::pair<double, std::string>> list = {
      {0.0, "frames/frame_000000.vtp"}, {0.1 + 0.2, "frames/frame_000010.vtp"}, {1e-3, "frames/a&b.vtp"}};
  write_pvd(file("frames.pvd"), list);
  EXPECT_EQ(read_pvd(file("frames.pvd")), list);
  const std::string s = slurp(file("frames.pvd"));
  EXPECT_NE(s.find("<VTKFile type=\"Collection\""), std::string::npos);
  EXPECT_NE(s.find("timestep=\"0.30000000000000004\" group=\"\" part=\"0\" file=\"frames/frame_000010.vtp\""),
            std::string::npos);
  EXPECT_NE(s.find("file=\"frames/a&amp;b.vtp\""), std::string::npos);
}

}  // namespace
}  // namespace sph::io
