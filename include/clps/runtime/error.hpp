// Typed errors of the OpenCL runtime layer. Every OpenCL call goes through CLPS_CHECK (status
// returned) or CLPS_CHECK_ERR (status in an out-parameter); both throw clps::cl::Error carrying
// the call's text, the error's name, the file and the line. The library never calls exit().
#pragma once

#include <CL/cl.h>

#include <stdexcept>
#include <string>

namespace clps {

// Base of every error clps throws on purpose. Tools map it to exit status 2 (bad input or
// environment); anything else escaping is a bug (status 1).
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace cl {

// Name of an OpenCL status code ("CL_OUT_OF_RESOURCES"), or "CL_UNKNOWN_ERROR(<code>)".
std::string errorName(cl_int code);

class Error : public clps::Error {
 public:
  Error(cl_int code, std::string call, std::string file, int line, std::string detail = {});
  cl_int code() const { return code_; }
  const std::string& call() const { return call_; }
  const std::string& file() const { return file_; }
  int line() const { return line_; }

 private:
  cl_int code_;
  std::string call_, file_;
  int line_;
};

// A program that failed to compile: the build log and the kernel file are part of what().
class BuildError : public Error {
 public:
  BuildError(cl_int code, std::string kernelFile, std::string options, std::string log);
  const std::string& log() const { return log_; }
  const std::string& kernelFile() const { return kernelFile_; }

 private:
  std::string kernelFile_, log_;
};

// No platform/device, or a selector that matches nothing.
class DeviceError : public clps::Error {
 public:
  using clps::Error::Error;
};

inline void check(cl_int status, const char* call, const char* file, int line) {
  if (status != CL_SUCCESS) throw Error(status, call, file, line);
}

}  // namespace cl
}  // namespace clps

#define CLPS_CHECK(call) ::clps::cl::check((call), #call, __FILE__, __LINE__)
// For creators that report through an out-parameter: `cl_int err; x = clCreateX(..., &err);
// CLPS_CHECK_ERR(err, "clCreateX")`.
#define CLPS_CHECK_ERR(status, what) ::clps::cl::check((status), (what), __FILE__, __LINE__)
