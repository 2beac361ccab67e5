// The fuzz targets as regression tests of every build (CTest "<target>:replay", label host, so
// the sanitizer build runs them too): a target's LLVMFuzzerTestOneInput on its seed inputs
// (tests/fuzz/seeds/<target>/, the folder given as argv[1]), on fixed mutations of each seed
// (truncations, flipped, inserted and deleted bytes) and on strings of the parsers' alphabet, all
// from a fixed seed. A broken invariant aborts and an unexpected exception terminates, failing
// the test. This checks that the targets and their source list (clps_fuzz_parsers in
// tests/CMakeLists.txt) build and run with the regular compiler, between the clang builds of
// scripts/test.sh's fuzz phase that explore further.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* bytes, size_t size);

namespace {

void run(const std::string& input) { LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(input.data()), input.size()); }

// What the parsers read: numbers, white space, separators, JSON, and the NULs fuzz_folder splits at.
const std::string kAlphabet = std::string("0123456789+-.eEinfa \t\n\r#,:{}[]\"") + '\0';

char anyByte(std::mt19937& rng) {
  return rng() % 4 == 0 ? static_cast<char>(rng() % 256) : kAlphabet[rng() % kAlphabet.size()];
}

std::string mutate(std::string s, std::mt19937& rng) {
  const int edits = 1 + static_cast<int>(rng() % 4);
  for (int e = 0; e < edits; ++e) {
    const size_t at = s.empty() ? 0 : rng() % (s.size() + 1);
    switch (rng() % 4) {
      case 0: s.resize(at); break;                           // truncated
      case 1: if (at < s.size()) s[at] = anyByte(rng); break;  // a byte changed
      case 2: s.insert(at, 1, anyByte(rng)); break;
      default: if (at < s.size()) s.erase(at, 1 + rng() % 8); break;
    }
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 || !std::filesystem::is_directory(argv[1])) {
    std::fprintf(stderr, "usage: %s SEED_FOLDER\n", argv[0]);
    return 2;
  }
  std::vector<std::string> seeds;
  for (const auto& entry : std::filesystem::directory_iterator(argv[1])) {
    std::ifstream in(entry.path(), std::ios::binary);
    seeds.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::mt19937 rng(20261224);
  size_t inputs = 0;
  run(std::string()), ++inputs;
  for (const std::string& seed : seeds) {
    run(seed), ++inputs;
    for (int i = 0; i < 400; ++i) run(mutate(seed, rng)), ++inputs;
  }
  for (int i = 0; i < 400; ++i) {
    std::string s(rng() % 256, ' ');
    for (char& c : s) c = anyByte(rng);
    run(s), ++inputs;
  }
  std::printf("%zu inputs (%zu seeds from %s) passed\n", inputs, seeds.size(), argv[1]);
  return seeds.empty() ? 1 : 0;  // a target without seeds would replay nothing of its format
}
