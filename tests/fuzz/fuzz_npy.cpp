// libFuzzer target: the .npy reader (clps-integrate's normal maps) on arbitrary bytes. parseNpy
// must either return an array whose size is the product of its shape or throw
// clps::ps::InputError; a shape whose size overflows, a header longer than the file or a payload
// of the wrong length must never crash, allocate without bound or return short data.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "clps/ps/dataset_io.hpp"
#include "clps/ps/outputs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* bytes, size_t size) {
  const std::string b(reinterpret_cast<const char*>(bytes), size);
  std::vector<size_t> shape;
  try {
    const std::vector<float> v = clps::ps::parseNpy(b, "normals.npy", shape);
    size_t count = 1;
    for (const size_t d : shape) count *= d;
    if (count != v.size() || v.size() * sizeof(float) > b.size()) std::abort();
    // What it read, written again, reads back the same (bytes: NaN payloads compare unequal).
    std::vector<size_t> again;
    const std::vector<float> w = clps::ps::parseNpy(clps::ps::encodeNpy(v, shape), "again.npy", again);
    if (again != shape || w.size() != v.size() || (!v.empty() && std::memcmp(w.data(), v.data(), v.size() * sizeof(float)) != 0))
      std::abort();
  } catch (const clps::ps::InputError&) {
  }
  return 0;
}
