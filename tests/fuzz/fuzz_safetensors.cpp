// libFuzzer target: the safetensors reader (src/nn/safetensors.cpp) on arbitrary bytes. It must
// either throw clps::Error or return a file whose every tensor reads back with exactly as many
// values as its shape says, within the bytes it was given.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "clps/nn/safetensors.hpp"
#include "clps/runtime/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* bytes, size_t size) {
  try {
    const auto f = clps::nn::SafetensorsFile::parse(std::string(reinterpret_cast<const char*>(bytes), size), "fuzz");
    uint64_t total = 0;
    for (const auto& name : f.names()) {
      const auto& info = f.info(name);
      const auto values = f.doubles(name);
      if (values.size() != info.elementCount() || info.end - info.begin != values.size() * (info.dtype == clps::nn::SafetensorsDType::F32 ? 4 : 8))
        std::abort();
      total += info.end - info.begin;
    }
    if (total > size) std::abort();
  } catch (const clps::Error&) {
  }
  return 0;
}
