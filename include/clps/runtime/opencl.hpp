// RAII wrappers for the OpenCL objects clps uses: context, command queue (profiling on), buffer,
// program, kernel and event. They own one reference each; copies retain, destruction releases.
#pragma once

#include <CL/cl.h>

#include <cstddef>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "clps/runtime/error.hpp"

namespace clps::cl {

template <typename T, cl_int (*Retain)(T), cl_int (*Release)(T)>
class Handle {
 public:
  Handle() = default;
  // Takes ownership of one reference (what clCreate* returns).
  explicit Handle(T raw) : raw_(raw) {}
  Handle(const Handle& o) : raw_(o.raw_) {
    if (raw_) Retain(raw_);
  }
  Handle(Handle&& o) noexcept : raw_(std::exchange(o.raw_, nullptr)) {}
  Handle& operator=(Handle o) noexcept {
    std::swap(raw_, o.raw_);
    return *this;
  }
  ~Handle() {
    if (raw_) Release(raw_);
  }
  T get() const { return raw_; }
  explicit operator bool() const { return raw_ != nullptr; }

 private:
  T raw_ = nullptr;
};

using ContextHandle = Handle<cl_context, clRetainContext, clReleaseContext>;
using QueueHandle = Handle<cl_command_queue, clRetainCommandQueue, clReleaseCommandQueue>;
using MemHandle = Handle<cl_mem, clRetainMemObject, clReleaseMemObject>;
using ProgramHandle = Handle<cl_program, clRetainProgram, clReleaseProgram>;
using KernelHandle = Handle<cl_kernel, clRetainKernel, clReleaseKernel>;
using EventHandle = Handle<cl_event, clRetainEvent, clReleaseEvent>;

class Context;

// A completed or pending command; elapsedNs() waits for it and reads the profiling counters.
class Event {
 public:
  Event() = default;
  explicit Event(cl_event e) : handle_(e) {}
  void wait() const;
  double elapsedNs() const;  // CL_PROFILING_COMMAND_END - START
  cl_event get() const { return handle_.get(); }

 private:
  EventHandle handle_;
};

// A device buffer of `bytes` bytes. Reads and writes are blocking unless stated otherwise, so
// host memory may be reused as soon as they return.
class Buffer {
 public:
  Buffer() = default;
  Buffer(const Context& ctx, size_t bytes, cl_mem_flags flags = CL_MEM_READ_WRITE);
  size_t bytes() const { return bytes_; }
  cl_mem get() const { return mem_.get(); }
  explicit operator bool() const { return static_cast<bool>(mem_); }

  void write(const void* src, size_t bytes, size_t offset = 0);
  void read(void* dst, size_t bytes, size_t offset = 0) const;
  void fillZero();
  // A view of bytes [offset, offset + bytes) sharing this buffer's memory (clCreateSubBuffer).
  // `offset` must be a multiple of the device's base-address alignment
  // (DeviceInfo::memBaseAddrAlignBytes); kernels see the view as a buffer of its own.
  Buffer view(size_t offset, size_t bytes) const;
  void copyFrom(const Buffer& src, size_t bytes, size_t srcOffset = 0, size_t dstOffset = 0);

  template <typename T>
  void write(const std::vector<T>& v, size_t offsetElems = 0) {
    write(v.data(), v.size() * sizeof(T), offsetElems * sizeof(T));
  }
  template <typename T>
  std::vector<T> read(size_t count, size_t offsetElems = 0) const {
    std::vector<T> v(count);
    read(v.data(), count * sizeof(T), offsetElems * sizeof(T));
    return v;
  }
  template <typename T>
  std::vector<T> readAll() const {
    return read<T>(bytes_ / sizeof(T));
  }

 private:
  MemHandle mem_;
  cl_command_queue queue_ = nullptr;  // the owning context's queue (the context outlives buffers)
  size_t bytes_ = 0;
};

// Local (work-group shared) memory argument of the given size.
struct LocalMemory {
  size_t bytes;
};

// A kernel object with typed argument setting: Buffer, LocalMemory, or any trivially copyable
// scalar/vector type (int, float, cl_float4, ...). Kernels are not thread-safe (arguments are
// state): create one per thread.
class Kernel {
 public:
  Kernel() = default;
  Kernel(KernelHandle h, std::string name) : handle_(std::move(h)), name_(std::move(name)) {}
  cl_kernel get() const { return handle_.get(); }
  const std::string& name() const { return name_; }
  // The largest work-group this kernel can run with on `device`.
  size_t maxWorkGroupSize(cl_device_id device) const;
  // Local memory one work-group of this kernel uses on `device` (its __local arrays).
  size_t localMemBytes(cl_device_id device) const;

  template <typename... Args>
  Kernel& setArgs(const Args&... args) {
    cl_uint i = 0;
    (setArg(i++, args), ...);
    return *this;
  }
  void setArg(cl_uint index, const Buffer& b);
  void setArg(cl_uint index, const LocalMemory& m);
  template <typename T, typename = std::enable_if_t<std::is_trivially_copyable_v<T>>>
  void setArg(cl_uint index, const T& value) {
    setArgRaw(index, sizeof(T), &value);
  }
  void setArgRaw(cl_uint index, size_t bytes, const void* value);

 private:
  KernelHandle handle_;
  std::string name_;
};

// Up to three dimensions of a global or local size.
struct NDRange {
  NDRange(size_t x) : dims(1), size{x, 1, 1} {}
  NDRange(size_t x, size_t y) : dims(2), size{x, y, 1} {}
  NDRange(size_t x, size_t y, size_t z) : dims(3), size{x, y, z} {}
  cl_uint dims;
  size_t size[3];
  size_t product() const { return size[0] * size[1] * size[2]; }
};

// Enqueues `kernel` with an explicit local size (never NULL: PoCL and GPUs both run best with a
// size chosen on purpose). The global size is rounded up to a multiple of the local size, so
// kernels must guard against out-of-range work-items. Throws cl::Error naming the kernel and the
// limit when the local size exceeds the kernel's or the device's work-group limits (per dimension
// too) or the kernel's local memory exceeds the device's (ctx.device(): a forced device class's
// limits, kernel_params.hpp). Returns the command's event (for profiling).
Event launch(const Context& ctx, const Kernel& kernel, NDRange global, NDRange local);

// Smallest multiple of `multiple` that is >= n.
inline size_t roundUp(size_t n, size_t multiple) { return (n + multiple - 1) / multiple * multiple; }

}  // namespace clps::cl
