// Photometric convolution (conv_obs of the separable 4D convolution): a 3x3 'same' convolution
// (zero padding 1) over the two observation-map axes (v, u), weights shared over all spatial
// positions. No bias. Host side: src/nn/photometric_conv.cpp; section in docs/kernels.md.
//
// Layouts (docs/kernels.md):
//   x  [M][W][W][PC_CIN]    M = N * bh * bw maps (an image row index `row` = m * W + v)
//   y  [M][W][W][PC_COUT]
//   wp [3][3][PC_CIN][PC_COUTP]  packed weights: output channels zero-padded to a multiple of PC_VEC
//   weights as the model stores them: [3][3][Cin][Cout]
//
// backwardData is this same 'same' convolution of dy with the flipped, channel-transposed weights
// (packed by photometric_pack_transposed), so one kernel serves both; the program is then built
// with PC_CIN = the layer's Cout and PC_COUT = the layer's Cin.
//
// Stacked planes (the pair of a 3x3 neighbourhood as one 4D convolution, CombinedConv4d): a map's
// channels may lie in PC_XPLANES (input) or PC_YPLANES (output) planes of w x w cells, each with
// PC_CIN / PC_XPLANES (PC_COUT / PC_YPLANES) channels:
//   x  [M][PC_XPLANES][W][W][PC_CIN / PC_XPLANES]   channel c = plane * (PC_CIN / PC_XPLANES) + ci
// so the 9 neighbourhood positions of one output position are 9 x cin input channels, read in
// place. Forward and the weight gradient read stacked inputs; backwardData writes stacked outputs.
//
// Kernels and launch geometry:
//   photometric_pack_forward    (w[3][3][CIN][COUT] -> wp)           global 9*CIN*COUTP, any local
//   photometric_pack_transposed (w[3][3][COUT][CIN] -> wp, flipped)  global 9*CIN*COUTP, any local
//   photometric_conv            global (PC_UBLOCKS, rows, PC_NCB); work-item = PC_R consecutive
//       cells of one map row, PC_VEC output channels, PC_R float-vector accumulators in registers.
//       Input values are broadcast scalars, weights are vectors over output channels; the halo of
//       'same' padding is handled in registers (clamped loads, zeroed), interior blocks take a
//       branch-free path.
//   photometric_grad_weights_partial  global (slabs, PC_NCB); work-item = one slab of dy rows,
//       writes partial[slab][3][3][CIN][COUTP]. It walks the slab in blocks of PC_RB rows and,
//       inside a block, every group of PC_CG input channels (9*PC_CG accumulators), so the rows of
//       a block are re-read from L1/L2, not memory. Along u, dy sits in a 3-vector sliding window
//       and each x value feeds three FMAs (ku = 0, 1, 2).
//   photometric_grad_weights_reduce   global 9*CIN*COUT: dw = sum over slabs (no float atomics).
//
// Macros (every one has a default so the file builds alone):
//   PC_W      map width w                      PC_CIN, PC_COUT  channels of this convolution
//   PC_VEC    output-channel vector width (4, 8 or 16)
//   PC_R      cells per work-item along u       PC_CG   input channels per weight-gradient group
//   PC_RB     rows per weight-gradient block
//   PC_XPLANES, PC_YPLANES  input / output planes (1: the plain layout)
//   PC_RELU   1: ReLU on the forward output

#ifndef PC_W
#define PC_W 8
#endif
#ifndef PC_CIN
#define PC_CIN 1
#endif
#ifndef PC_COUT
#define PC_COUT 16
#endif
#ifndef PC_VEC
#define PC_VEC 16
#endif
#ifndef PC_R
#define PC_R 8
#endif
#ifndef PC_CG
#define PC_CG 2
#endif
#ifndef PC_RB
#define PC_RB 4
#endif
#ifndef PC_XPLANES
#define PC_XPLANES 1
#endif
#ifndef PC_YPLANES
#define PC_YPLANES 1
#endif
#ifndef PC_RELU
#define PC_RELU 0
#endif

#define floatV CLPS_CAT(float, PC_VEC)
#define vloadV CLPS_CAT(vload, PC_VEC)
#define vstoreV CLPS_CAT(vstore, PC_VEC)

