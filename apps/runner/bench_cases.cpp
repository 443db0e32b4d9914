#include "runner/bench_cases.h"

#include <filesystem>

#include "common/scene_parse.h"
#include "runner/build.h"

namespace sph::bench {

namespace {

// The FLUIDS dam break (scenes/fluids/dam_break.json) with a wider and longer column, not a
// finer lattice: spacing 1.25 and h = 2.5 scene units stay as shipped, so every particle does
// the same work whatever the count. nx x ny x 25 particles; the tank is three columns long.
// Every size times the same steps (20 to 120: the column collapsing), so their costs per
// particle-step compare.
BenchCase dam_break(const std::string& name, int nx, int ny, bool in_quick = false) {
  const double spacing = 1.25;
  const double x = nx * spacing, y = ny * spacing;
  auto num = [](double v) {
    std::string s = std::to_string(v);
    s.erase(s.find_last_not_of('0') + 1);  // "25.000000" -> "25."
    if (s.back() == '.') s.pop_back();
    return s;
  };
  return {.name = name,
          .scene = "scenes/fluids/dam_break.json",
          .overrides = {"bodies.0.shape.max=[" + num(x) + "," + num(y) + ",31.25]",
                        "domain.max=[" + num(3 * x) + "," + num(y) + ",50]"},
          .particles = static_cast<long>(nx) * ny * 25,
          .warmup_steps = 20,
          .timed_steps = 100,
          .in_quick = in_quick};
}

std::vector<BenchCase> make_cases() {
  std::vector<BenchCase> cases;
  // The fluid at the sizes the issue names (16k and 64k as in bench/dam_break_bench.cpp).
  cases.push_back(dam_break("dam_break/16k", 20, 32));
  cases.push_back(dam_break("dam_break/64k", 40, 64));
  cases.push_back(dam_break("dam_break/256k", 80, 128));
  // The same two with the force sum's pair terms in floats (solver.fluid_precision).
  for (BenchCase c : {dam_break("dam_break/16k/single", 20, 32), dam_break("dam_break/64k/single", 40, 64)}) {
    c.overrides.push_back("solver.fluid_precision=\"single\"");
    cases.push_back(c);
  }
  // Elastic only: 40 x 30 x 20 falling onto the floor.
  cases.push_back({.name = "elastic_block/24k",
                   .scene = "bench/scenes/elastic_block_24k.json",
                   .particles = 24000,
                   .warmup_steps = 20,
                   .timed_steps = 100,
                   .in_quick = true});
  // The Figure 1 analogue, 40 x 30 x 20. Its tear starts near step 110 and the halves are
  // apart by step 250, so steps 100 to 250 are timed. "off" drops the tearing block, the
  // threshold maps and the notch, so the tearing pass is not built (as bench/tearing_bench.cpp).
  cases.push_back({.name = kTearingOnCase,
                   .scene = "scenes/tearing/stylised_tear.json",
                   .particles = 24000,
                   .warmup_steps = 100,
                   .timed_steps = 150,
                   .in_quick = true});
  cases.push_back({.name = kTearingOffCase,
                   .scene = "scenes/tearing/stylised_tear.json",
                   .remove = {"materials.jelly.tearing", "regions", "cut_paths"},
                   .particles = 24000,
                   .warmup_steps = 100,
                   .timed_steps = 150,
                   .in_quick = true});
  // Fluid and solid in one loop: 60 x 40 x 20 water and a 12^3 jelly cube landing on it.
  cases.push_back({.name = "jelly_in_pool/50k",
                   .scene = "bench/scenes/jelly_in_pool_50k.json",
                   .particles = 60 * 40 * 20 + 12 * 12 * 12,
                   .warmup_steps = 20,
                   .timed_steps = 100});
  // Cost per particle-step from 10k to 1M: the same dam break, only wider and longer.
  for (BenchCase c : {dam_break("dam_break_scaling/10k", 20, 20, true), dam_break("dam_break_scaling/30k", 30, 40),
                      dam_break("dam_break_scaling/100k", 50, 80), dam_break("dam_break_scaling/300k", 100, 120),
                      dam_break("dam_break_scaling/1m", 200, 200)}) {
    c.scaling_sweep = true;
    cases.push_back(c);
  }
  return cases;
}

// Removes the key at a dotted path of object keys ("materials.jelly.tearing").
void remove_key(nlohmann::json& j, const std::string& dotted, const std::string& file) {
  nlohmann::json* node = &j;
  std::string::size_type start = 0;
  for (;;) {
    const auto dot = dotted.find('.', start);
    const std::string key = dotted.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!node->is_object() || !node->contains(key)) throw InputError(file, dotted + ": no such key to remove");
    if (dot == std::string::npos) {
      node->erase(key);
      return;
    }
    node = &(*node)[key];
    start = dot + 1;
  }
}

}  // namespace

const std::vector<BenchCase>& bench_cases() {
  static const std::vector<BenchCase> cases = make_cases();
  return cases;
}

Scene load_case_scene(const BenchCase& c, const std::string& root) {
  const std::string path = (std::filesystem::path(root) / c.scene).string();
  nlohmann::json j = read_json_file(path);
  for (const auto& key : c.remove) remove_key(j, key, path);
  for (const auto& kv : c.overrides) apply_set(j, kv, path);
  return parse_scene(j, path, default_material_registry());
}

}  // namespace sph::bench
