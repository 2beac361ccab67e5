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
//   spatial_conv   global (SC_PB^2 * ceil(OH/SC_PB) * ceil(OW/SC_PB), SC_CBLOCKS, N*SC_NCB); work-item = SC_R consecutive cells at one
//       output spatial position, SC_VEC output channels; SC_R vector accumulators; input values
//       broadcast, weights vectors over output channels. SC_RELU = 1 fuses max(0, .) into the store.
//       Output positions are the fastest dimension, so the work-items of a group share their
//       input cells in L1 (each input cell feeds up to 9 outputs); on large spatial extents they
//       go in SC_PB x SC_PB blocks (a group = one block) so that the block's inputs fit in L1.
//   spatial_grad_weights_partial   global (slabs, CINP / SC_GV); work-item = one slab of (n, block
//       of SC_CB cells) units and SC_GV input channels (vector lanes); for each unit, tap row ki and
//       group of SC_GO output channels (broadcast) it accumulates the three taps kj (3*SC_GO
//       accumulators) over the OH*OW output positions and the unit's cells, and adds into
//       partial[slab][3][3][COUT][CINP] (a unit's data stays in L1 across the groups).
//   spatial_grad_weights_reduce    global 9*CIN*COUT: dw = sum over slabs, transposed (no float atomics).
//
// Macros (each with a default): SC_W (map width), SC_IH, SC_IW, SC_OH, SC_OW, SC_PAD, SC_CIN,
// SC_COUT, SC_VEC (4, 8, 16), SC_R (cells per work-item), SC_RELU, SC_PB (output position block
// edge), SC_GV (input-channel lanes of the weight gradient), SC_GO, SC_CB.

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
#ifndef SC_PB
#define SC_PB 1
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

#define SC_CAT_(a, b) a##b
#define SC_CAT(a, b) SC_CAT_(a, b)
#define floatV SC_CAT(float, SC_VEC)
#define vloadV SC_CAT(vload, SC_VEC)
#define vstoreV SC_CAT(vstore, SC_VEC)

#define SC_CELLS (SC_W * SC_W)
#define SC_COUTP (CLPS_DIV_UP(SC_COUT, SC_VEC) * SC_VEC)
#define SC_NCB (SC_COUTP / SC_VEC)
#define SC_CBLOCKS CLPS_DIV_UP(SC_CELLS, SC_R)
#define SC_TAIL (SC_COUT - (SC_NCB - 1) * SC_VEC)

inline floatV sc_load_channels(__global const float* p, const int valid) {
  if (valid >= SC_VEC) return vloadV(0, p);
  float t[SC_VEC];
  for (int l = 0; l < SC_VEC; ++l) t[l] = l < valid ? p[l] : 0.0f;
  return vloadV(0, t);
}

inline void sc_store_channels(floatV v, __global float* p, const int valid) {
  if (valid >= SC_VEC) {
    vstoreV(v, 0, p);
    return;
  }
  float t[SC_VEC];
  vstoreV(v, 0, t);
  for (int l = 0; l < valid; ++l) p[l] = t[l];
}

// ---------------------------------------------------------------------------------------------
// Weight packing.

__kernel void spatial_pack_forward(__global const float* restrict w, __global float* restrict wp) {
  const int i = get_global_id(0);
  if (i >= 9 * SC_CIN * SC_COUTP) return;
  const int co = i % SC_COUTP, k = i / SC_COUTP;
  wp[i] = co < SC_COUT ? w[k * SC_COUT + co] : 0.0f;
}

// wp[ki][kj][ci][co] = w[2-ki][2-kj][co][ci] where w is the layer's [3][3][COUT][CIN].
__kernel void spatial_pack_transposed(__global const float* restrict w, __global float* restrict wp) {
  const int i = get_global_id(0);
  if (i >= 9 * SC_CIN * SC_COUTP) return;
  const int co = i % SC_COUTP, ci = (i / SC_COUTP) % SC_CIN, tap = i / (SC_COUTP * SC_CIN);
  wp[i] = co < SC_COUT ? w[((8 - tap) * SC_COUT + co) * SC_CIN + ci] : 0.0f;
}