#define PC_COUTP (CLPS_DIV_UP(PC_COUT, PC_VEC) * PC_VEC)
#define PC_NCB (PC_COUTP / PC_VEC)                   // output-channel blocks
#define PC_UBLOCKS CLPS_DIV_UP(PC_W, PC_R)            // cell blocks per map row
#define PC_NCG CLPS_DIV_UP(PC_CIN, PC_CG)             // input-channel groups (weight gradient)
#define PC_XCP (PC_CIN / PC_XPLANES)                  // channels per input plane
#define PC_YCP (PC_COUT / PC_YPLANES)                 // channels per output plane
#define PC_XPLANE (PC_W * PC_W * PC_XCP)              // floats per input plane
#define PC_YPLANE (PC_W * PC_W * PC_YCP)              // floats per output plane
#if PC_XCP * PC_XPLANES != PC_CIN || PC_YCP * PC_YPLANES != PC_COUT
#error "photometric_conv: the planes must divide the channels"
#endif

// PC_VEC channels starting at p, of which only `valid` exist (the rest read as zero):
// pc_load_lanes, pc_store_lanes.
CLPS_DEFINE_CHANNEL_IO(pc, PC_VEC, 0)

// ---------------------------------------------------------------------------------------------
// Weight packing.

CLPS_DEFINE_WEIGHT_PACKING(photometric_pack_forward, photometric_pack_transposed, PC_CIN, PC_COUT, PC_COUTP)

// ---------------------------------------------------------------------------------------------
// Forward ('same' 3x3 over v, u).

// Adds one input row's contribution (all ci, ku = 0..2) to the PC_R accumulators. `xrow` is the
// input row, `wk` the packed weights of tap row kv at this output-channel block, xp[t] the
// (clamped) pointers to the PC_R + 2 input cells u0 - 1 + t. `halo` says which of them are zero
// padding: 0 none (interior block), 1 only t = 0 and/or t = PC_R + 1 (lo/hi), 2 any (partial
// block). Offsets come through min/max so that LLVM's SLP vectoriser does not turn the strided
// scalar loads into a gather plus permutes; each value is then one broadcast.
#define PC_ROW(acc, xrow, wk, xp, halo, lo, hi, u0)                                          \
  for (int ci = 0; ci < PC_CIN; ++ci) {                                                       \
    const int xc = (ci / PC_XCP) * PC_XPLANE + ci % PC_XCP; /* plane and channel */          \
    const floatV w0 = vloadV(0, (wk) + (0 * PC_CIN + ci) * PC_COUTP);                         \
    const floatV w1 = vloadV(0, (wk) + (1 * PC_CIN + ci) * PC_COUTP);                         \
    const floatV w2 = vloadV(0, (wk) + (2 * PC_CIN + ci) * PC_COUTP);                         \
    float xs[PC_R + 2];                                                                       \
    _Pragma("unroll") for (int t = 0; t < PC_R + 2; ++t) {                                    \
      xs[t] = (xp)[t][xc];                                                                    \
      if ((halo) == 1 && ((t == 0 && (lo)) || (t == PC_R + 1 && (hi)))) xs[t] = 0.0f;         \
      if ((halo) == 2 && ((u0) - 1 + t < 0 || (u0) - 1 + t >= PC_W)) xs[t] = 0.0f;           \
    }                                                                                         \
    _Pragma("unroll") for (int r = 0; r < PC_R; ++r) acc[r] = fma((floatV)(xs[r]), w0, acc[r]);     \
    _Pragma("unroll") for (int r = 0; r < PC_R; ++r) acc[r] = fma((floatV)(xs[r + 1]), w1, acc[r]); \
    _Pragma("unroll") for (int r = 0; r < PC_R; ++r) acc[r] = fma((floatV)(xs[r + 2]), w2, acc[r]); \
  }

