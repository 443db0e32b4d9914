#include "common/particle_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>

namespace sph::io {
namespace {

namespace fs = std::filesystem;

class ParticleFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("sph_particle_file_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& bytes) const {
    const std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  // The message of the InputError that reading `text` as a CSV file raises ("" if none).
  std::string csv_error(const std::string& text) const {
    try {
      read_particle_file(write("bad.csv", text));
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(ParticleFileTest, CsvWithAttributesMaterialAndComments) {
  const auto p = write("body.csv",
                       "# particles of a test body\n"
                       "temperature, z, material, x, y\n"
                       "\n"
                       "300, 3, jelly, 1, 2\n"
                       "  # a comment between rows\n"
                       "-1.5e2,+0.25,water,-4,5e-1\r\n");
  const ParticleFileData d = read_particle_file(p);
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d.positions[0], Vec3(1, 2, 3));
  EXPECT_EQ(d.positions[1], Vec3(-4, 0.5, 0.25));
  EXPECT_EQ(d.material, (std::vector<std::string>{"jelly", "water"}));
  ASSERT_EQ(d.attributes.size(), 1u);
  EXPECT_EQ(d.attributes.at("temperature"), (std::vector<double>{300, -150}));
}

TEST_F(ParticleFileTest, CsvWithoutMaterialAndExactDecimals) {
  const ParticleFileData d = read_particle_file(write("a.csv", "x,y,z\n0.1,0.2,0.30000000000000004\n"));
  ASSERT_EQ(d.size(), 1u);
  EXPECT_TRUE(d.material.empty());
  EXPECT_TRUE(d.attributes.empty());
  EXPECT_EQ(d.positions[0].x(), 0.1);
  EXPECT_EQ(d.positions[0].z(), 0.1 + 0.2);  // parsed to the nearest double, not approximately
}

TEST_F(ParticleFileTest, CsvHeaderOnlyIsZeroParticles) {
  const ParticleFileData d = read_particle_file(write("h.csv", "# nothing yet\nx,y,z,mass\n"));
  EXPECT_EQ(d.size(), 0u);
  EXPECT_EQ(d.attributes.at("mass").size(), 0u);
}

TEST_F(ParticleFileTest, CsvErrorsNameTheLineAndColumn) {
  EXPECT_THROW(read_particle_file((dir_ / "missing.csv").string()), InputError);

  EXPECT_NE(csv_error("").find("empty particle file"), std::string::npos);
  EXPECT_NE(csv_error("# only a comment\n\n").find("empty particle file"), std::string::npos);

  const std::string no_z = csv_error("# c\nx,y,w\n1,2,3\n");
  EXPECT_NE(no_z.find("line 2"), std::string::npos) << no_z;
  EXPECT_NE(no_z.find("\"z\""), std::string::npos) << no_z;

  const std::string count = csv_error("x,y,z\n1,2,3\n1,2\n");
  EXPECT_NE(count.find("line 3"), std::string::npos) << count;
  EXPECT_NE(count.find("2 columns"), std::string::npos) << count;

  const std::string word = csv_error("x,y,z\n1,2,3\n\n4,five,6\n");
  EXPECT_NE(word.find("line 4, column 2 (y)"), std::string::npos) << word;
  EXPECT_NE(word.find("'five' is not a number"), std::string::npos) << word;

  const std::string partial = csv_error("x,y,z\n1,2,3abc\n");
  EXPECT_NE(partial.find("line 2, column 3 (z)"), std::string::npos) << partial;

  const std::string nan = csv_error("x,y,z,m\n1,2,3,nan\n");
  EXPECT_NE(nan.find("line 2, column 4 (m)"), std::string::npos) << nan;
  EXPECT_NE(nan.find("not finite"), std::string::npos) << nan;

  const std::string inf = csv_error("x,y,z\n-inf,2,3\n");
  EXPECT_NE(inf.find("line 2, column 1 (x)"), std::string::npos) << inf;

  const std::string huge = csv_error("x,y,z\n1e999,2,3\n");
  EXPECT_NE(huge.find("line 2, column 1 (x)"), std::string::npos) << huge;

  const std::string empty_field = csv_error("x,y,z\n1,,3\n");
  EXPECT_NE(empty_field.find("line 2, column 2 (y)"), std::string::npos) << empty_field;

  const std::string dup = csv_error("x,y,z,x\n");
  EXPECT_NE(dup.find("line 1, column 4"), std::string::npos) << dup;

  // The error starts with the file name.
  EXPECT_EQ(word.rfind((dir_ / "bad.csv").string(), 0), 0u) << word;
}

TEST_F(ParticleFileTest, UnknownExtensionIsRejected) {
  EXPECT_THROW(read_particle_file(write("a.txt", "x,y,z\n")), InputError);
}

TEST_F(ParticleFileTest, AsciiPly) {
  const auto p = write("a.ply",
                       "ply\nformat ascii 1.0\ncomment hand made\nelement vertex 3\n"
                       "property float x\nproperty float y\nproperty float z\n"
                       "property uchar red\nproperty double temperature\n"
                       "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                       "0 0 0 255 1.5\n1 0.5 -2 0 2.5\n0.25 8 1e1 7 -3\n3 0 1 2\n");
  const ParticleFileData d = read_particle_file(p);
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d.positions[1], Vec3(1, 0.5, -2));
  EXPECT_EQ(d.positions[2], Vec3(0.25, 8, 10));
  EXPECT_TRUE(d.material.empty());
  EXPECT_EQ(d.attributes.at("red"), (std::vector<double>{255, 0, 7}));
  EXPECT_EQ(d.attributes.at("temperature"), (std::vector<double>{1.5, 2.5, -3}));
}

template <class T>
void put(std::string& s, T v) {
  char b[sizeof v];
  std::memcpy(b, &v, sizeof v);
  s.append(b, sizeof v);
}

TEST_F(ParticleFileTest, BinaryPlyWithFloatCoordinatesAndAFaceElementFirst) {
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uchar int vertex_indices\n"
      "element vertex 2\nproperty float x\nproperty float y\nproperty float z\nproperty int label\n"
      "property list uchar float ignored\nproperty double mass\nend_header\n";
  put<std::uint8_t>(s, 3);  // the face: 3 indices
  for (int k : {0, 1, 1}) put<std::int32_t>(s, k);
  const float xyz[2][3] = {{0.5f, -1.0f, 2.0f}, {0.1f, 3.0f, -0.0f}};
  for (int i = 0; i < 2; ++i) {
    for (float c : xyz[i]) put(s, c);
    put<std::int32_t>(s, -7 + i);
    put<std::uint8_t>(s, 2);
    put(s, 9.0f);
    put(s, 9.0f);
    put(s, 0.125 * (i + 1));
  }
  const ParticleFileData d = read_particle_file(write("b.ply", s));
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d.positions[0], Vec3(0.5, -1, 2));
  EXPECT_EQ(d.positions[1].x(), static_cast<double>(0.1f));  // float widened exactly
  EXPECT_EQ(d.attributes.at("label"), (std::vector<double>{-7, -6}));
  EXPECT_EQ(d.attributes.at("mass"), (std::vector<double>{0.125, 0.25}));
  EXPECT_EQ(d.attributes.count("ignored"), 0u);

  // Cut one byte: the reader names the vertex where the file ends.
  try {
    read_particle_file(write("cut.ply", s.substr(0, s.size() - 1)));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("vertex 1, property mass"), std::string::npos) << e.what();
  }
}

TEST_F(ParticleFileTest, PlyRejectsNonFiniteAndMissingCoordinates) {
  EXPECT_THROW(read_particle_file(write("n.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                                 "property float y\nproperty float z\nend_header\n1 nan 2\n")),
               InputError);
  EXPECT_THROW(read_particle_file(write("m.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                                                 "property float y\nend_header\n1 2\n")),
               InputError);
  EXPECT_THROW(read_particle_file(write("t.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
                                                 "property float y\nproperty float z\nend_header\n1 2 3\n")),
               InputError);
}

}  // namespace
}  // namespace sph::io
