#include "clps/runtime/opencl.hpp"

#include <sstream>

#include "clps/runtime/context.hpp"

namespace clps::cl {

void Event::wait() const {
  cl_event e = handle_.get();
  if (e) CLPS_CHECK(clWaitForEvents(1, &e));
}

double Event::elapsedNs() const {
  wait();
  cl_ulong start = 0, end = 0;
  CLPS_CHECK(clGetEventProfilingInfo(handle_.get(), CL_PROFILING_COMMAND_START, sizeof start, &start, nullptr));
  CLPS_CHECK(clGetEventProfilingInfo(handle_.get(), CL_PROFILING_COMMAND_END, sizeof end, &end, nullptr));
  return static_cast<double>(end - start);
}

Buffer::Buffer(const Context& ctx, size_t bytes, cl_mem_flags flags) : queue_(ctx.queue()), bytes_(bytes) {
  if (bytes == 0) throw clps::Error("Buffer: a zero-byte device buffer was requested");
  // Checked here, not left to the driver: some report CL_OUT_OF_RESOURCES only at the first launch
  // that touches the buffer, far from its cause.
  const DeviceInfo& dev = ctx.device();
  auto mib = [](cl_ulong b) { return std::to_string((b + (1u << 20) - 1) >> 20) + " MiB"; };
  if (dev.maxAllocBytes > 0 && bytes > dev.maxAllocBytes)
    throw clps::Error("a device buffer of " + std::to_string(bytes) + " bytes (" + mib(bytes) +
                      ") exceeds the largest allocation " + dev.label() + " allows (CL_DEVICE_MAX_MEM_ALLOC_SIZE, " +
                      mib(dev.maxAllocBytes) + "); use a smaller batch or tile");
  cl_int err = CL_SUCCESS;
  mem_ = MemHandle(clCreateBuffer(ctx.get(), flags, bytes, nullptr, &err));
  CLPS_CHECK_ERR(err, ("clCreateBuffer(" + std::to_string(bytes) + " bytes)").c_str());
}

void Buffer::write(const void* src, size_t bytes, size_t offset) {
  if (offset + bytes > bytes_) throw clps::Error("Buffer::write past the end of the buffer");
  if (bytes == 0) return;
  CLPS_CHECK(clEnqueueWriteBuffer(queue_, mem_.get(), CL_TRUE, offset, bytes, src, 0, nullptr, nullptr));
}

void Buffer::read(void* dst, size_t bytes, size_t offset) const {
  if (offset + bytes > bytes_) throw clps::Error("Buffer::read past the end of the buffer");
  if (bytes == 0) return;
  CLPS_CHECK(clEnqueueReadBuffer(queue_, mem_.get(), CL_TRUE, offset, bytes, dst, 0, nullptr, nullptr));
}

void Buffer::fillZero() {
  const cl_uchar zero = 0;
  CLPS_CHECK(clEnqueueFillBuffer(queue_, mem_.get(), &zero, 1, 0, bytes_, 0, nullptr, nullptr));
}

Buffer Buffer::view(size_t offset, size_t bytes) const {
  if (offset + bytes > bytes_ || bytes == 0) throw clps::Error("Buffer::view outside the buffer");
  cl_buffer_region region{offset, bytes};
  cl_int err = CL_SUCCESS;
  Buffer v;
  v.mem_ = MemHandle(clCreateSubBuffer(mem_.get(), 0, CL_BUFFER_CREATE_TYPE_REGION, &region, &err));
  CLPS_CHECK_ERR(err, ("clCreateSubBuffer(offset " + std::to_string(offset) + ", " + std::to_string(bytes) + " bytes)").c_str());
  v.queue_ = queue_;
  v.bytes_ = bytes;
  return v;
}

void Buffer::copyFrom(const Buffer& src, size_t bytes, size_t srcOffset, size_t dstOffset) {
  if (srcOffset + bytes > src.bytes_ || dstOffset + bytes > bytes_)
    throw clps::Error("Buffer::copyFrom past the end of a buffer");
  CLPS_CHECK(clEnqueueCopyBuffer(queue_, src.get(), mem_.get(), srcOffset, dstOffset, bytes, 0, nullptr, nullptr));
}

size_t Kernel::maxWorkGroupSize(cl_device_id device) const {
  size_t n = 0;
  CLPS_CHECK(clGetKernelWorkGroupInfo(handle_.get(), device, CL_KERNEL_WORK_GROUP_SIZE, sizeof n, &n, nullptr));
  return n;
}

size_t Kernel::localMemBytes(cl_device_id device) const {
  cl_ulong n = 0;
  CLPS_CHECK(clGetKernelWorkGroupInfo(handle_.get(), device, CL_KERNEL_LOCAL_MEM_SIZE, sizeof n, &n, nullptr));
  return static_cast<size_t>(n);
}

void Kernel::setArg(cl_uint index, const Buffer& b) {
  cl_mem m = b.get();
  setArgRaw(index, sizeof(cl_mem), &m);
}

void Kernel::setArg(cl_uint index, const LocalMemory& m) { setArgRaw(index, m.bytes, nullptr); }

void Kernel::setArgRaw(cl_uint index, size_t bytes, const void* value) {
  const cl_int status = clSetKernelArg(handle_.get(), index, bytes, value);
  if (status != CL_SUCCESS)
    throw Error(status, "clSetKernelArg(" + name_ + ", arg " + std::to_string(index) + ")", __FILE__, __LINE__);
}

Event launch(const Context& ctx, const Kernel& kernel, NDRange global, NDRange local) {
  const DeviceInfo& dev = ctx.device();
  auto describe = [&] {
    std::ostringstream s;
    s << kernel.name() << " global(" << global.size[0] << "," << global.size[1] << "," << global.size[2]
      << ") local(" << local.size[0] << "," << local.size[1] << "," << local.size[2] << ")";
    return s.str();
  };
  if (local.dims != global.dims)
    throw Error(CL_INVALID_WORK_DIMENSION, "launch(" + describe() + ")", __FILE__, __LINE__,
                "global and local sizes have different dimensions");
  // Every limit a GPU enforces and PoCL forgives, checked before the launch with the kernel named.
  const size_t kernelLimit = kernel.maxWorkGroupSize(dev.id);
  const bool kernelBound = kernelLimit < dev.maxWorkGroupSize;
  const size_t limit = kernelBound ? kernelLimit : dev.maxWorkGroupSize;
  if (local.product() == 0 || local.product() > limit)
    throw Error(CL_INVALID_WORK_GROUP_SIZE, "launch(" + describe() + ")", __FILE__, __LINE__,
                "local size " + std::to_string(local.product()) + " outside 1.." + std::to_string(limit) + " (" +
                    (kernelBound ? "the kernel's CL_KERNEL_WORK_GROUP_SIZE" : "the device's CL_DEVICE_MAX_WORK_GROUP_SIZE") +
                    " on " + dev.label() + ")");
  if (const size_t local_mem = kernel.localMemBytes(dev.id); dev.localMemBytes > 0 && local_mem > dev.localMemBytes)
    throw Error(CL_OUT_OF_RESOURCES, "launch(" + describe() + ")", __FILE__, __LINE__,
                "the kernel uses " + std::to_string(local_mem) + " bytes of local memory per work-group; " + dev.label() +
                    " has " + std::to_string(dev.localMemBytes) + " (CL_DEVICE_LOCAL_MEM_SIZE)");
  for (cl_uint d = 0; d < local.dims; ++d) {
    if (d < dev.maxWorkItemSizes.size() && local.size[d] > dev.maxWorkItemSizes[d])
      throw Error(CL_INVALID_WORK_ITEM_SIZE, "launch(" + describe() + ")", __FILE__, __LINE__,
                  "local size of dimension " + std::to_string(d) + " exceeds the device's " +
                      std::to_string(dev.maxWorkItemSizes[d]));
    global.size[d] = roundUp(std::max<size_t>(global.size[d], 1), local.size[d]);
  }
  cl_event ev = nullptr;
  const cl_int status = clEnqueueNDRangeKernel(ctx.queue(), kernel.get(), global.dims, nullptr, global.size,
                                               local.size, 0, nullptr, &ev);
  if (status != CL_SUCCESS) throw Error(status, "clEnqueueNDRangeKernel(" + describe() + ")", __FILE__, __LINE__);
  return Event(ev);
}

}  // namespace clps::cl