__kernel void photometric_conv(__global const float* restrict x, __global const float* restrict wp,
                               __global float* restrict y, const int rows) {
  const int ub = get_global_id(0), row = get_global_id(1), cb = get_global_id(2);
  if (ub >= PC_UBLOCKS || row >= rows || cb >= PC_NCB) return;
  const int v = row % PC_W;
  const int u0 = ub * PC_R;
  const size_t mapCell = (size_t)(row - v) * PC_W;  // first cell of this map
  floatV acc[PC_R];
#pragma unroll
  for (int r = 0; r < PC_R; ++r) acc[r] = (floatV)(0.0f);
  const int lo = u0 == 0, hi = u0 + PC_R >= PC_W;  // the block touches the left / right padding
  const int partial = PC_W % PC_R != 0 && u0 + PC_R > PC_W;
  int off[PC_R + 2];
#pragma unroll
  for (int t = 0; t < PC_R + 2; ++t) off[t] = clamp(u0 - 1 + t, 0, PC_W - 1) * PC_XCP;
  __global const float* xp[PC_R + 2];
  __global const float* wcb = wp + cb * PC_VEC;
#pragma unroll
  for (int kv = 0; kv < 3; ++kv) {
    const int vv = v + kv - 1;
    if (vv < 0 || vv >= PC_W) continue;
    __global const float* xrow = x + (mapCell * PC_XPLANES + (size_t)vv * PC_W) * PC_XCP;
    __global const float* wk = wcb + kv * 3 * PC_CIN * PC_COUTP;
#pragma unroll
    for (int t = 0; t < PC_R + 2; ++t) xp[t] = xrow + off[t];
    if (!lo && !hi) {
      PC_ROW(acc, xrow, wk, xp, 0, 0, 0, u0)
    } else if (!partial) {
      PC_ROW(acc, xrow, wk, xp, 1, lo, hi, u0)
    } else {
      PC_ROW(acc, xrow, wk, xp, 2, lo, hi, u0)
    }
  }
#if PC_RELU
#pragma unroll
  for (int r = 0; r < PC_R; ++r) acc[r] = fmax(acc[r], (floatV)(0.0f));
#endif
  const int valid = clps_block_lanes(cb, PC_VEC, PC_COUT);
#if PC_YPLANES == 1 || PC_YCP % PC_VEC == 0  // the block lies in one plane
  {
    const int c0 = cb * PC_VEC;
    __global float* yrow =
        y + (mapCell * PC_YPLANES + (size_t)(c0 / PC_YCP) * PC_W * PC_W + (size_t)v * PC_W + u0) * PC_YCP + c0 % PC_YCP;
#pragma unroll
    for (int r = 0; r < PC_R; ++r)
      if (PC_W % PC_R == 0 || u0 + r < PC_W) pc_store_lanes(acc[r], yrow + r * PC_YCP, valid);
  }
#else  // lanes in two planes: one store each
  {
    for (int r = 0; r < PC_R; ++r) {
      if (PC_W % PC_R != 0 && u0 + r >= PC_W) continue;
      float t[PC_VEC];
      vstoreV(acc[r], 0, t);
      for (int l = 0; l < valid; ++l) {
        const int c = cb * PC_VEC + l;
        y[(mapCell * PC_YPLANES + (size_t)(c / PC_YCP) * PC_W * PC_W + (size_t)v * PC_W + u0 + r) * PC_YCP + c % PC_YCP] =
            t[l];
      }
    }
  }
#endif
}

// ---------------------------------------------------------------------------------------------
// Weight gradient: dw[kv][ku][ci][co] = sum_{m,v,u} x[m][v+kv-1][u+ku-1][ci] * dy[m][v][u][co].

// One dy row against input rows kv in [kvlo, kvhi) (the others are padding) for input channels
// [ci0, ci0 + PC_CG). x position u' pairs with dy at u'+1 (ku = 0), u' (ku = 1), u'-1 (ku = 2).
// x rows and channel offsets arrive through clamp/min (xrow[kv], chan[c]): with provably constant
// strides LLVM's SLP vectoriser merges the scalar loads into vectors and permutes them.
inline void pc_grad_row(floatV acc[9 * PC_CG], __global const float* restrict xrow[3],
                        __global const float* restrict dyrow, const int chan[PC_CG], const int ci0, const int valid,
                        const int kvlo, const int kvhi) {
  floatV dPrev = (floatV)(0.0f);
  floatV dCur = pc_load_lanes(dyrow, valid);
  for (int u = 0; u < PC_W; ++u) {
    const floatV dNext = u + 1 < PC_W ? pc_load_lanes(dyrow + (u + 1) * PC_COUT, valid) : (floatV)(0.0f);
#pragma unroll
    for (int kv = 0; kv < 3; ++kv) {
      if (kv < kvlo || kv >= kvhi) continue;
      __global const float* xp = xrow[kv] + u * PC_XCP;
#pragma unroll
      for (int c = 0; c < PC_CG; ++c) {
        if (PC_CIN % PC_CG != 0 && ci0 + c >= PC_CIN) continue;
        const floatV xv = (floatV)(xp[chan[c]]);
        acc[(kv * 3 + 0) * PC_CG + c] = fma(xv, dNext, acc[(kv * 3 + 0) * PC_CG + c]);
        acc[(kv * 3 + 1) * PC_CG + c] = fma(xv, dCur, acc[(kv * 3 + 1) * PC_CG + c]);
        acc[(kv * 3 + 2) * PC_CG + c] = fma(xv, dPrev, acc[(kv * 3 + 2) * PC_CG + c]);
      }
    }
    dPrev = dCur;
    dCur = dNext;
  }
}

