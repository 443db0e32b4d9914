// Quality presets through `sph run`: scene.json records what the preset chose, the elastic
// kind's neighbour caps among it, and the spacing scale changes the particle count as the
// cube of its inverse.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli_helpers.h"

namespace sph::test {
namespace {

TEST(QualityPresets, ShapeTheJellyAsDocumented) {
  struct Expect {
    const char* level;
    nlohmann::json neighbours;
    double courant;
    const char* fluid_precision;
  };
  const Expect levels[] = {
      {"interactive", 12, 0.6, "single"}, {"balanced", 20, 0.4, "double"}, {"accurate", "all", 0.25, "double"}};
  long plain_particles = 0;
  {
    TempDir run("quality_none");
    ASSERT_EQ(run_sph("run " + source_path("scenes/elastic/jelly_drop.json") + " --steps 0 --quiet --out " + run.str()).exit_code, 0);
    plain_particles = nlohmann::json::parse(read_text(run.path / "summary.json"))["particles"]["total"];
  }
  for (const Expect& e : levels) {
    TempDir run(std::string("quality_") + e.level);
    const CommandResult r = run_sph("run " + source_path("scenes/elastic/jelly_drop.json") + " --steps 0 --quiet --set 'quality=\"" +
                                    e.level + "\"' --out " + run.str());
    ASSERT_EQ(r.exit_code, 0) << r.out;
    const auto scene = nlohmann::json::parse(read_text(run.path / "scene.json"));
    EXPECT_EQ(scene["quality"], e.level);
    EXPECT_EQ(scene["materials"]["jelly"]["neighbours"], e.neighbours) << e.level;
    EXPECT_EQ(scene["solver"]["dt_policy"], "adaptive");
    EXPECT_EQ(scene["solver"]["courant"], e.courant);
    EXPECT_EQ(scene["solver"]["fluid_precision"], e.fluid_precision);
    const double scale = scene["solver"]["spacing_scale"];
    const long particles = nlohmann::json::parse(read_text(run.path / "summary.json"))["particles"]["total"];
    // An 8 x 8 x 10 block: the count goes as 1 / scale^3, to the lattice's rounding.
    EXPECT_NEAR(particles * scale * scale * scale / plain_particles, 1.0, 0.25) << e.level << ": " << particles;
  }
}

}  // namespace
}  // namespace sph::test
