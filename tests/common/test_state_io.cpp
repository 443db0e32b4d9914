// The checkpoint archive: what is written is read back bit for bit, and a damaged file is an
// error, never a misread or a huge allocation.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/particles.h"
#include "common/state_io.h"

namespace sph {
namespace {

struct Sample {
  std::string name;
  std::vector<std::pair<long, double>> pairs;
  std::optional<Vec3> where;
};
template <class Archive>
void state_fields(Archive& a, Sample& s) {
  a(s.name), a(s.pairs), a(s.where);
}

TEST(StateIo, RoundTripKeepsEveryBit) {
  ParticleSet p;
  p.add(Vec3(0.1, -2, 3e-300), Vec3(std::numeric_limits<double>::denorm_min(), 0, -0.0), 1.5, 2, kFixed);
  p.add(Vec3(std::nan(""), 1, 2), Vec3::Zero(), 2.5, 0);
  p.density = {1000.25, -1};
  p.attributes["gamma"] = {0.3, 0.85};
  std::vector<Mat3> rotations{Mat3::Identity(), Mat3::Random()};
  std::vector<Sample> samples{{"disk", {{3, 0.25}, {-7, 1e300}}, Vec3(1, 2, 3)}, {"", {}, std::nullopt}};
  std::map<std::string, std::vector<Real>> map{{"a", {1, 2}}, {"b", {}}};

  StateWriter w;
  w.section("test");
  w(p), w(rotations), w(samples), w(map), w(std::uint8_t{7});
  StateReader r(w.data(), "memory");
  ParticleSet q;
  std::vector<Mat3> rotations_back;
  std::vector<Sample> samples_back;
  std::map<std::string, std::vector<Real>> map_back;
  std::uint8_t seven = 0;
  r.section("test");
  r(q), r(rotations_back), r(samples_back), r(map_back), r(seven);
  EXPECT_TRUE(r.at_end());

  ASSERT_EQ(q.size(), 2u);
  // Bit for bit, NaN and signed zero included.
  EXPECT_EQ(std::memcmp(q.position.data(), p.position.data(), 2 * sizeof(Vec3)), 0);
  EXPECT_EQ(std::memcmp(q.velocity.data(), p.velocity.data(), 2 * sizeof(Vec3)), 0);
  EXPECT_TRUE(std::signbit(q.velocity[0].z()));
  EXPECT_EQ(q.flags, p.flags);
  EXPECT_EQ(q.id, p.id);
  EXPECT_EQ(q.next_id, p.next_id);
  EXPECT_EQ(q.density, p.density);
  EXPECT_EQ(q.attributes, p.attributes);
  EXPECT_EQ(rotations_back[1], rotations[1]);
  ASSERT_EQ(samples_back.size(), 2u);
  EXPECT_EQ(samples_back[0].name, "disk");
  EXPECT_EQ(samples_back[0].pairs, samples[0].pairs);
  ASSERT_TRUE(samples_back[0].where.has_value());
  EXPECT_EQ(*samples_back[0].where, Vec3(1, 2, 3));
  EXPECT_FALSE(samples_back[1].where.has_value());
  EXPECT_EQ(map_back, map);
  EXPECT_EQ(seven, 7);
}

TEST(StateIo, DamagedDataIsAnError) {
  StateWriter w;
  w.section("system");
  w(std::vector<double>(1000, 1.0));
  const std::string data = w.data();
  // Cut anywhere: truncated.
  for (std::size_t cut : {std::size_t{3}, std::size_t{20}, data.size() - 1}) {
    StateReader r(data.substr(0, cut), "cut");
    std::vector<double> v;
    EXPECT_THROW((r.section("system"), r(v)), StateError) << cut;
  }
  // The wrong section name.
  {
    StateReader r(data, "file");
    EXPECT_THROW(r.section("elastic"), StateError);
  }
  // A count far past the end of the file is refused before allocating.
  {
    StateWriter big;
    big(std::numeric_limits<std::size_t>::max() / 2);
    StateReader r(big.data(), "file");
    std::vector<double> v;
    EXPECT_THROW(r(v), StateError);
    EXPECT_TRUE(v.empty());
  }
}

}  // namespace
}  // namespace sph
