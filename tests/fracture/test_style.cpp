// Style control, measured (paper Figure 1b against 1c): on the 24,000-particle Figure 1
// analogue, a soft tear (gamma 0.3) leaves a rougher crack surface than a rigid one (gamma
// 0.85). Roughness: the RMS distance, in kernel supports, of the midpoints of the broken
// pairs that joined the two halves from their best-fit plane (Tearing::crack_roughness).
#include <gtest/gtest.h>

#include <fstream>

#include "fracture_helpers.h"

namespace sph::test {
namespace {

struct Tear {
  Real roughness = 0;
  long crack_pairs = 0;
  std::size_t largest = 0, second = 0, particles = 0;
};

Tear run_scene(const std::string& file) {
  std::ifstream in(source_path(file));
  const Scene scene = parse_scene(nlohmann::json::parse(in), source_path(file), default_material_registry());
  auto system = build_system(scene);
  const long steps = std::lround(*scene.solver.duration / scene.solver.dt);
  run_steps(*system, static_cast<int>(steps));
  Tear t;
  t.roughness = tearing_of(*system).crack_roughness(*system, &t.crack_pairs);
  const auto label = elastic_of(*system).piece_labels();
  t.largest = std::count(label.begin(), label.end(), 0);
  t.second = std::count(label.begin(), label.end(), 1);
  t.particles = label.size();
  return t;
}

TEST(TearStyle, ASoftTearIsRougherThanARigidOne) {
  const Tear rigid = run_scene("scenes/tearing/stylised_tear.json");
  const Tear soft = run_scene("scenes/tearing/stylised_tear_soft.json");
  std::printf("crack roughness: gamma 0.85 %.3f h (%ld pairs), gamma 0.3 %.3f h (%ld pairs)\n", rigid.roughness,
              rigid.crack_pairs, soft.roughness, soft.crack_pairs);
  for (const Tear& t : {rigid, soft}) {
    // Torn in two halves (each with at least 40% of the particles), across the whole section.
    EXPECT_GT(t.second, 0.4 * t.particles);
    EXPECT_GT(t.largest, 0.4 * t.particles);
    EXPECT_GT(t.crack_pairs, 1000);
    // A tear, not a shattering: the crack surface is within a few supports of a plane.
    EXPECT_LT(t.roughness, 2.0);
  }
  EXPECT_GT(soft.roughness, 1.15 * rigid.roughness);
}

}  // namespace
}  // namespace sph::test
