// libFuzzer target: scene text through the JSON parser, validation and build_system.
#include "fuzz_inputs.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sph::fuzz::scene_input(data, size);
  return 0;
}
