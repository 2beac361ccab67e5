// Platform and device enumeration and selection.
//
// Selection precedence (documented in docs/architecture.md and printed by clps-info):
//   1. an explicit selector, e.g. a tool's --device option;
//   2. the environment variable CLPS_DEVICE;
//   3. the default: the first GPU found, else the first device of any type.
// A selector is either a device index as listed by clps-info ("0", "1", ...) or a case-insensitive
// substring of "<platform name> / <device name>" (e.g. "pthread", "nvidia").
#pragma once

#include <CL/cl.h>

#include <string>
#include <vector>

namespace clps::cl {

enum class DeviceClass { Cpu, NvidiaGpu, AmdGpu, IntelGpu, OtherGpu, Other };
const char* deviceClassName(DeviceClass c);

struct DeviceInfo {
  int index = -1;  // position in listDevices(), across all platforms
  cl_platform_id platform = nullptr;
  cl_device_id id = nullptr;
  std::string platformName, platformVersion;
  std::string name, vendor, version, driverVersion, openclCVersion;
  cl_device_type type = 0;
  DeviceClass deviceClass = DeviceClass::Other;
  cl_uint computeUnits = 0, maxClockMHz = 0;
  cl_ulong globalMemBytes = 0, localMemBytes = 0, maxAllocBytes = 0;
  size_t maxWorkGroupSize = 0;
  size_t memBaseAddrAlignBytes = 128;  // sub-buffer offsets must be multiples of this
  std::vector<size_t> maxWorkItemSizes;
  cl_uint preferredVectorWidthFloat = 0, nativeVectorWidthFloat = 0;
  bool fp64 = false;
  bool profiling = false;
  bool classForced = false;  // class and limits set by CLPS_DEVICE_CLASS (kernel_params.hpp)

  // The float lanes the CPU row of the device table and the FMA probe take as native: 16 where
  // the device reports 16 (AVX-512), else 8 (AVX2; also narrower, where 8 lanes are two registers).
  int nativeFloatLanes() const { return nativeVectorWidthFloat >= 16 ? 16 : 8; }
  std::string typeName() const;  // "CPU", "GPU", "ACCELERATOR", ...
  std::string label() const;     // "<platform> / <device>", what substring selectors match
};

// Every device of every platform. Throws DeviceError (with how to install PoCL) when there is no
// platform at all. Sets POCL_CACHE_DIR first (see ensurePoclCacheDir).
std::vector<DeviceInfo> listDevices();

struct DeviceChoice {
  DeviceInfo device;
  std::string reason;  // "--device 1", "CLPS_DEVICE=nvidia", "default (first GPU)", ...
};

// Applies the precedence above. `cliSelector` empty means "not given on the command line".
// Throws DeviceError naming the selector and listing the devices found when nothing matches.
DeviceChoice selectDevice(const std::string& cliSelector = {});
DeviceChoice selectDevice(const std::vector<DeviceInfo>& devices, const std::string& cliSelector,
                          const std::string& envSelector);

// The device of one rank of a data-parallel run (clps-train under mpirun), rank `localRank` of
// the `localRanks` on its node. A selector (the same precedence) may be a comma-separated list,
// one per rank on the node ("0,2": rank 0 takes device 0, rank 1 device 2); a single selector is
// every rank's (a CPU device, shared). Without one, rank r takes the (r mod G)-th of the node's G
// GPUs, or the first device when there is none. Throws DeviceError when a list's length is not
// the number of ranks on the node.
DeviceChoice selectDeviceForRank(const std::vector<DeviceInfo>& devices, const std::string& cliSelector,
                                 const std::string& envSelector, int localRank, int localRanks);
DeviceChoice selectDeviceForRank(const std::string& cliSelector, int localRank, int localRanks);

// PoCL compiles kernels with LLVM at run time (about 1 s a program cold); its on-disk cache makes
// the second run start in milliseconds. When the user has not set POCL_CACHE_DIR, point it at
// $XDG_CACHE_HOME/clps/pocl (or ~/.cache/clps/pocl, or a per-user folder under /tmp). Returns the
// folder in force. Must run before the first OpenCL call of the process; listDevices() calls it.
std::string ensurePoclCacheDir();

}  // namespace clps::cl
