#include "clps/runtime/context.hpp"

#include <cstdlib>
#include <functional>

#include "clps/runtime/kernel_sources.hpp"

namespace clps::cl {

Context::Context(const DeviceInfo& device)
    : device_(applyForcedClass(device, std::getenv("CLPS_DEVICE_CLASS"))),
      params_(kernelParamsFor(device_, std::getenv("CLPS_KERNEL_PARAMS") ? std::getenv("CLPS_KERNEL_PARAMS") : "")) {
  cl_int err = CL_SUCCESS;
  const cl_context_properties props[] = {CL_CONTEXT_PLATFORM, reinterpret_cast<cl_context_properties>(device_.platform),
                                         0};
  context_ = ContextHandle(clCreateContext(props, 1, &device_.id, nullptr, nullptr, &err));
  CLPS_CHECK_ERR(err, "clCreateContext");
  // OpenCL 1.2 entry point on purpose: clCreateCommandQueueWithProperties is 2.0, which some
  // GPU drivers (NVIDIA's is 3.0 but reports 1.2 C) handle unevenly.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
  queue_ = QueueHandle(clCreateCommandQueue(context_.get(), device_.id, CL_QUEUE_PROFILING_ENABLE, &err));
#pragma GCC diagnostic pop
  CLPS_CHECK_ERR(err, "clCreateCommandQueue");
}

std::unique_ptr<Context> Context::open(const std::string& cliSelector) {
  return std::make_unique<Context>(selectDevice(cliSelector).device);
}

std::string Context::buildOptions(const std::string& extraOptions) const {
  // -cl-std=CL1.2: the portable baseline (PoCL, NVIDIA, AMD, Intel all compile it). No fast-math:
  // it breaks NaN checks and agreement with the references; a kernel may opt in when measured.
  return "-cl-std=CL1.2 " + extraOptions;
}

cl_program Context::program(const std::string& family, const std::string& extraOptions) {
  const std::string fileName = family + ".cl";
  // Common header first, then the family: one translation unit, no #include path needed.
  const std::string source = kernelSource("common.clh") + "\n#line 1\n" + kernelSource(fileName);
  const std::string options = buildOptions(extraOptions);
  const std::string key = family + "\n" + std::to_string(std::hash<std::string>{}(source)) + "\n" + options;

  std::lock_guard<std::mutex> lock(cacheMutex_);
  if (auto it = programs_.find(key); it != programs_.end()) return it->second.get();

  const char* text = source.c_str();
  const size_t length = source.size();
  cl_int err = CL_SUCCESS;
  ProgramHandle prog(clCreateProgramWithSource(context_.get(), 1, &text, &length, &err));
  CLPS_CHECK_ERR(err, ("clCreateProgramWithSource(" + fileName + ")").c_str());
  const cl_int status = clBuildProgram(prog.get(), 1, &device_.id, options.c_str(), nullptr, nullptr);
  if (status != CL_SUCCESS) {
    size_t n = 0;
    clGetProgramBuildInfo(prog.get(), device_.id, CL_PROGRAM_BUILD_LOG, 0, nullptr, &n);
    std::string log(n, '\0');
    clGetProgramBuildInfo(prog.get(), device_.id, CL_PROGRAM_BUILD_LOG, n, log.data(), nullptr);
    while (!log.empty() && log.back() == '\0') log.pop_back();
    throw BuildError(status, "kernels/" + fileName, options, log);
  }
  programs_.emplace(key, prog);
  return prog.get();
}

Kernel Context::kernel(const std::string& family, const std::string& kernelName, const std::string& extraOptions) {
  cl_program prog = program(family, extraOptions);
  cl_int err = CL_SUCCESS;
  KernelHandle k(clCreateKernel(prog, kernelName.c_str(), &err));
  CLPS_CHECK_ERR(err, ("clCreateKernel(" + kernelName + " in kernels/" + family + ".cl)").c_str());
  return Kernel(std::move(k), kernelName);
}

void Context::finish() const { CLPS_CHECK(clFinish(queue_.get())); }

}  // namespace clps::cl
