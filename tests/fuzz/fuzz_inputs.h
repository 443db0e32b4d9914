// What each fuzz target does with one input, shared by the libFuzzer targets (tests/fuzz/)
// and by the regular test that replays the seeds and the inputs that once crashed
// (tests/apps/test_fuzz_inputs.cpp). Each returns true when the input was accepted, false
// when it was refused with an exception; anything else (a crash, a sanitizer report, an
// exception that is no std::exception) is a bug.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

#include "common/frame_io.h"
#include "common/particle_file.h"
#include "common/scene_parse.h"
#include "common/shapes.h"
#include "runner/build.h"

namespace sph::fuzz {

// Scene text through the JSON parser, validation and the build, under a 20,000-particle budget.
inline bool scene_input(const std::uint8_t* data, std::size_t size) {
  static const MaterialRegistry registry = default_material_registry();
  try {
    const nlohmann::json j = parse_json_text(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
    build_system(parse_scene(j, "/tmp/fuzz.json", registry), BuildOptions{20000});
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

// The bytes in a scratch file with the given extension, for the readers that open paths. The file
// is removed when the input is done, so a long fuzzing run or a test replay leaves nothing in /tmp.
class ScratchFile {
 public:
  ScratchFile(const std::uint8_t* data, std::size_t size, const std::string& tag, const std::string& ext)
      : path_("/tmp/sph_fuzz_" + tag + "_" + std::to_string(::getpid()) + ext) {
    std::ofstream(path_, std::ios::binary)
        .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  ~ScratchFile() { std::remove(path_.c_str()); }
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Particle files: the first byte picks PLY (odd) or CSV (even), the rest is the file.
inline bool particle_file_input(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return false;
  const ScratchFile file(data + 1, size - 1, "particles", data[0] & 1 ? ".ply" : ".csv");
  try {
    io::read_particle_file(file.path());
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

// OBJ meshes for mesh shapes (first byte % 3 == 0), VTP frames (1) and PLY frames (2).
inline bool mesh_file_input(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return false;
  static const char* kExtensions[] = {".obj", ".vtp", ".ply"};
  const int kind = data[0] % 3;
  const ScratchFile file(data + 1, size - 1, "mesh", kExtensions[kind]);
  try {
    if (kind == 0) load_obj_mesh(file.path(), 1.0, Vec3::Zero());
    else io::read_frame(file.path());
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace sph::fuzz
