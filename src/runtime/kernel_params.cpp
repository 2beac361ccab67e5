#include "clps/runtime/kernel_params.hpp"

#include <algorithm>
#include <limits>
#include <sstream>

#include "clps/runtime/error.hpp"

namespace clps::cl {
namespace {

// The largest Winograd output tile of --conv winograd: F(4x4, 3x3), F(2x2, 3x3) on the maps
// narrower than the row's winograd.f4_min_side.
constexpr int kWinogradTile = 4;

// PoCL's CPU device runs a work-group's items as a loop on one core and pays a scheduling cost
// per group (groups as large as possible while leaving 64 to balance the cores); its vectors are
// the SIMD registers (the native width: 16 lanes with AVX-512, 8 with AVX2, where 16-lane vectors
// take two registers and the accumulator tiles spill); a work-group is a loop over its items, so
// the observation maps (one long work-item per map) take small ones. Measured on PoCL
// (docs/kernels.md).
KernelParams cpuParams() {
  KernelParams p;
  p.conv2d.maxVector = 0;
  p.conv2d.local = 64;
  p.conv2d.minGroups = 64;
  // The conv2d tiles with CONV_STEP = 3 hold 3 weight vectors and 2 edge-scaled ones beside their
  // accumulators: 16 of them spill AVX2's 16 registers (10: 0.72x the forward time of the U-Net's
  // 3x3 layers at w = 48, 0.79x backward data); AVX-512's 32 keep 16.
  p.conv2d.step3Accumulators = 0;
  // The transposed convolution's accumulators (clps-bench conv2d --batch 576 / 128, the three
  // decoder layers, AVX2 Zen 3; docs/measurements/2026-12-23-amd-epyc-issue23.md, section 12):
  // forward 12 beside its 3 weight vectors and a broadcast (0.58-0.94x the time of 24, 0.73-0.82x
  // that of 6 at w = 48); backwardData 12 over two channel vectors (0.51-0.71x the time of 24).
  // AVX-512 keeps the 24 measured on a Xeon with the forward's earlier tile.
  p.conv2d.transposedAccumulators = 0;
  p.conv2d.transposedBackwardAccumulators = 0;
  // 4D ops (clps-bench conv4d --w 32, AVX2 Zen 3): the photometric convolution and the fused
  // forward 1.6-2.4x faster at the native 8 lanes than at 16 (two registers each: their
  // accumulator rows spill); the spatial convolution and the first pair's backward faster at 16
  // (docs/measurements/2026-12-18-amd-epyc-issue23.md). With AVX-512 native is 16 for all.
  p.photometric.maxVector = 0;
  p.fused.maxVector = 0;
  // The photometric weight gradient's 9 x PC_CG accumulators: 2 input channels with AVX-512's 32
  // vector registers, 1 with AVX2's 16, where 18 spill (0.63x the time at w = 32, 0.79x at 48).
  p.photometric.gradChannelGroup = 0;
  // The spatial convolution on the fully-convolutional tiles: 16-lane vectors take two of AVX2's
  // 16 registers, so 6 x 2 accumulators spill there; 2 columns x 2 cells took 0.53x the time
  // (clps-bench conv4d --tile 24, w = 32). AVX-512 keeps 6 x 2.
  p.spatial.columnsPerItem = 0;
  p.spatial.wideRowAccumulators = 0;
  // Winograd (clps-bench winograd --w 32 --batch 128, AVX-512 Zen 4 PoCL, by CPU time; the
  // 2026-12-25 measurements page): F(4x4) 1.1-1.4x the direct kernel on the 16- and 32-wide maps
  // of 32 and more channels, F(2x2) 1.0-1.7x on the 8-wide ones; on the 4-wide bottleneck both
  // lost (F(4x4) 0.3-0.4x: its transformed filter, 2.4 MB, streams from L3 for every work-group)
  // and so did the 32-wide 16 -> 16 forward. Work-groups of 16 items, 24 tiles, 12 accumulators
  // per GEMM unit, over two output-channel vectors where Cout holds two (6 tiles x 2: 1.37-1.47x
  // against 12 x 1's 1.07-1.22x on enc1_conv2's forward, two rounds). Off by default: with
  // forward_tile = backward_data_tile = 4 and the entries below, the whole training step ran
  // 0.74-1.54x the direct kernels' samples/s (geometric mean 1.13 over 8 side-by-side rounds) and
  // ballPNG inference 0.89-1.16x: no measurable gain on this shared machine, so the shipped
  // configuration stays direct (the measurements page; --conv winograd, or these two entries at 4,
  // turn it on). The weight gradient by Winograd (backward_weights_tile) ran 0.5-1.1x per layer.
  p.winograd.forwardTile = 0;
  p.winograd.backwardDataTile = 0;
  p.winograd.backwardWeightsTile = 0;
  p.winograd.minChannels = 16;
  p.winograd.minSide = 8;
  p.winograd.f4MinSide = 16;
  p.winograd.tilesPerGroup = 24;
  p.winograd.gemmTiles = 12;
  p.winograd.gemmVectors = 2;
  p.winograd.local = 16;
  p.observationMap.local = 16;
  return p;
}

// GPUs: 4-lane vectors (one float4 load per work-item is what the memory system coalesces; wider
// vectors multiply the registers a work-item holds and cut occupancy), work-groups of 64 (two
// NVIDIA warps, one AMD wavefront, two to eight Intel SIMD threads). The 4D convolutions keep their
// CPU tiles at 4 lanes: 8 to 16 float4 accumulators per work-item. Not yet measured on a GPU
// (docs/portability.md); the tests run this row on PoCL and Oclgrind.
KernelParams gpuParams() {
  KernelParams p;
  p.conv2d.maxVector = 4;
  p.conv2d.local = 64;
  p.conv2d.minGroups = 0;
  p.photometric.maxVector = 4;
  p.spatial.maxVector = 4;
  p.fused.maxVector = 4;
  p.fused.backwardMaxVector = 4;
  p.observationMap.local = 64;
  return p;
}

}  // namespace

const std::vector<DeviceClassRow>& deviceTable() {
  // Limits: the smallest that current devices of the class report (NVIDIA: 1,024 work-items and
  // 48 KiB of local memory per group; AMD's ROCm and Intel's drivers: 256 work-items by default,
  // 64 KiB; an unknown GPU or accelerator: OpenCL 1.2's minimum of 32 KiB, 256 work-items).
  static const std::vector<DeviceClassRow> table = {
      {DeviceClass::Cpu, "CPU devices (PoCL): native-width vectors, large balanced groups", {4096, 512 * 1024}, cpuParams()},
      {DeviceClass::NvidiaGpu, "NVIDIA GPUs: warps of 32", {1024, 48 * 1024}, gpuParams()},
      {DeviceClass::AmdGpu, "AMD GPUs: wavefronts of 64 (32 on RDNA)", {256, 64 * 1024}, gpuParams()},
      {DeviceClass::IntelGpu, "Intel GPUs: SIMD8/16/32 threads", {256, 64 * 1024}, gpuParams()},
      {DeviceClass::OtherGpu, "other GPUs: the strictest GPU limits", {256, 32 * 1024}, gpuParams()},
      {DeviceClass::Other, "accelerators and unknown devices: as other GPUs", {256, 32 * 1024}, gpuParams()},
  };
  return table;
}

const DeviceClassRow& deviceTableRow(DeviceClass c) {
  for (const auto& row : deviceTable())
    if (row.deviceClass == c) return row;
  throw clps::Error(std::string("device table: no row for class ") + deviceClassName(c));
}

DeviceClass parseDeviceClass(const std::string& name) {
  std::string names;
  for (const auto& row : deviceTable()) {
    if (name == deviceClassName(row.deviceClass)) return row.deviceClass;
    names += std::string(names.empty() ? "" : ", ") + deviceClassName(row.deviceClass);
  }
  throw clps::Error("unknown device class \"" + name + "\" (CLPS_DEVICE_CLASS): one of " + names);
}

namespace {

// Every overridable entry, by name: one list for overrides and descriptions.
template <class F>
void forEachEntry(KernelParams& p, F&& f) {
  f("conv2d.max_vector", p.conv2d.maxVector);
  f("conv2d.local", p.conv2d.local);
  f("conv2d.min_groups", p.conv2d.minGroups);
  f("conv2d.accumulators", p.conv2d.accumulators);
  f("conv2d.step3_accumulators", p.conv2d.step3Accumulators);
  f("conv2d.max_images", p.conv2d.maxImages);
  f("conv2d.transposed_accumulators", p.conv2d.transposedAccumulators);
  f("conv2d.transposed_backward_vectors", p.conv2d.transposedBackwardVectors);
  f("conv2d.transposed_backward_accumulators", p.conv2d.transposedBackwardAccumulators);
  f("conv2d.grad_min_items", p.conv2d.gradMinItems);
  f("conv2d.grad_chunk_bytes", p.conv2d.gradChunkBytes);
  f("conv2d.grad_max_splits", p.conv2d.gradMaxSplits);
  f("conv2d.grad_partials_bytes", p.conv2d.gradPartialsBytes);
  f("conv4d.pack_local", p.conv4d.packLocal);
  f("photometric.max_vector", p.photometric.maxVector);
  f("photometric.cells_per_item", p.photometric.cellsPerItem);
  f("photometric.rows_per_group", p.photometric.rowsPerGroup);
  f("photometric.grad_channel_group", p.photometric.gradChannelGroup);
  f("photometric.grad_row_block", p.photometric.gradRowBlock);
  f("photometric.max_slabs", p.photometric.maxSlabs);
  f("spatial.max_vector", p.spatial.maxVector);
  f("spatial.accumulators", p.spatial.accumulators);
  f("spatial.max_cells_per_item", p.spatial.maxCellsPerItem);
  f("spatial.max_whole_row", p.spatial.maxWholeRow);
  f("spatial.columns_per_item", p.spatial.columnsPerItem);
  f("spatial.wide_row_accumulators", p.spatial.wideRowAccumulators);
  f("spatial.items_per_group", p.spatial.itemsPerGroup);
  f("spatial.grad_output_group", p.spatial.gradOutputGroup);
  f("spatial.grad_cell_block", p.spatial.gradCellBlock);
  f("spatial.max_slabs", p.spatial.maxSlabs);
  f("fused.max_vector", p.fused.maxVector);
  f("fused.backward_max_vector", p.fused.backwardMaxVector);
  f("fused.cells_per_item", p.fused.cellsPerItem);
  f("fused.max_columns_per_item", p.fused.maxColumnsPerItem);
  f("fused.rows_per_group", p.fused.rowsPerGroup);
  f("fused.first_rows_per_group", p.fused.firstRowsPerGroup);
  f("winograd.forward_tile", p.winograd.forwardTile);
  f("winograd.backward_data_tile", p.winograd.backwardDataTile);
  f("winograd.backward_weights_tile", p.winograd.backwardWeightsTile);
  f("winograd.weights_min_side", p.winograd.weightsMinSide);
  f("winograd.min_channels", p.winograd.minChannels);
  f("winograd.min_side", p.winograd.minSide);
  f("winograd.f4_min_side", p.winograd.f4MinSide);
  f("winograd.tiles_per_group", p.winograd.tilesPerGroup);
  f("winograd.gemm_tiles", p.winograd.gemmTiles);
  f("winograd.gemm_vectors", p.winograd.gemmVectors);
  f("winograd.local", p.winograd.local);
  f("winograd.local_bytes", p.winograd.localBytes);
  f("winograd.grad_tiles_per_group", p.winograd.gradTilesPerGroup);
  f("winograd.grad_channels", p.winograd.gradChannels);
  f("winograd.grad_splits", p.winograd.gradSplits);
  f("observation_map.local", p.observationMap.local);
  f("elementwise.local", p.elementwise.local);
  f("elementwise.loss_reduce_group", p.elementwise.lossReduceGroup);
  f("elementwise.decode_local", p.elementwise.decodeLocal);
}

bool isPowerOfTwo(long long v) { return v > 0 && (v & (v - 1)) == 0; }

// The entries sized by the register file, which a row may leave at 0 ("by the native width"):
// f(name, field, value with 16 or more float lanes (AVX-512), value with fewer (AVX2)).
template <class F>
void forEachNativeSizedEntry(KernelParams& p, F&& f) {
  f("photometric.grad_channel_group", p.photometric.gradChannelGroup, 2, 1);
  f("conv2d.step3_accumulators", p.conv2d.step3Accumulators, 16, 10);
  f("conv2d.transposed_accumulators", p.conv2d.transposedAccumulators, 24, 12);
  f("conv2d.transposed_backward_accumulators", p.conv2d.transposedBackwardAccumulators, 24, 12);
  f("spatial.columns_per_item", p.spatial.columnsPerItem, 6, 2);
  f("spatial.wide_row_accumulators", p.spatial.wideRowAccumulators, 16, 4);
}

bool sizedByNativeWidth(const std::string& name) {
  KernelParams unused;
  bool found = false;
  forEachNativeSizedEntry(unused, [&](const char* entry, int&, int, int) { found = found || name == entry; });
  return found;
}

// The values the kernels accept: vector widths 0 (native), 4, 8, 16; the entries sized by the
// register file (forEachNativeSizedEntry) also 0 (by the native width); work-group sizes powers
// of two (the loss reduction halves its group); every other entry >= 1.
void checkEntry(const std::string& name, long long v) {
  auto fail = [&](const std::string& what) {
    throw clps::Error("kernel parameter " + name + " = " + std::to_string(v) + ": " + what);
  };
  const bool vector = name.find("max_vector") != std::string::npos;
  if (vector) {
    if (!(v == 0 || v == 4 || v == 8 || v == 16)) fail("must be 0 (native), 4, 8 or 16");
  } else if (name == "elementwise.loss_reduce_group") {
    if (!isPowerOfTwo(v) || v > 1024) fail("must be a power of two up to 1024");
  } else if (sizedByNativeWidth(name)) {
    if (v < 0 || v > 4096) fail("must be 0 (by the native width) to 4096");
  } else if (name == "winograd.forward_tile" || name == "winograd.backward_data_tile" ||
             name == "winograd.backward_weights_tile") {
    if (!(v == 0 || v == 2 || v == 4)) fail("must be 0 (the direct kernel), 2 or 4");
  } else if (name == "winograd.gemm_vectors") {
    if (v != 1 && v != 2) fail("must be 1 or 2");
  } else if (name == "winograd.local_bytes") {
    if (v < 0 || v > (1ll << 30)) fail("must be 0 (the device's) to 2^30 bytes");
  } else if (name == "conv2d.min_groups") {
    if (v < 0) fail("must be >= 0");
  } else if (name == "conv2d.grad_chunk_bytes" || name == "conv2d.grad_partials_bytes") {
    if (v < 4096 || v > (1ll << 32)) fail("must be in 4096..2^32 bytes");
  } else if (name == "conv2d.grad_min_items") {
    if (v < 1 || v > (1 << 20)) fail("must be in 1..2^20");
  } else if (v < 1 || v > 4096) {
    fail("must be in 1..4096");
  }
}

}  // namespace

KernelParams kernelParamsFor(const DeviceInfo& device, const std::string& overrides) {
  KernelParams p = deviceTableRow(device.deviceClass).params;
  std::istringstream in(overrides);
  std::string item;
  while (in >> item) {
    const auto eq = item.find('=');
    const std::string name = item.substr(0, eq);
    if (eq == std::string::npos || eq + 1 == item.size())
      throw clps::Error("CLPS_KERNEL_PARAMS: \"" + item + "\" is not family.name=value");
    long long value = 0;
    try {
      size_t used = 0;
      value = std::stoll(item.substr(eq + 1), &used);
      if (used != item.size() - eq - 1) throw std::invalid_argument("trailing");
    } catch (const std::exception&) {
      throw clps::Error("CLPS_KERNEL_PARAMS: the value of " + name + " (\"" + item.substr(eq + 1) + "\") is not an integer");
    }
    bool found = false;
    forEachEntry(p, [&](const char* entry, auto& field) {
      if (name != entry) return;
      checkEntry(name, value);
      field = static_cast<std::remove_reference_t<decltype(field)>>(value);
      found = true;
    });
    if (!found) throw clps::Error("CLPS_KERNEL_PARAMS: no kernel parameter named " + name + " (clps-info lists them)");
  }
  const int native = device.nativeFloatLanes();
  for (int* v : {&p.conv2d.maxVector, &p.photometric.maxVector, &p.spatial.maxVector, &p.fused.maxVector,
                 &p.fused.backwardMaxVector})
    if (*v == 0) *v = native;
  forEachNativeSizedEntry(p, [&](const char*, int& field, int wide, int narrow) {
    if (field == 0) field = native >= 16 ? wide : narrow;
  });
  return p;
}

std::string convAlgorithmOverrides(const std::string& algorithm) {
  if (algorithm == "auto") return {};
  if (algorithm == "direct")
    return "winograd.forward_tile=0 winograd.backward_data_tile=0 winograd.backward_weights_tile=0";
  if (algorithm == "winograd") {
    const std::string tile = std::to_string(kWinogradTile);
    return "winograd.forward_tile=" + tile + " winograd.backward_data_tile=" + tile +
           " winograd.backward_weights_tile=" + tile + " winograd.min_channels=1 winograd.min_side=1 winograd.weights_min_side=1";
  }
  throw clps::Error("--conv " + algorithm + ": one of direct, winograd, auto");
}

std::vector<std::pair<std::string, long long>> describeParams(const KernelParams& params) {
  KernelParams p = params;
  std::vector<std::pair<std::string, long long>> out;
  forEachEntry(p, [&](const char* name, auto& field) { out.emplace_back(name, static_cast<long long>(field)); });
  return out;
}

DeviceInfo applyForcedClass(DeviceInfo device, const char* forcedClass) {
  if (!forcedClass || !*forcedClass) return device;
  device.deviceClass = parseDeviceClass(forcedClass);
  const ClassLimits& limits = deviceTableRow(device.deviceClass).limits;
  device.maxWorkGroupSize = std::min(device.maxWorkGroupSize, limits.maxWorkGroupSize);
  for (auto& size : device.maxWorkItemSizes) size = std::min(size, limits.maxWorkGroupSize);
  device.localMemBytes = std::min<cl_ulong>(device.localMemBytes, limits.localMemBytes);
  device.classForced = true;
  return device;
}

}  // namespace clps::cl
