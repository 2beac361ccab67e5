#include "clps/runtime/kernel_sources.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "clps/runtime/device.hpp"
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

namespace {

// Device-class defines. Kernel families read these (each .cl file's header comment lists the ones
// it uses); add an entry here when a kernel gains a tunable. Values are what measured best.
//   CLPS_VEC      float vector width of the explicit-vector code paths (float16 on AVX-512 PoCL)
//   CLPS_WG       preferred 1-D work-group size
//   CLPS_IS_CPU   1 on CPU devices (work-items are loop iterations: favour long per-item work)
const std::map<DeviceClass, std::map<std::string, std::string>>& defineTable() {
  static const std::map<DeviceClass, std::map<std::string, std::string>> table = {
      {DeviceClass::Cpu, {{"CLPS_VEC", "16"}, {"CLPS_WG", "16"}, {"CLPS_IS_CPU", "1"}}},
      {DeviceClass::NvidiaGpu, {{"CLPS_VEC", "4"}, {"CLPS_WG", "128"}, {"CLPS_IS_CPU", "0"}}},
      {DeviceClass::AmdGpu, {{"CLPS_VEC", "4"}, {"CLPS_WG", "64"}, {"CLPS_IS_CPU", "0"}}},
      {DeviceClass::IntelGpu, {{"CLPS_VEC", "4"}, {"CLPS_WG", "64"}, {"CLPS_IS_CPU", "0"}}},
      {DeviceClass::OtherGpu, {{"CLPS_VEC", "4"}, {"CLPS_WG", "64"}, {"CLPS_IS_CPU", "0"}}},
      {DeviceClass::Other, {{"CLPS_VEC", "4"}, {"CLPS_WG", "64"}, {"CLPS_IS_CPU", "0"}}},
  };
  return table;
}

}  // namespace

std::string deviceDefines(const DeviceInfo& device) {
  auto defines = defineTable().at(device.deviceClass);
  if (const char* over = std::getenv("CLPS_DEFINES"); over && *over) {
    std::istringstream in(over);
    std::string item;
    while (in >> item) {
      const auto eq = item.find('=');
      if (eq == std::string::npos) defines[item] = "1";
      else defines[item.substr(0, eq)] = item.substr(eq + 1);
    }
  }
  std::string out;
  for (const auto& [name, value] : defines) out += "-D" + name + "=" + value + " ";
  return out;
}

}  // namespace clps::cl
