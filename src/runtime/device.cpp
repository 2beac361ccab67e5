#include "clps/runtime/device.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "clps/runtime/error.hpp"

namespace clps::cl {
namespace {

// A string property of a platform or device (clGetPlatformInfo, clGetDeviceInfo), without its NUL.
template <class Handle, class Info>
std::string infoString(cl_int (*get)(Handle, Info, size_t, void*, size_t*), const char* name, Handle h, Info what) {
  size_t n = 0;
  CLPS_CHECK_ERR(get(h, what, 0, nullptr, &n), name);
  std::string s(n, '\0');
  CLPS_CHECK_ERR(get(h, what, n, s.data(), nullptr), name);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}
std::string platformString(cl_platform_id p, cl_platform_info what) {
  return infoString(clGetPlatformInfo, "clGetPlatformInfo", p, what);
}
std::string deviceString(cl_device_id d, cl_device_info what) {
  return infoString(clGetDeviceInfo, "clGetDeviceInfo", d, what);
}

template <typename T>
T deviceValue(cl_device_id d, cl_device_info what) {
  T v{};
  CLPS_CHECK(clGetDeviceInfo(d, what, sizeof(T), &v, nullptr));
  return v;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

DeviceClass classify(cl_device_type type, const std::string& vendor) {
  if (type & CL_DEVICE_TYPE_CPU) return DeviceClass::Cpu;
  if (type & CL_DEVICE_TYPE_GPU) {
    const std::string v = lower(vendor);
    if (v.find("nvidia") != std::string::npos) return DeviceClass::NvidiaGpu;
    if (v.find("amd") != std::string::npos || v.find("advanced micro") != std::string::npos)
      return DeviceClass::AmdGpu;
    if (v.find("intel") != std::string::npos) return DeviceClass::IntelGpu;
    return DeviceClass::OtherGpu;
  }
  return DeviceClass::Other;
}

const char* kInstallHint =
    "no OpenCL platform found. On Debian or Ubuntu install the CPU driver PoCL and the ICD loader:\n"
    "  sudo apt-get install pocl-opencl-icd ocl-icd-libopencl1\n"
    "(scripts/bootstrap.sh does this), or install your GPU vendor's OpenCL driver.";

bool isIndex(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
}

}  // namespace

const char* deviceClassName(DeviceClass c) {
  switch (c) {
    case DeviceClass::Cpu: return "cpu";
    case DeviceClass::NvidiaGpu: return "nvidia-gpu";
    case DeviceClass::AmdGpu: return "amd-gpu";
    case DeviceClass::IntelGpu: return "intel-gpu";
    case DeviceClass::OtherGpu: return "gpu";
    case DeviceClass::Other: return "other";
  }
  return "other";
}

std::string DeviceInfo::typeName() const {
  std::string s;
  auto add = [&](cl_device_type bit, const char* n) {
    if (type & bit) s += (s.empty() ? "" : "|") + std::string(n);
  };
  add(CL_DEVICE_TYPE_CPU, "CPU");
  add(CL_DEVICE_TYPE_GPU, "GPU");
  add(CL_DEVICE_TYPE_ACCELERATOR, "ACCELERATOR");
  return s.empty() ? "OTHER" : s;
}

std::string DeviceInfo::label() const { return platformName + " / " + name; }

namespace {
// Why the user's POCL_CACHE_DIR cannot serve (PoCL then fails to start, which the ICD loader
// reports as "no platform"): "" when it is unset or a writable folder.
std::string poclCacheDirProblem() {
  const char* set = std::getenv("POCL_CACHE_DIR");
  if (!set || !*set) return "";
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(set, ec);
  if (ec) return std::string("POCL_CACHE_DIR=") + set + " cannot be created (" + ec.message() + ")";
  if (access(set, W_OK) != 0) return std::string("POCL_CACHE_DIR=") + set + " is not a writable folder";
  return "";
}

// With no device found: a bad POCL_CACHE_DIR is the likelier cause than a missing driver.
void throwIfPoclCacheDirIsBad() {
  if (const std::string cache = poclCacheDirProblem(); !cache.empty())
    throw DeviceError(cache + ": PoCL cannot start without a writable kernel cache (unset POCL_CACHE_DIR or point it "
                              "to a writable folder), so OpenCL found no device");
}
}  // namespace

std::string ensurePoclCacheDir() {
  if (const char* set = std::getenv("POCL_CACHE_DIR"); set && *set) return set;
  namespace fs = std::filesystem;
  std::vector<fs::path> candidates;
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg) candidates.push_back(fs::path(xdg) / "clps" / "pocl");
  if (const char* home = std::getenv("HOME"); home && *home) candidates.push_back(fs::path(home) / ".cache" / "clps" / "pocl");
  candidates.push_back(fs::temp_directory_path() / ("clps-pocl-cache-" + std::to_string(getuid())));
  for (const auto& dir : candidates) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (!ec && access(dir.c_str(), W_OK) == 0) {
      setenv("POCL_CACHE_DIR", dir.c_str(), 0);
      return dir.string();
    }
  }
  return {};  // PoCL then uses its own default; only start-up time suffers
}

