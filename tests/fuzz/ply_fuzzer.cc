// libFuzzer target: PLY meshes, ASCII and binary little/big endian, through ParsePly.
// Any input must parse into a sound result or throw InputError (see parse_input.h).

#include <cstddef>
#include <cstdint>

#include "fuzz/parse_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return facefit::fuzz::RunOneInput(&facefit::fuzz::ParsePlyInput, data, size);
}
