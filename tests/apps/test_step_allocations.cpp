// Issue 7: no allocation inside the step. Every C++ allocation of this test executable is
// counted (the replaceable global operator new below), and a scene's steps after a
// warm-up must allocate nothing: the arrays, lists and scratch keep their capacity from
// step to step. (The warm-up covers the first rebuilds and renumberings, which size them.)
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <string>

#include "common/scene_parse.h"
#include "runner/build.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t align) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  const std::size_t a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) { return operator new(size, align); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace sph::test {
namespace {

struct Case {
  std::string scene;
  std::vector<std::string> overrides;
  long warmup, steps;
};

long allocations_in_steps(const Case& c) {
  const auto system = build_system(
      load_scene(std::string(SPH_SOURCE_DIR) + "/" + c.scene, default_material_registry(), c.overrides));
  for (long s = 0; s < c.warmup; ++s) system->step();
  const long before = g_allocations.load();
  for (long s = 0; s < c.steps; ++s) system->step();
  return g_allocations.load() - before;
}

// Fluid (with a moving wall), fluid and solid, a solid, and a tearing scene once its cut has
// run: after the warm-up every step reuses what the earlier ones allocated. The renumbering
// into cell order (solver.spatial_sort, at most every 20 steps) still allocates its
// permuted arrays, and a step in which a tear grows allocates for the pairs it reaches;
// those steps are left out here (docs/performance.md, "No allocation inside the step").
TEST(StepAllocations, StepsAllocateNothingBetweenRenumberings) {
  const Case cases[] = {
      {"scenes/fluids/dam_break.json", {"solver.spatial_sort=false"}, 60, 200},
      {"scenes/fluids/wave_pool.json", {"solver.spatial_sort=false"}, 60, 200},
      {"scenes/elastic/jelly_in_pool.json", {"solver.spatial_sort=false"}, 60, 200},
      {"scenes/elastic/cantilever.json", {}, 60, 200},
      // Its blade stroke runs over the first 0.2 s (40 steps); the strip then hangs.
      {"scenes/tearing/hanging_thread.json", {"solver.spatial_sort=false"}, 400, 200},
  };
  for (const Case& c : cases) EXPECT_EQ(allocations_in_steps(c), 0) << c.scene << ", " << c.steps << " steps";
}

}  // namespace
}  // namespace sph::test