std::vector<DeviceInfo> listDevices() {
  ensurePoclCacheDir();
  cl_uint nPlatforms = 0;
  const cl_int status = clGetPlatformIDs(0, nullptr, &nPlatforms);
  if (status == -1001 /* CL_PLATFORM_NOT_FOUND_KHR */ || (status == CL_SUCCESS && nPlatforms == 0)) {
    throwIfPoclCacheDirIsBad();
    throw DeviceError(kInstallHint);
  }
  CLPS_CHECK_ERR(status, "clGetPlatformIDs");
  std::vector<cl_platform_id> platforms(nPlatforms);
  CLPS_CHECK(clGetPlatformIDs(nPlatforms, platforms.data(), nullptr));

  std::vector<DeviceInfo> out;
  for (cl_platform_id p : platforms) {
    cl_uint nDevices = 0;
    const cl_int st = clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, nullptr, &nDevices);
    if (st == CL_DEVICE_NOT_FOUND || nDevices == 0) continue;
    CLPS_CHECK_ERR(st, "clGetDeviceIDs");
    std::vector<cl_device_id> ids(nDevices);
    CLPS_CHECK(clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, nDevices, ids.data(), nullptr));
    for (cl_device_id d : ids) {
      DeviceInfo info;
      info.index = static_cast<int>(out.size());
      info.platform = p;
      info.id = d;
      info.platformName = platformString(p, CL_PLATFORM_NAME);
      info.platformVersion = platformString(p, CL_PLATFORM_VERSION);
      info.name = deviceString(d, CL_DEVICE_NAME);
      info.vendor = deviceString(d, CL_DEVICE_VENDOR);
      info.version = deviceString(d, CL_DEVICE_VERSION);
      info.driverVersion = deviceString(d, CL_DRIVER_VERSION);
      info.openclCVersion = deviceString(d, CL_DEVICE_OPENCL_C_VERSION);
      info.type = deviceValue<cl_device_type>(d, CL_DEVICE_TYPE);
      info.deviceClass = classify(info.type, info.vendor);
      info.computeUnits = deviceValue<cl_uint>(d, CL_DEVICE_MAX_COMPUTE_UNITS);
      info.maxClockMHz = deviceValue<cl_uint>(d, CL_DEVICE_MAX_CLOCK_FREQUENCY);
      info.globalMemBytes = deviceValue<cl_ulong>(d, CL_DEVICE_GLOBAL_MEM_SIZE);
      info.localMemBytes = deviceValue<cl_ulong>(d, CL_DEVICE_LOCAL_MEM_SIZE);
      info.maxAllocBytes = deviceValue<cl_ulong>(d, CL_DEVICE_MAX_MEM_ALLOC_SIZE);
      info.maxWorkGroupSize = deviceValue<size_t>(d, CL_DEVICE_MAX_WORK_GROUP_SIZE);
      info.memBaseAddrAlignBytes = deviceValue<cl_uint>(d, CL_DEVICE_MEM_BASE_ADDR_ALIGN) / 8;
      const auto dims = deviceValue<cl_uint>(d, CL_DEVICE_MAX_WORK_ITEM_DIMENSIONS);
      info.maxWorkItemSizes.resize(dims);
      CLPS_CHECK(clGetDeviceInfo(d, CL_DEVICE_MAX_WORK_ITEM_SIZES, dims * sizeof(size_t),
                                 info.maxWorkItemSizes.data(), nullptr));
      info.preferredVectorWidthFloat = deviceValue<cl_uint>(d, CL_DEVICE_PREFERRED_VECTOR_WIDTH_FLOAT);
      info.nativeVectorWidthFloat = deviceValue<cl_uint>(d, CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT);
      info.fp64 = deviceValue<cl_device_fp_config>(d, CL_DEVICE_DOUBLE_FP_CONFIG) != 0;
      info.profiling = (deviceValue<cl_command_queue_properties>(d, CL_DEVICE_QUEUE_PROPERTIES) &
                        CL_QUEUE_PROFILING_ENABLE) != 0;
      out.push_back(std::move(info));
    }
  }
  if (out.empty()) {
    throwIfPoclCacheDirIsBad();
    throw DeviceError(std::string("OpenCL platforms exist but offer no device; ") + kInstallHint);
  }
  return out;
}

