#include "clps/runtime/kernel_sources.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "clps/runtime/error.hpp"
#include "runtime/kernel_sources_table.hpp"

namespace clps::cl {

std::string kernelSource(const std::string& fileName) {
  if (const char* dir = std::getenv("CLPS_KERNEL_DIR"); dir && *dir) {
    const std::string path = std::string(dir) + "/" + fileName;
    std::ifstream in(path, std::ios::binary);
    if (!in) throw clps::Error("CLPS_KERNEL_DIR is set, but " + path + " cannot be read");
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  for (const auto* k = detail::kEmbeddedKernels; k->fileName; ++k)
    if (fileName == k->fileName) return k->source;
  throw clps::Error("no kernel source named " + fileName + " is embedded in this build");
}

std::vector<std::string> kernelFamilies() {
  std::vector<std::string> out;
  for (const auto* k = detail::kEmbeddedKernels; k->fileName; ++k) {
    const std::string name = k->fileName;
    if (name.size() > 3 && name.compare(name.size() - 3, 3, ".cl") == 0) out.push_back(name.substr(0, name.size() - 3));
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace clps::cl