__kernel void photometric_grad_weights_partial(__global const float* restrict x, __global const float* restrict dy,
                                               __global float* restrict partial, const int rows,
                                               const int rowsPerSlab, const int slabs) {
  const int s = get_global_id(0), cb = get_global_id(1);
  if (s >= slabs || cb >= PC_NCB) return;
  const int rowBegin = s * rowsPerSlab, rowEnd = min(rows, rowBegin + rowsPerSlab);
  const int valid = clps_block_lanes(cb, PC_VEC, PC_COUT);
  __global float* part = partial + (size_t)s * 9 * PC_CIN * PC_COUTP + cb * PC_VEC;
  for (int rb = rowBegin; rb < rowEnd; rb += PC_RB) {
    const int rbEnd = min(rb + PC_RB, rowEnd);
    for (int g = 0; g < PC_NCG; ++g) {
      const int ci0 = g * PC_CG;
      floatV acc[9 * PC_CG];
#pragma unroll
      for (int k = 0; k < 9 * PC_CG; ++k) acc[k] = (floatV)(0.0f);
      int chan[PC_CG];
#pragma unroll
      for (int c = 0; c < PC_CG; ++c) {  // offset of channel ci0 + c from its plane-0 cell
        const int ci = min(ci0 + c, PC_CIN - 1);
        chan[c] = (ci / PC_XCP) * PC_XPLANE + ci % PC_XCP;
      }
      for (int row = rb; row < rbEnd; ++row) {
        const int v = row % PC_W;
        __global const float* xrow[3];  // input rows v - 1, v, v + 1 of this map (clamped)
#pragma unroll
        for (int kv = 0; kv < 3; ++kv)
          xrow[kv] = x + ((size_t)(row - v) * PC_W * PC_XPLANES + clamp(v + kv - 1, 0, PC_W - 1) * PC_W) * PC_XCP;
        __global const float* dyrow = dy + (size_t)row * PC_W * PC_COUT + cb * PC_VEC;
        if (v > 0 && v < PC_W - 1) pc_grad_row(acc, xrow, dyrow, chan, ci0, valid, 0, 3);
        else pc_grad_row(acc, xrow, dyrow, chan, ci0, valid, v == 0 ? 1 : 0, v == PC_W - 1 ? 2 : 3);
      }
#pragma unroll
      for (int k = 0; k < 9; ++k) {
#pragma unroll
        for (int c = 0; c < PC_CG; ++c) {
          if (PC_CIN % PC_CG != 0 && ci0 + c >= PC_CIN) continue;
          __global float* p = part + (k * PC_CIN + ci0 + c) * PC_COUTP;
          const floatV prev = rb == rowBegin ? (floatV)(0.0f) : vloadV(0, p);
          vstoreV(prev + acc[k * PC_CG + c], 0, p);
        }
      }
    }
  }
}

__kernel void photometric_grad_weights_reduce(__global const float* restrict partial, __global float* restrict dw,
                                              const int slabs) {
  const int i = get_global_id(0);
  if (i >= 9 * PC_CIN * PC_COUT) return;
  const int co = i % PC_COUT, k = i / PC_COUT;
  __global const float* p = partial + k * PC_COUTP + co;
  float s = 0.0f;
  for (int t = 0; t < slabs; ++t) s += p[(size_t)t * 9 * PC_CIN * PC_COUTP];
  dw[i] = s;
}