DeviceChoice selectDevice(const std::vector<DeviceInfo>& devices, const std::string& cliSelector,
                          const std::string& envSelector) {
  auto match = [&](const std::string& sel, const std::string& source) -> DeviceChoice {
    if (isIndex(sel)) {
      const long i = std::strtol(sel.c_str(), nullptr, 10);
      if (i >= 0 && i < static_cast<long>(devices.size())) return {devices[i], source};
    } else {
      for (const auto& d : devices)
        if (lower(d.label()).find(lower(sel)) != std::string::npos) return {d, source};
    }
    std::ostringstream msg;
    msg << "no OpenCL device matches " << source << " (an index or a substring of \"platform / device\"); found:";
    for (const auto& d : devices) msg << "\n  [" << d.index << "] " << d.label() << " (" << d.typeName() << ")";
    throw DeviceError(msg.str());
  };
  if (!cliSelector.empty()) return match(cliSelector, "--device " + cliSelector);
  if (!envSelector.empty()) return match(envSelector, "CLPS_DEVICE=" + envSelector);
  for (const auto& d : devices)
    if (d.type & CL_DEVICE_TYPE_GPU) return {d, "default (first GPU)"};
  return {devices.front(), "default (first device; no GPU found)"};
}

DeviceChoice selectDevice(const std::string& cliSelector) {
  const char* env = std::getenv("CLPS_DEVICE");
  return selectDevice(listDevices(), cliSelector, env ? env : "");
}

DeviceChoice selectDeviceForRank(const std::vector<DeviceInfo>& devices, const std::string& cliSelector,
                                 const std::string& envSelector, int localRank, int localRanks) {
  const bool fromCli = !cliSelector.empty();
  const std::string selector = fromCli ? cliSelector : envSelector;
  const std::string rankText = "rank " + std::to_string(localRank) + " of " + std::to_string(localRanks) + " on this node";
  if (selector.empty()) {
    std::vector<const DeviceInfo*> gpus;
    for (const auto& d : devices)
      if (d.type & CL_DEVICE_TYPE_GPU) gpus.push_back(&d);
    if (gpus.empty()) return {devices.front(), "default (first device; no GPU found), " + rankText};
    return {*gpus[static_cast<size_t>(localRank) % gpus.size()],
            "default (GPU " + std::to_string(localRank % static_cast<int>(gpus.size())) + " of " +
                std::to_string(gpus.size()) + "), " + rankText};
  }
  std::vector<std::string> items;
  std::stringstream list(selector);
  for (std::string item; std::getline(list, item, ',');) items.push_back(item);
  if (items.size() == 1) {
    auto c = selectDevice(devices, fromCli ? selector : "", fromCli ? "" : selector);
    c.reason += ", " + rankText;
    return c;
  }
  const std::string source = fromCli ? "--device " + selector : "CLPS_DEVICE=" + selector;
  if (static_cast<int>(items.size()) != localRanks)
    throw DeviceError(source + " lists " + std::to_string(items.size()) + " devices for the " +
                      std::to_string(localRanks) + " ranks on this node: give one per rank, or one for all");
  auto c = selectDevice(devices, fromCli ? items[localRank] : "", fromCli ? "" : items[localRank]);
  c.reason = "item " + std::to_string(localRank) + " of " + source + ", " + rankText;
  return c;
}

DeviceChoice selectDeviceForRank(const std::string& cliSelector, int localRank, int localRanks) {
  const char* env = std::getenv("CLPS_DEVICE");
  return selectDeviceForRank(listDevices(), cliSelector, env ? env : "", localRank, localRanks);
}

}  // namespace clps::cl
