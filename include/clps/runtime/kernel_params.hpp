// The device table: every kernel family's vector, tile and work-group parameters, per device
// class, in one place (src/runtime/kernel_params.cpp). Each op's host code reads its family's
// entry from Context::params() and turns it into -D options and launch sizes; no op decides by
// device class itself. docs/portability.md lists the table and how to add a class.
//
// Choosing the row: the device's class (device.hpp), or CLPS_DEVICE_CLASS=<class> to run another
// class's parameters on this device (the tests run the GPU row on PoCL and Oclgrind this way). A
// forced class also lowers the device's reported limits to that class's (below), so that every
// launch is checked against what a real device of the class allows. CLPS_KERNEL_PARAMS="family.name=value
// ..." then overrides single entries (e.g. "conv2d.local=32"), for tuning without rebuilding.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "clps/runtime/device.hpp"

namespace clps::cl {

// kernels/conv2d.cl and kernels/transposed_conv2d.cl (Conv2d, TransposedConv2d, their weight
// gradient).
struct Conv2dParams {
  int maxVector = 4;        // widest channel vector; 0: the device's native float width (8, or 16 with AVX-512)
  size_t local = 64;        // work-group size
  size_t minGroups = 0;     // > 0: halve `local` (down to 1) until at least this many groups (PoCL)
  int accumulators = 16;    // Conv2d forward / backwardData: vector accumulators per work-item, about
  int step3Accumulators = 16;  // the same for the CONV_STEP = 3 tiles, which hold two more weight
                               // vectors (the edge taps); 0 = by the native width
  int maxImages = 4;        // Conv2d forward / backwardData: images per work-item (a row pointer each)
  int transposedAccumulators = 24;  // TransposedConv2d forward: at most 2 x pixels x images (one
                                    // output row's accumulators); 0 = by the native width
  int transposedBackwardVectors = 2;        // TransposedConv2d backwardData: channel vectors per
                                            // work-item (1 or 2, 2 where Cin holds two)
  int transposedBackwardAccumulators = 24;  // its accumulators, pixels x images x vectors, at most;
                                            // 0 = by the native width
  // The weight gradient's split of the N x H x W reduction (ConvWeightGradient): at least this
  // many work-items, chunks of about this many bytes of input rows (a core's L2 share), at most
  // this many chunks and this many bytes of partial sums.
  size_t gradMinItems = 512;
  size_t gradChunkBytes = 256 * 1024;
  size_t gradMaxSplits = 512;
  size_t gradPartialsBytes = size_t(32) << 20;
};

// kernels/photometric_conv.cl, kernels/spatial_conv.cl, kernels/conv4d_fused.cl. Each op's widest
// vector over channels is its own entry (photometric.max_vector, ...): the narrowest of 4, 8, 16
// lanes that holds the channels, up to it; 0 = the device's native float width (8 or 16).
struct Conv4dParams {
  size_t packLocal = 16;      // work-group of their pack, reduce and contract kernels
};

// kernels/photometric_conv.cl (PhotometricConv).
struct PhotometricParams {
  int maxVector = 16;
  int cellsPerItem = 8;       // PC_R: 8 accumulators; 12 spill input pointers to the stack (PoCL)
  int rowsPerGroup = 8;       // map rows per work-group of the convolution
  int gradChannelGroup = 2;   // PC_CG: 9 x PC_CG vector accumulators; 0 = by the native width (below)
  int gradRowBlock = 4;       // PC_RB: rows per block, re-read from L1/L2 per channel group
  int maxSlabs = 128;         // weight-gradient partial sums (scratch = slabs x weights); 64 took
                              // 1.1-1.5x the time of 128 on the second pair (AVX2, batch 128)
};

// kernels/spatial_conv.cl (SpatialConv).
struct SpatialParams {
  int maxVector = 16;
  int accumulators = 16;      // SC_PJ x SC_R vector accumulators per work-item, at most
  int maxCellsPerItem = 12;   // SC_R on one-column rows: 16 spill the cell pointers (PoCL)
  int maxWholeRow = 5;        // rows up to this wide go whole to one work-item (SC_PJ = OW)
  // Wider rows (the fully-convolutional tiles): SC_PJ columns and an accumulator budget of their
  // own; 0 = by the native width (kernel_params.cpp).
  int columnsPerItem = 6;  // (AVX-512: 4 x 4 and 8 x 3 measured within the noise of 6 x 2)
  int wideRowAccumulators = 16;
  size_t itemsPerGroup = 16;  // work-items per work-group of the convolution
  int gradOutputGroup = 8;    // SC_GO: 3 x 8 accumulators per (tap row, output-channel group)
  int gradCellBlock = 16;     // SC_CB: cells per weight-gradient unit
  int maxSlabs = 64;          // weight-gradient partial sums (scratch = slabs x weights)
};

// kernels/conv4d_fused.cl (FusedConv4d, FirstConv4dBackward).
struct FusedParams {
  int maxVector = 16;              // FusedConv4d (forward)
  int backwardMaxVector = 16;      // FirstConv4dBackward
  int cellsPerItem = 8;            // FU_R
  int maxColumnsPerItem = 8;       // FU_J
  size_t rowsPerGroup = 2;         // conv4d_fused_forward
  size_t firstRowsPerGroup = 8;    // conv4d_first_forward
};

// kernels/winograd.cl (Conv2d's 3x3 'same' passes by Winograd's F(m x m, 3 x 3), docs/winograd.md):
// which algorithm each pass runs, then the kernel's tiles. `clps-* --conv direct|winograd|auto`
// overrides the first three (cli/app.hpp).
struct WinogradParams {
  int forwardTile = 0;       // Conv2d forward: 0 = the direct kernel (conv2d.cl), else the largest m, 2 or 4
  int backwardDataTile = 0;  // Conv2d backwardData, the same
  int backwardWeightsTile = 0;  // the weight gradient, the same
  int weightsMinSide = 1;       // ... on maps at least this wide (min(h, w)) only
  int minChannels = 1;       // convolutions with min(cin, cout) below this run the direct kernel
  int minSide = 1;           // ... and those on maps narrower than this (min(h, w))
  int f4MinSide = 1;         // F(4x4, 3x3) on maps at least this wide, F(2x2, 3x3) on narrower ones
  int tilesPerGroup = 16;    // WG_TB at most (fewer where its V and M exceed the local memory)
  int gemmTiles = 8;         // vector accumulators per GEMM unit: WG_TG = gemm_tiles / WG_NCV tiles
  int gemmVectors = 1;       // WG_NCV: output-channel vectors per GEMM unit (1 or 2, 1 where Cout holds one)
  size_t local = 16;         // work-group size
  size_t localBytes = 0;     // local memory per group at most; 0: the device's
  // The weight gradient (winograd_weight_grad): tiles per chunk at most, input channels per GEMM
  // unit (WG_CB), splits of the tiles at most (partial sums reduced after).
  int gradTilesPerGroup = 16;
  int gradChannels = 8;
  int gradSplits = 8;
};

// kernels/observation_map.cl (ps::DeviceObservationMaps).
struct ObservationMapParams {
  size_t local = 64;
};

// Element-wise and data-movement kernels: activation, pool, concat, rmsprop, heat-map
// target and gradient; and the loss reduction's work-group (LOSS_WG floats of local memory).
struct ElementwiseParams {
  size_t local = 64;
  size_t lossReduceGroup = 64;
  size_t decodeLocal = 8;     // heatmap_decode
};

struct KernelParams {
  Conv2dParams conv2d;
  Conv4dParams conv4d;
  PhotometricParams photometric;
  SpatialParams spatial;
  FusedParams fused;
  WinogradParams winograd;
  ObservationMapParams observationMap;
  ElementwiseParams elementwise;
};

// The limits a device of a class reports (the smallest of the devices the class covers); a
// forced class applies them to the device (min with its own).
struct ClassLimits {
  size_t maxWorkGroupSize;
  size_t localMemBytes;
};

struct DeviceClassRow {
  DeviceClass deviceClass;
  const char* why;  // what the row is for, in a line (clps-info, docs)
  ClassLimits limits;
  KernelParams params;
};

// The table, one row per DeviceClass, in the enum's order.
const std::vector<DeviceClassRow>& deviceTable();
const DeviceClassRow& deviceTableRow(DeviceClass c);

// "cpu", "nvidia-gpu", ... (deviceClassName) back to the class; throws clps::Error listing the
// names when there is no such class.
DeviceClass parseDeviceClass(const std::string& name);

// The parameters for `device` (its class's row; a CPU row's native vector width resolved from the
// device), with `overrides` ("family.name=value ...", CLPS_KERNEL_PARAMS's syntax) applied.
// Throws clps::Error naming the entry for an unknown name or a value out of range.
KernelParams kernelParamsFor(const DeviceInfo& device, const std::string& overrides = {});

// The entries that select the 3x3 convolutions' algorithm (--conv): "direct" (every pass the
// direct kernels), "winograd" (every 3x3 'same' forward and backwardData pass Winograd's, at the
// CPU row's tile), "auto" (none: the device table's choice). Throws clps::Error for another name.
std::string convAlgorithmOverrides(const std::string& algorithm);

// Every overridable entry's "family.name" and value, in table order (clps-info, tests).
std::vector<std::pair<std::string, long long>> describeParams(const KernelParams& p);

// The device as a Context uses it: CLPS_DEVICE_CLASS (when set) replaces its class and lowers its
// limits to the class's. Throws clps::Error for an unknown class name.
DeviceInfo applyForcedClass(DeviceInfo device, const char* forcedClass);

}  // namespace clps::cl
