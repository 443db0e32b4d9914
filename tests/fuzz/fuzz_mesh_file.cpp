// libFuzzer target: OBJ meshes, VTP and PLY frames (the first byte picks the reader).
#include "fuzz_inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sph::fuzz::mesh_file_input(data, size);
  return 0;
}
