// Minimal host program: loads a scene, builds the system, steps it and prints the time and
// the kinetic energy after each step. Only the installed public headers are used.
//   usage: sph_host SCENE [STEPS]
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "common/scene_parse.h"  // sph::load_scene
#include "common/types.h"        // sph::InputError
#include "fluids/statistics.h"   // sph::kinetic_energy
#include "fluids/system.h"       // sph::System
#include "runner/build.h"        // sph::default_material_registry, sph::build_system

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: %s SCENE [STEPS]\n", argv[0]);
    return 2;
  }
  const std::string scene_path = argv[1];
  const long steps = argc == 3 ? std::strtol(argv[2], nullptr, 10) : 10;
  if (steps <= 0) {
    std::fprintf(stderr, "STEPS must be a positive integer, got '%s'\n", argv[2]);
    return 2;
  }
  try {
    const auto registry = sph::default_material_registry();
    const auto scene = sph::load_scene(scene_path, registry);
    auto system = sph::build_system(scene);
    for (long i = 0; i < steps; ++i) {
      system->step();
      std::printf("step %ld  time %.6g s  kinetic energy %.9g J\n", i + 1,
                  static_cast<double>(system->time()),
                  static_cast<double>(sph::kinetic_energy(system->particles())));
    }
  } catch (const sph::InputError& e) {
    std::fprintf(stderr, "bad input: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
