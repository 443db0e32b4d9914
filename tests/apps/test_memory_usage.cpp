// System::memory_usage: the breakdown `sph bench --memory` prints. Each array is counted at
// least at the size its contents need (a particle array n entries, the neighbour rows one
// index per neighbour), and a scene that no pass reads neighbours in holds no lists.
#include <gtest/gtest.h>

#include <string>

#include "common/scene_parse.h"
#include "runner/build.h"

namespace sph::test {
namespace {

std::unique_ptr<System> build(const std::string& scene, const std::vector<std::string>& overrides = {}) {
  return build_system(load_scene(std::string(SPH_SOURCE_DIR) + "/" + scene, default_material_registry(), overrides));
}

std::size_t part(const MemoryUsage& m, const std::string& name) {
  const auto it = m.parts().find(name);
  return it == m.parts().end() ? 0 : it->second;
}

std::size_t parts_starting(const MemoryUsage& m, const std::string& prefix) {
  std::size_t sum = 0;
  for (const auto& [name, bytes] : m.parts())
    if (name.compare(0, prefix.size(), prefix) == 0) sum += bytes;
  return sum;
}

TEST(MemoryUsage, AFluidSceneCountsItsParticlesAndNeighbourRows) {
  const auto system = build("scenes/fluids/dam_break.json");
  for (int s = 0; s < 3; ++s) system->step();
  const std::size_t n = system->particles().size();
  const MemoryUsage m = system->memory_usage();
  EXPECT_GE(part(m, "particles.position"), n * sizeof(Vec3));
  EXPECT_GE(part(m, "particles.velocity"), n * sizeof(Vec3));
  EXPECT_GE(part(m, "particles.mass"), n * sizeof(Real));
  EXPECT_GE(part(m, "particles.id"), n * sizeof(ParticleId));
  const NeighbourList& within_h = system->neighbours();
  ASSERT_GT(within_h.entries(), 10 * n);  // a dam break has full kernel supports
  EXPECT_GE(part(m, "neighbours.within_h.index"), within_h.entries() * sizeof(Index));
  // The candidates within h + skin are at least the neighbours within h.
  const NeighbourList& candidates = system->skin_lists().candidates();
  EXPECT_GE(candidates.entries(), within_h.entries());
  EXPECT_GE(part(m, "neighbours.verlet.candidates.index"), candidates.entries() * sizeof(Index));
  // The rebuild stages its rows in the storage of this step's rows: its per-chunk buffers
  // keep none between rebuilds.
  EXPECT_LE(part(m, "neighbours.verlet.candidates.build_blocks"), 64 * sizeof(NeighbourList::Block));
#if defined(__AVX2__)
  EXPECT_GE(part(m, "fluid_passes.force_input"), n * 8 * sizeof(Real));  // the vector pass packs its inputs
#else
  EXPECT_EQ(part(m, "fluid_passes.force_input"), 0u);  // the scalar pass reads the particles' own arrays
#endif
  EXPECT_EQ(parts_starting(m, "elastic."), 0u);
  std::size_t sum = 0;
  for (const auto& [name, bytes] : m.parts()) sum += bytes;
  EXPECT_EQ(m.total(), sum);
}

// Elastic only, without SPH pressure: no pass reads neighbour lists, so none are held (the
// constructor used to build them for frame 0 and keep them, unused, for the whole run).
TEST(MemoryUsage, AnElasticSceneWithoutPressureHoldsNoNeighbourLists) {
  const auto system = build("scenes/elastic/cantilever.json");
  for (int s = 0; s < 3; ++s) system->step();
  const MemoryUsage m = system->memory_usage();
  EXPECT_EQ(parts_starting(m, "neighbours."), 0u);
  EXPECT_EQ(part(m, "hash.sorted") + part(m, "hash.particle_cell"), 0u);  // (its cells are configured)
  EXPECT_TRUE(system->neighbours().offset.empty());
  // Its pairs are counted (a lattice body has at least 3 per particle, each two slot
  // indices), and the rotation and stress of every particle.
  const std::size_t n = system->particles().size();
  EXPECT_GE(part(m, "elastic.pairs"), 3 * n * 2 * sizeof(Index));
  EXPECT_GE(part(m, "elastic.state_matrices"), 2 * n * sizeof(Mat3));
  // Nothing tears there: no visibility is held (every pair sees fully).
  EXPECT_EQ(part(m, "elastic.visibility"), 0u);
}

}  // namespace
}  // namespace sph::test
