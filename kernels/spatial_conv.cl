// Spatial convolution (conv_spatial of the separable 4D convolution): a 3x3 'valid' convolution
// over the two spatial axes of a 4D tensor, weights shared over the W x W observation-map cells,
// optional fused ReLU. No bias. Host side: src/nn/spatial_conv.cpp; section in docs/kernels.md.
//
// Layouts (docs/kernels.md), CELLS = W * W:
//   x  [N][SC_IH][SC_IW][CELLS][SC_CIN]
//   y  [N][SC_OH][SC_OW][CELLS][SC_COUT]
//   wp [3][3][SC_CIN][SC_COUTP]   packed weights, output channels zero-padded to a multiple of SC_VEC
//   weights as the model stores them: [3][3][Cin][Cout]
//
// One kernel computes y[i][j] = sum_{ki,kj} x[i + ki - SC_PAD][j + kj - SC_PAD] * wp[ki][kj] (taps
// outside x are skipped: the test is uniform per work-item). The forward pass is SC_PAD = 0
// (OH = IH - 2); backwardData is the 'full' convolution SC_PAD = 2 of dy (IH = bh - 2) with the
// flipped, channel-transposed weights (spatial_pack_transposed), OH = bh.
//
// Kernels and launch geometry:
//   spatial_pack_forward / spatial_pack_transposed   global 9*CIN*COUTP
//   spatial_conv   global (OH * SC_NJB, SC_CBLOCKS, N * SC_NCB); work-item = one output row, SC_PJ
//       consecutive output columns (the whole row, SC_NJB = 1, on the training shapes), SC_R
//       consecutive cells, SC_VEC output channels: SC_PJ x SC_R vector accumulators. For each tap
//       row and input channel it loads the three tap weights (vectors over output channels) once
//       and each input value of the SC_PJ + 2 window columns once (broadcast), which feeds up to
//       three output columns: (SC_PJ + 2) x SC_R + 3 loads per 3 x SC_PJ x SC_R FMAs (0.62 per
//       FMA at 3 columns x 5 cells, against 1.08 with one position per work-item). Requires
//       SC_PJ <= OW and SC_R <= CELLS. SC_RELU = 1 fuses max(0, .) into the store.
//   spatial_grad_weights_partial   global (slabs, CINP / SC_GV); work-item = one slab of (n, block
//       of SC_CB cells) units and SC_GV input channels (vector lanes); for each unit, tap row ki and
//       group of SC_GO output channels (broadcast) it accumulates the three taps kj (3*SC_GO
//       accumulators) over the OH*OW output positions and the unit's cells, and adds into
//       partial[slab][3][3][COUT][CINP] (a unit's data stays in L1 across the groups).
//   spatial_grad_weights_reduce    global 9*CIN*COUT: dw = sum over slabs, transposed (no float atomics).
//
// Macros (each with a default): SC_W (map width), SC_IH, SC_IW, SC_OH, SC_OW, SC_PAD, SC_CIN,
// SC_COUT, SC_VEC (4, 8, 16), SC_R (cells per work-item), SC_PJ (output columns per work-item),
// SC_RELU, SC_GV (input-channel lanes of the weight gradient), SC_GO, SC_CB.

#ifndef SC_W
#define SC_W 8
#endif
#ifndef SC_IH
#define SC_IH 5
#endif
#ifndef SC_IW
#define SC_IW 5
#endif
#ifndef SC_PAD
#define SC_PAD 0
#endif
#ifndef SC_OH
#define SC_OH (SC_IH - 2 + 2 * SC_PAD)
#endif
#ifndef SC_OW
#define SC_OW (SC_IW - 2 + 2 * SC_PAD)
#endif
#ifndef SC_CIN
#define SC_CIN 16
#endif
#ifndef SC_COUT
#define SC_COUT 16
#endif
#ifndef SC_VEC
#define SC_VEC 16
#endif
#ifndef SC_R
#define SC_R 8
#endif
#ifndef SC_RELU
#define SC_RELU 0
#endif
#ifndef SC_PJ
#define SC_PJ SC_OW
#endif
#ifndef SC_GV
#define SC_GV 16
#endif
#ifndef SC_GO
#define SC_GO 8
#endif
#ifndef SC_CB
#define SC_CB 16
#endif

