#include "clps/runtime/context.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <regex>

#include "clps/runtime/kernel_sources.hpp"

namespace clps::cl {

namespace {

std::mutex buildsMutex;
std::vector<ProgramBuild>& builds() {
  static std::vector<ProgramBuild> all;
  return all;
}

std::string buildLog(cl_program prog, cl_device_id device) {
  size_t n = 0;
  clGetProgramBuildInfo(prog, device, CL_PROGRAM_BUILD_LOG, 0, nullptr, &n);
  std::string log(n, '\0');
  if (n) clGetProgramBuildInfo(prog, device, CL_PROGRAM_BUILD_LOG, n, log.data(), nullptr);
  return log;
}

// What the OpenCL implementation writes to stderr while it builds: PoCL's clang prints "1 warning
// generated." there (the diagnostics themselves are in the build log). Held back from the
// terminal and added to the build's log, so that the log holds everything the compiler said. One
// build at a time (the redirection is process-wide); a line another thread writes meanwhile goes
// into that log too, which only happens in builds that fail the clean-log check anyway.
class StderrCapture {
 public:
  StderrCapture() {
    std::fflush(stderr);
    file_ = std::tmpfile();
    saved_ = file_ ? dup(STDERR_FILENO) : -1;
    if (saved_ >= 0 && dup2(fileno(file_), STDERR_FILENO) < 0) {
      close(saved_);
      saved_ = -1;
    }
  }
  // Restores stderr and returns what was written meanwhile.
  std::string release() {
    std::string text;
    if (saved_ < 0) return text;
    std::fflush(stderr);
    dup2(saved_, STDERR_FILENO);
    close(saved_);
    saved_ = -1;
    std::rewind(file_);
    char buf[4096];
    for (size_t n; (n = std::fread(buf, 1, sizeof buf, file_)) > 0;) text.append(buf, n);
    return text;
  }
  ~StderrCapture() {
    release();
    if (file_) std::fclose(file_);
  }
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;

 private:
  std::FILE* file_ = nullptr;
  int saved_ = -1;
};

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\0' || std::isspace(static_cast<unsigned char>(s.back())))) s.pop_back();
  return s;
}

// The compiler numbers the lines of the one source it was given (common.clh, then the family;
// "input.cl:62:12: warning: ..." or, from PoCL's own compile, "warning: /cache/tempfile.cl:62:12:
// ..."; #line directives are not honoured everywhere: Oclgrind 21.10 ignores them). Each
// diagnostic's "<name>:<line>:<column>:" becomes the file and line it is in.
std::string withSourceLines(const std::string& log, int commonLines, const std::string& file) {
  // Group 1, the line start and any severity before the location, is kept as it is.
  static const std::regex location(R"(((?:^|\n)(?:(?:fatal error|error|warning|note|remark): )?)[^\s:]+:(\d+):(\d+):)");
  std::string out;
  size_t last = 0;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), location); it != std::sregex_iterator(); ++it) {
    const std::smatch& m = *it;
    const int line = std::stoi(m[2].str());
    out += log.substr(last, static_cast<size_t>(m.position(0)) - last) + m[1].str();
    out += line <= commonLines ? "kernels/common.clh:" + std::to_string(line)
                               : file + ":" + std::to_string(line - commonLines);
    out += ":" + m[3].str() + ":";
    last = static_cast<size_t>(m.position(0) + m.length(0));
  }
  return out + log.substr(last);
}

}  // namespace

std::vector<ProgramBuild> programBuilds() {
  std::lock_guard<std::mutex> lock(buildsMutex);
  return builds();
}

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
  // Common header first, then the family: one translation unit, no #include path needed (the log's
  // line numbers are mapped back to the two files, withSourceLines).
  const std::string file = "kernels/" + fileName;
  const std::string common = kernelSource("common.clh") + "\n";
  const std::string source = common + kernelSource(fileName);
  const int commonLines = static_cast<int>(std::count(common.begin(), common.end(), '\n'));
  const std::string options = buildOptions(extraOptions);
  const std::string key = family + "\n" + std::to_string(std::hash<std::string>{}(source)) + "\n" + options;

  std::lock_guard<std::mutex> lock(cacheMutex_);
  if (auto it = programs_.find(key); it != programs_.end()) return it->second.get();

  const char* text = source.c_str();
  const size_t length = source.size();
  cl_int err = CL_SUCCESS;
  ProgramHandle prog(clCreateProgramWithSource(context_.get(), 1, &text, &length, &err));
  CLPS_CHECK_ERR(err, ("clCreateProgramWithSource(" + fileName + ")").c_str());
  cl_int status = CL_SUCCESS;
  std::string printed;
  {
    std::lock_guard<std::mutex> buildsLock(buildsMutex);
    StderrCapture capture;
    status = clBuildProgram(prog.get(), 1, &device_.id, options.c_str(), nullptr, nullptr);
    printed = trimmed(capture.release());
  }
  std::string log = trimmed(buildLog(prog.get(), device_.id));
  if (!printed.empty()) log += (log.empty() ? "" : "\n") + printed;
  log = withSourceLines(log, commonLines, file);
  if (status != CL_SUCCESS) throw BuildError(status, file, options, log);
  {
    std::lock_guard<std::mutex> buildsLock(buildsMutex);
    builds().push_back({family, file, extraOptions, std::move(log)});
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
