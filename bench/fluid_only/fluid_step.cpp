// Does a fluid-only scene cost the same with the elastic material and the tearing subsystem
// compiled in (issue 3)? This source builds two programs that time the same dam break the
// same way:
//   sph_fluid_step_fluids_only  links sph_fluids alone; a registry with the fluid kind only,
//                               and a builder for box bodies of fluid (SPH_FLUIDS_ONLY);
//   sph_fluid_step_full         links sph_runner (elastic, fracture, every material kind)
//                               and builds the scene with build_system, as `sph run` does.
// Each prints the median ms per step with its spread and a checksum of the final state, which
// must agree between the two (same particles, same steps, same bits).
//
//   sph_fluid_step_... [--size 16k|64k] [--threads N] [--warmup N] [--steps N]
// bench/fluid_only/interleave.sh alternates the two (docs/performance.md, "Elastic material").
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/scene_parse.h"
#include "fluids/materials.h"
#include "fluids/system.h"
#ifdef SPH_FLUIDS_ONLY
#include "common/fill.h"
#else
#include "runner/build.h"
#endif

namespace {

#ifdef SPH_FLUIDS_ONLY
// The subset of build_system a fluid dam break needs: lattice-filled bodies of fluid with
// their masses. Anything else is refused, so the two programs cannot time different scenes.
std::unique_ptr<sph::System> build(const sph::Scene& scene) {
  if (!scene.regions.empty() || !scene.fixed.empty() || !scene.handles.empty() || !scene.emitters.empty())
    throw std::invalid_argument("the fluid-only builder takes bodies only");
  sph::SystemSetup setup;
  setup.scene = scene;
  for (const auto& m : scene.materials) setup.materials.push_back(sph::fluid_material_info(m.name, m.params));
  std::vector<sph::Real> spacing_of;
  for (std::size_t b = 0; b < scene.bodies.size(); ++b) {
    const sph::BodyDesc& body = scene.bodies[b];
    if (!body.shape) throw std::invalid_argument("the fluid-only builder fills shapes only");
    for (const auto& x : sph::fill_lattice(*body.shape, body.spacing, body.jitter, scene.solver.seed + b)) {
      setup.particles.add(x, body.velocity, 0, scene.material_index(body.material));
      spacing_of.push_back(body.spacing);
    }
  }
  sph::ParticleSet& p = setup.particles;
  for (std::size_t i = 0; i < p.size(); ++i)
    p.mass[i] = sph::lattice_mass(setup.materials[p.material[i]].rest_density, spacing_of[i] * scene.units.sim_scale,
                                  scene.solver.smoothing_radius);
  setup.handle_of.assign(p.size(), -1);
  return std::make_unique<sph::System>(std::move(setup));
}
sph::MaterialRegistry registry() {
  sph::MaterialRegistry r;
  sph::register_fluid_kind(r);
  return r;
}
constexpr const char* kBuild = "fluids only";
#else
std::unique_ptr<sph::System> build(const sph::Scene& scene) { return sph::build_system(scene); }
sph::MaterialRegistry registry() { return sph::default_material_registry(); }
constexpr const char* kBuild = "full (elastic and fracture linked)";
#endif

// FNV-1a over the bytes of positions and velocities: equal checksums, equal states.
std::uint64_t checksum(const sph::ParticleSet& p) {
  std::uint64_t h = 1469598103934665603ull;
  auto mix = [&](const void* data, std::size_t bytes) {
    const auto* c = static_cast<const unsigned char*>(data);
    for (std::size_t k = 0; k < bytes; ++k) h = (h ^ c[k]) * 1099511628211ull;
  };
  mix(p.position.data(), p.position.size() * sizeof(sph::Vec3));
  mix(p.velocity.data(), p.velocity.size() * sizeof(sph::Vec3));
  return h;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double at = q * static_cast<double>(v.size() - 1);
  const std::size_t k = static_cast<std::size_t>(at);
  return k + 1 < v.size() ? v[k] + (at - static_cast<double>(k)) * (v[k + 1] - v[k]) : v[k];
}

int usage(const char* program) {
  std::fprintf(stderr, "usage: %s [--size 16k|64k] [--threads N] [--warmup N] [--steps N]\n", program);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string size = "16k";
  long threads = 2, warmup = 20, steps = 300;
  for (int a = 1; a < argc; ++a) {
    const bool has_value = a + 1 < argc;
    if (!std::strcmp(argv[a], "--size") && has_value) size = argv[++a];
    else if (!std::strcmp(argv[a], "--threads") && has_value) threads = std::atol(argv[++a]);
    else if (!std::strcmp(argv[a], "--warmup") && has_value) warmup = std::atol(argv[++a]);
    else if (!std::strcmp(argv[a], "--steps") && has_value) steps = std::atol(argv[++a]);
    else return usage(argv[0]);
  }
  // The tanks of `make bench` and `sph bench` (docs/performance.md).
  std::vector<std::string> overrides;
  if (size == "16k") overrides = {"bodies.0.shape.max=[25,40,31.25]", "domain.max=[75,40,50]"};
  else if (size == "64k") overrides = {"bodies.0.shape.max=[50,80,31.25]", "domain.max=[150,80,50]"};
  else return usage(argv[0]);
  if (threads < 1 || warmup < 0 || steps < 1) return usage(argv[0]);
  omp_set_num_threads(static_cast<int>(threads));

  const std::string path = std::string(SPH_SOURCE_DIR) + "/scenes/fluids/dam_break.json";
  std::unique_ptr<sph::System> system;
  try {
    system = build(sph::load_scene(path, registry(), overrides));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", argv[0], e.what());
    return 1;
  }
  for (long s = 0; s < warmup; ++s) system->step();
  std::vector<double> ms(static_cast<std::size_t>(steps));
  for (auto& t : ms) {
    const auto t0 = std::chrono::steady_clock::now();
    system->step();
    t = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  std::printf("%s: %zu particles, %ld threads, steps %ld to %ld: median %.3f ms/step, p25-p75 %.3f-%.3f, "
              "checksum %016llx\n",
              kBuild, system->particles().size(), threads, warmup, warmup + steps, percentile(ms, 0.5),
              percentile(ms, 0.25), percentile(ms, 0.75), static_cast<unsigned long long>(checksum(system->particles())));
  return 0;
}