#define floatV CLPS_CAT(float, SC_VEC)
#define vloadV CLPS_CAT(vload, SC_VEC)
#define vstoreV CLPS_CAT(vstore, SC_VEC)

#define SC_CELLS (SC_W * SC_W)
#define SC_COUTP (CLPS_DIV_UP(SC_COUT, SC_VEC) * SC_VEC)
#define SC_NCB (SC_COUTP / SC_VEC)
#define SC_CBLOCKS CLPS_DIV_UP(SC_CELLS, SC_R)
#define SC_NJB CLPS_DIV_UP(SC_OW, SC_PJ)

// SC_VEC output channels at p, of which only `valid` exist: sc_load_lanes, sc_store_lanes.
CLPS_DEFINE_CHANNEL_IO(sc, SC_VEC, 0)

// ---------------------------------------------------------------------------------------------
// Weight packing.

CLPS_DEFINE_WEIGHT_PACKING(spatial_pack_forward, spatial_pack_transposed, SC_CIN, SC_COUT, SC_COUTP)

// ---------------------------------------------------------------------------------------------
// Forward (and backwardData with SC_PAD = 2).

__kernel void spatial_conv(__global const float* restrict x, __global const float* restrict wp,
                           __global float* restrict y, const int batch) {
  const int p = get_global_id(0), blk = get_global_id(1), n = get_global_id(2) / SC_NCB,
            cb = get_global_id(2) % SC_NCB;
  const int i = p / SC_NJB;
  if (i >= SC_OH || blk >= SC_CBLOCKS || n >= batch) return;
  // The last column block and the last cell block are shifted back to end at the last column and
  // cell, so there is no tail code: they recompute values of their neighbours and store only the
  // columns from jOwned and the cells from cOwned (no two work-items store the same element).
  const int jOwned = (p % SC_NJB) * SC_PJ, cOwned = blk * SC_R;
  const int j0 = SC_NJB == 1 ? 0 : min(jOwned, SC_OW - SC_PJ);
  const int c0 = min(cOwned, SC_CELLS - SC_R);
  // Cell offsets through min() (a no-op here): with provably constant strides LLVM's SLP
  // vectoriser merges the broadcasts of consecutive input channels into one vector load and
  // permutes it, which competes with the FMAs for the same port.
  int cellOff[SC_R];
#pragma unroll
  for (int r = 0; r < SC_R; ++r) cellOff[r] = min(c0 + r, SC_CELLS - 1) * SC_CIN;
  floatV acc[SC_PJ][SC_R];
#pragma unroll
  for (int jr = 0; jr < SC_PJ; ++jr)
#pragma unroll
    for (int r = 0; r < SC_R; ++r) acc[jr][r] = (floatV)(0.0f);
  __global const float* wcb = wp + cb * SC_VEC;
  for (int ki = 0; ki < 3; ++ki) {
    const int ii = i + ki - SC_PAD;
    if (ii < 0 || ii >= SC_IH) continue;
    // Input column t of the window (t = 0 .. SC_PJ + 1) is column j0 + t - SC_PAD of x and feeds
    // output column j0 + t - kj through tap kj.
    __global const float* xs =
        x + (((long)n * SC_IH + ii) * SC_IW + (j0 - SC_PAD)) * (long)(SC_CELLS * SC_CIN);
    __global const float* xc[SC_R];
#pragma unroll
    for (int r = 0; r < SC_R; ++r) xc[r] = xs + cellOff[r];
    __global const float* wk = wcb + ki * 3 * SC_CIN * SC_COUTP;
    for (int ci = 0; ci < SC_CIN; ++ci) {
      const floatV w0 = vloadV(0, wk + ci * SC_COUTP);
      const floatV w1 = vloadV(0, wk + (SC_CIN + ci) * SC_COUTP);
      const floatV w2 = vloadV(0, wk + (2 * SC_CIN + ci) * SC_COUTP);
#pragma unroll
      for (int t = 0; t < SC_PJ + 2; ++t) {
        // Forward (SC_PAD = 0): every column of the window lies inside x. With SC_NJB = 1 (whole
        // rows, the training shapes) j0 = 0 and the test folds at compile time.
        if (SC_PAD != 0 && (j0 + t - SC_PAD < 0 || j0 + t - SC_PAD >= SC_IW)) continue;
#pragma unroll
        for (int r = 0; r < SC_R; ++r) {
          const floatV xb = (floatV)(xc[r][t * SC_CELLS * SC_CIN + ci]);
          if (t < SC_PJ) acc[t][r] = fma(xb, w0, acc[t][r]);
          if (t >= 1 && t - 1 < SC_PJ) acc[t - 1][r] = fma(xb, w1, acc[t - 1][r]);
          if (t >= 2) acc[t - 2][r] = fma(xb, w2, acc[t - 2][r]);
        }
      }
    }
  }
  const int valid = clps_block_lanes(cb, SC_VEC, SC_COUT);
#pragma unroll
  for (int jr = 0; jr < SC_PJ; ++jr) {
    if (j0 + jr < jOwned) continue;
    const size_t pos = ((size_t)n * SC_OH + i) * SC_OW + j0 + jr;
    __global float* yp = y + ((size_t)pos * SC_CELLS + c0) * SC_COUT + cb * SC_VEC;
#pragma unroll
    for (int r = 0; r < SC_R; ++r) {
      if (c0 + r < cOwned) continue;
      floatV out = acc[jr][r];
      if (SC_RELU) out = fmax(out, (floatV)(0.0f));
      sc_store_lanes(out, yp + r * SC_COUT, valid);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Weight gradient (forward geometry, SC_PAD = 0):
//   dw[ki][kj][ci][co] = sum_{n,i,j,cell} x[n][i+ki][j+kj][cell][ci] * dy[n][i][j][cell][co].
// Vectors run over input channels (SC_GV lanes of x, contiguous) and dy is broadcast: for one tap
// row ki and SC_GO output channels the 3 * SC_GO accumulators take 3 vector loads and SC_GO
// broadcasts per (position, cell), about 0.46 loads per FMA instead of 1.08 with vectors over
// output channels (the load ports, not the FMA units, were the limit). The partial sums are
// stored [slab][ki][kj][co][CINP] and transposed to [3][3][CIN][COUT] by the reduction.

#define SC_CINP (CLPS_DIV_UP(SC_CIN, SC_GV) * SC_GV)
#define SC_NGI (SC_CINP / SC_GV)
#define SC_NGO CLPS_DIV_UP(SC_COUT, SC_GO)
#define floatG CLPS_CAT(float, SC_GV)
#define vloadG CLPS_CAT(vload, SC_GV)
#define vstoreG CLPS_CAT(vstore, SC_GV)

// SC_GV input channels at p, of which only `valid` exist: sc_in_load_lanes.
CLPS_DEFINE_CHANNEL_IO(sc_in, SC_GV, 0)

// global (slabs, SC_NGI); work-item = one slab of (n, block of SC_CB cells) units and one block of
// SC_GV input channels; for each unit, tap row ki and group of SC_GO output channels it sums over
// the OH*OW output positions and the unit's cells (the unit's data stays in L1 across the groups).
__kernel void spatial_grad_weights_partial(__global const float* restrict x, __global const float* restrict dy,
                                           __global float* restrict partial, const int units,
                                           const int unitsPerSlab, const int slabs) {
  const int s = get_global_id(0), gi = get_global_id(1);
  if (s >= slabs || gi >= SC_NGI) return;
  const int unitBegin = s * unitsPerSlab, unitEnd = min(units, unitBegin + unitsPerSlab);
  const int ci0 = gi * SC_GV;
  const int valid = clps_block_lanes(gi, SC_GV, SC_CIN);
  const int blocksPerSample = CLPS_DIV_UP(SC_CELLS, SC_CB);
  __global float* part = partial + (size_t)s * 9 * SC_COUT * SC_CINP + ci0;
  for (int unit = unitBegin; unit < unitEnd; ++unit) {
    const int n = unit / blocksPerSample;
    const int cellBegin = (unit % blocksPerSample) * SC_CB, cellEnd = min(SC_CELLS, cellBegin + SC_CB);
    for (int ki = 0; ki < 3; ++ki) {
      for (int go = 0; go < SC_NGO; ++go) {
        const int co0 = go * SC_GO;
        floatG acc[3 * SC_GO];
#pragma unroll
        for (int k = 0; k < 3 * SC_GO; ++k) acc[k] = (floatG)(0.0f);
        // Output-channel offsets through min() (past-the-end channels read the last one and are
        // not stored): with provably constant strides LLVM's SLP vectoriser would merge the
        // broadcasts into one vector load and permute it.
        int chan[SC_GO];
#pragma unroll
        for (int c = 0; c < SC_GO; ++c) chan[c] = min(co0 + c, SC_COUT - 1);
        for (int i = 0; i < SC_OH; ++i) {
          for (int j = 0; j < SC_OW; ++j) {
            __global const float* dyp = dy + (((size_t)n * SC_OH + i) * SC_OW + j) * SC_CELLS * SC_COUT;
            __global const float* xt[3];
#pragma unroll
            for (int kj = 0; kj < 3; ++kj)
              xt[kj] = x + (((size_t)n * SC_IH + min(i + ki, SC_IH - 1)) * SC_IW + min(j + kj, SC_IW - 1)) *
                               SC_CELLS * SC_CIN + ci0;
            for (int cell = cellBegin; cell < cellEnd; ++cell) {
              floatG xv[3];
#pragma unroll
              for (int kj = 0; kj < 3; ++kj) xv[kj] = sc_in_load_lanes(xt[kj] + cell * SC_CIN, valid);
#pragma unroll
              for (int c = 0; c < SC_GO; ++c) {
                const floatG d = (floatG)(dyp[cell * SC_COUT + chan[c]]);
#pragma unroll
                for (int kj = 0; kj < 3; ++kj) acc[kj * SC_GO + c] = fma(xv[kj], d, acc[kj * SC_GO + c]);
              }
            }
          }
        }
#pragma unroll
        for (int kj = 0; kj < 3; ++kj) {
#pragma unroll
          for (int c = 0; c < SC_GO; ++c) {
            if (SC_COUT % SC_GO != 0 && co0 + c >= SC_COUT) continue;
            __global float* p = part + ((ki * 3 + kj) * SC_COUT + co0 + c) * SC_CINP;
            const floatG prev = unit == unitBegin ? (floatG)(0.0f) : vloadG(0, p);
            vstoreG(prev + acc[kj * SC_GO + c], 0, p);
          }
        }
      }
    }
  }
}

// dw[tap][ci][co] = sum over slabs of partial[slab][tap][co][ci] (no float atomics).
__kernel void spatial_grad_weights_reduce(__global const float* restrict partial, __global float* restrict dw,
                                          const int slabs) {
  const int i = get_global_id(0);
  if (i >= 9 * SC_CIN * SC_COUT) return;
  const int co = i % SC_COUT, ci = (i / SC_COUT) % SC_CIN, tap = i / (SC_COUT * SC_CIN);
  __global const float* p = partial + (tap * SC_COUT + co) * SC_CINP + ci;
  float s = 0.0f;
  for (int t = 0; t < slabs; ++t) s += p[(size_t)t * 9 * SC_COUT * SC_CINP];
  dw[i] = s;
}
