// clps-info: the OpenCL platforms and devices this machine offers, and the one clps would use.
#include <iostream>
#include <nlohmann/json.hpp>

#include "clps/cli/app.hpp"
#include "clps/runtime/device.hpp"
#include "clps/runtime/kernel_params.hpp"

int main(int argc, char** argv) {
  CLI::App app{"clps-info: list OpenCL platforms and devices and the default clps chooses", "clps-info"};
  std::string device;
  bool json = false;
  clps::cli::addDeviceOption(app, device);
  app.add_flag("--json", json, "print JSON instead of text");
  return clps::cli::run(app, argc, argv, [&] {
    using namespace clps::cl;
    const std::string cache = ensurePoclCacheDir();
    const auto devices = listDevices();
    const char* env = std::getenv("CLPS_DEVICE");
    const DeviceChoice chosen = selectDevice(devices, device, env ? env : "");
    // What a Context on the chosen device builds its kernels with (kernel_params.hpp).
    const char* overrides = std::getenv("CLPS_KERNEL_PARAMS");
    const DeviceInfo used = applyForcedClass(chosen.device, std::getenv("CLPS_DEVICE_CLASS"));
    const KernelParams params = kernelParamsFor(used, overrides ? overrides : "");
    nlohmann::json paramsJson = nlohmann::json::object();
    for (const auto& [name, value] : describeParams(params)) paramsJson[name] = value;
    const std::string paramsClass =
        std::string(deviceClassName(used.deviceClass)) + (used.classForced ? " (forced by CLPS_DEVICE_CLASS)" : "");
    if (json) {
      nlohmann::json out = nlohmann::json::array();
      for (const auto& d : devices)
        out.push_back({{"index", d.index},
                       {"platform", d.platformName},
                       {"name", d.name},
                       {"type", d.typeName()},
                       {"class", deviceClassName(d.deviceClass)},
                       {"compute_units", d.computeUnits},
                       {"global_mem_bytes", d.globalMemBytes},
                       {"local_mem_bytes", d.localMemBytes},
                       {"max_alloc_bytes", d.maxAllocBytes},
                       {"max_work_group_size", d.maxWorkGroupSize},
                       {"max_work_item_sizes", d.maxWorkItemSizes},
                       {"preferred_vector_width_float", d.preferredVectorWidthFloat},
                       {"native_vector_width_float", d.nativeVectorWidthFloat},
                       {"fp64", d.fp64},
                       {"chosen", d.index == chosen.device.index}});
      std::cout << nlohmann::json{{"devices", out}, {"chosen", chosen.device.index}, {"reason", chosen.reason},
                                  {"kernel_params_class", paramsClass}, {"kernel_params", paramsJson},
                                  {"pocl_cache_dir", cache}}
                       .dump(2)
                << "\n";
      return 0;
    }
    std::string lastPlatform;
    for (const auto& d : devices) {
      if (d.platformName != lastPlatform) {
        std::cout << "Platform: " << d.platformName << " (" << d.platformVersion << ")\n";
        lastPlatform = d.platformName;
      }
      std::cout << (d.index == chosen.device.index ? " *" : "  ") << "[" << d.index << "] " << d.name << "\n"
                << "      type " << d.typeName() << ", class " << deviceClassName(d.deviceClass) << ", "
                << d.version << ", driver " << d.driverVersion << "\n"
                << "      compute units " << d.computeUnits << ", clock " << d.maxClockMHz << " MHz, global memory "
                << (d.globalMemBytes >> 20) << " MiB, max allocation " << (d.maxAllocBytes >> 20)
                << " MiB, local memory " << (d.localMemBytes >> 10) << " KiB\n"
                << "      float vector width preferred " << d.preferredVectorWidthFloat << " / native "
                << d.nativeVectorWidthFloat << ", max work-group " << d.maxWorkGroupSize << ", work-item sizes";
      for (size_t s : d.maxWorkItemSizes) std::cout << " " << s;
      std::cout << ", fp64 " << (d.fp64 ? "yes" : "no") << "\n";
    }
    std::cout << "Chosen: [" << chosen.device.index << "] " << chosen.device.label() << " -- " << chosen.reason << "\n"
              << "Kernel parameters: device-table row " << paramsClass
              << (overrides && *overrides ? std::string(", CLPS_KERNEL_PARAMS=\"") + overrides + "\"" : std::string()) << "\n";
    std::string line = "     ";
    for (const auto& [name, value] : describeParams(params)) {
      const std::string item = " " + name + "=" + std::to_string(value);
      if (line.size() + item.size() > 100) {
        std::cout << line << "\n";
        line = "     ";
      }
      line += item;
    }
    std::cout << line << "\n"
              << "PoCL kernel cache: " << (cache.empty() ? "(PoCL default)" : cache) << "\n";
    return 0;
  });
}
