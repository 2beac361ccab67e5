// A Context binds one device: its OpenCL context, one in-order command queue with profiling
// enabled, and an in-memory cache of built programs. Everything that runs on a device takes a
// Context&. Programs are built from kernels/<family>.cl (embedded at build time, or read from
// $CLPS_KERNEL_DIR when set) with the device-class defines and the common header prepended.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "clps/runtime/device.hpp"
#include "clps/runtime/kernel_params.hpp"
#include "clps/runtime/opencl.hpp"

namespace clps::cl {

// One program build and the compiler's log for it. The log is kept, never printed: a clean kernel
// compiles with an empty log (the tests check every build's), and a failed build's log is in its
// BuildError, with the kernel file.
struct ProgramBuild {
  std::string family;        // "conv2d"
  std::string file;          // "kernels/conv2d.cl"
  std::string extraOptions;  // as passed to Context::program (the full string: buildOptions(extraOptions))
  std::string log;           // the build log and what the compiler printed meanwhile, trimmed
};

// Every program built by any Context of this process so far, in build order (a cached program
// is listed once).
std::vector<ProgramBuild> programBuilds();

class Context {
 public:
  explicit Context(const DeviceInfo& device);
  // The same with `paramOverrides` ("family.name=value ...") applied after CLPS_KERNEL_PARAMS: two
  // contexts of one process running two configurations side by side (clps-bench --conv both).
  Context(const DeviceInfo& device, const std::string& paramOverrides);
  // Selects a device with the documented precedence (see device.hpp) and opens it.
  static std::unique_ptr<Context> open(const std::string& cliSelector = {});

  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  // The device as this context uses it: CLPS_DEVICE_CLASS applied (kernel_params.hpp).
  const DeviceInfo& device() const { return device_; }
  // Its row of the device table, CLPS_KERNEL_PARAMS applied: what every op's kernels are built with.
  const KernelParams& params() const { return params_; }
  cl_device_id deviceId() const { return device_.id; }
  cl_context get() const { return context_.get(); }
  cl_command_queue queue() const { return queue_.get(); }

  // The program of kernel family `family` ("conv2d" for kernels/conv2d.cl), built with the
  // device-class defines plus `extraOptions` (e.g. "-DCLPS_TILE=8"). Cached per (source, options):
  // building is expensive (about 1 s on PoCL without its disk cache). Throws BuildError with the
  // build log and the kernel file's name. Every log's diagnostics name kernels/common.clh or
  // kernels/<family>.cl and the line there (ProgramBuild).
  cl_program program(const std::string& family, const std::string& extraOptions = {});
  Kernel kernel(const std::string& family, const std::string& kernelName, const std::string& extraOptions = {});

  // The full option string a program of this context is built with (device defines + extra).
  std::string buildOptions(const std::string& extraOptions = {}) const;

  void finish() const;

 private:
  DeviceInfo device_;
  KernelParams params_;
  ContextHandle context_;
  QueueHandle queue_;
  std::mutex cacheMutex_;
  std::map<std::string, ProgramHandle> programs_;  // key: source hash + options
};

}  // namespace clps::cl