// ---------------------------------------------------------------------------------------------
// Forward (and backwardData with SC_PAD = 2).

__kernel void spatial_conv(__global const float* restrict x, __global const float* restrict wp,
                           __global float* restrict y, const int batch) {
  const int p = get_global_id(0), blk = get_global_id(1), n = get_global_id(2) / SC_NCB,
            cb = get_global_id(2) % SC_NCB;
  // Output positions in SC_PB x SC_PB blocks (row-major blocks, row-major inside a block).
  const int q = p % (SC_PB * SC_PB), b = p / (SC_PB * SC_PB);
  const int i = (b / CLPS_DIV_UP(SC_OW, SC_PB)) * SC_PB + q / SC_PB;
  const int j = (b % CLPS_DIV_UP(SC_OW, SC_PB)) * SC_PB + q % SC_PB;
  if (i >= SC_OH || j >= SC_OW || blk >= SC_CBLOCKS || n >= batch) return;
  const size_t pos = ((size_t)n * SC_OH + i) * SC_OW + j;
  const int c0 = blk * SC_R;
  // Cells past the end (last block when CELLS % R != 0) read the last cell and are not stored.
  int cellOff[SC_R];
#pragma unroll
  for (int r = 0; r < SC_R; ++r) cellOff[r] = min(c0 + r, SC_CELLS - 1) * SC_CIN;
  floatV acc[SC_R];
#pragma unroll
  for (int r = 0; r < SC_R; ++r) acc[r] = (floatV)(0.0f);
  __global const float* wcb = wp + cb * SC_VEC;
  for (int ki = 0; ki < 3; ++ki) {
    const int ii = i + ki - SC_PAD;
    if (ii < 0 || ii >= SC_IH) continue;
    for (int kj = 0; kj < 3; ++kj) {
      const int jj = j + kj - SC_PAD;
      if (jj < 0 || jj >= SC_IW) continue;
      __global const float* xs = x + (((size_t)n * SC_IH + ii) * SC_IW + jj) * SC_CELLS * SC_CIN;
      __global const float* wk = wcb + (ki * 3 + kj) * SC_CIN * SC_COUTP;
      // One pointer per cell, offsets through min() (cellOff): LLVM's SLP vectoriser then keeps
      // the loads scalar (one broadcast each) instead of building a vector and permuting it.
      __global const float* xc[SC_R];
#pragma unroll
      for (int r = 0; r < SC_R; ++r) xc[r] = xs + cellOff[r];
      for (int ci = 0; ci < SC_CIN; ++ci) {
        const floatV wv = vloadV(0, wk + ci * SC_COUTP);
#pragma unroll
        for (int r = 0; r < SC_R; ++r) acc[r] = fma((floatV)(xc[r][ci]), wv, acc[r]);
      }
    }
  }
  __global float* yp = y + ((size_t)pos * SC_CELLS + c0) * SC_COUT + cb * SC_VEC;
  const int valid = (SC_COUT % SC_VEC == 0 || cb < SC_NCB - 1) ? SC_VEC : SC_TAIL;
#pragma unroll
  for (int r = 0; r < SC_R; ++r) {
    if (SC_CELLS % SC_R != 0 && c0 + r >= SC_CELLS) continue;
    floatV out = acc[r];
    if (SC_RELU) out = fmax(out, (floatV)(0.0f));
    sc_store_channels(out, yp + r * SC_COUT, valid);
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
#define floatG SC_CAT(float, SC_GV)
#define vloadG SC_CAT(vload, SC_GV)
#define vstoreG SC_CAT(vstore, SC_GV)

inline floatG sc_load_inputs(__global const float* p, const int valid) {
  if (valid >= SC_GV) return vloadG(0, p);
  float t[SC_GV];
  for (int l = 0; l < SC_GV; ++l) t[l] = l < valid ? p[l] : 0.0f;
  return vloadG(0, t);
}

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
  const int valid = (SC_CIN % SC_GV == 0 || gi < SC_NGI - 1) ? SC_GV : SC_CIN - ci0;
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
              for (int kj = 0; kj < 3; ++kj) xv[kj] = sc_load_inputs(xt[kj] + cell * SC_CIN, valid);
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
