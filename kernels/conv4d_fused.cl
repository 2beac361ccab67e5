// Fused forward of one separable 4D convolution: the photometric convolution (3x3 'same' over the
// map axes v, u; FU_CIN -> FU_F) followed by the spatial convolution (3x3 'valid' over the spatial
// axes; FU_F -> FU_COUT; optional ReLU), without writing the intermediate z to memory: it lives in
// a private (stack, L1-resident) ring of three spatial rows. For the network's first pair
// (FU_CIN = 1) the host runs conv4d_first_forward instead (the pair as one 4D convolution with
// combined weights: fewer FLOPs); that pair's backward (below) needs only x, not z.
// Host side: src/nn/conv4d_fused.cpp; section in docs/kernels.md.
//
// Layouts (docs/kernels.md):
//   x   [N][FU_BH][FU_BW][W][W][FU_CIN]
//   y   [N][FU_BH-2][FU_BW-2][W][W][FU_COUT]
//   wo  [3][3][FU_CIN][FU_FP]     packed photometric weights (photometric_pack_forward layout)
//   ws  [3][3][FU_F][FU_COUTP]    packed spatial weights (spatial_pack_forward layout)
//
// Launch: global (FU_UBLOCKS, N * W, FU_JBLOCKS), any local size (the host uses (FU_UBLOCKS, 4, 1)).
// Work-item = FU_R consecutive cells u0.. of map row v of sample n, output columns
// j0 .. j0 + FU_J - 1, all output rows: it walks the spatial rows s = 0 .. BH-1, computes z at
// columns j0 .. j0 + FU_J + 1 of row s into ring slot s % 3 and, once three rows are in, one row of
// outputs. z is computed (FU_J + 2) / FU_J times per column block (once when FU_J >= BW - 2).
//
// Macros (each with a default): FU_W, FU_BH, FU_BW, FU_CIN, FU_F, FU_COUT, FU_VEC (4, 8, 16),
// FU_R (cells per work-item), FU_J (output columns per work-item), FU_RELU.

#ifndef FU_W
#define FU_W 8
#endif
#ifndef FU_BH
#define FU_BH 5
#endif
#ifndef FU_BW
#define FU_BW 5
#endif
#ifndef FU_CIN
#define FU_CIN 1
#endif
#ifndef FU_F
#define FU_F 16
#endif
#ifndef FU_COUT
#define FU_COUT 16
#endif
#ifndef FU_VEC
#define FU_VEC 16
#endif
#ifndef FU_R
#define FU_R 8
#endif
#ifndef FU_J
#define FU_J 3
#endif
#ifndef FU_RELU
#define FU_RELU 1
#endif

#define floatV CLPS_CAT(float, FU_VEC)
#define vloadV CLPS_CAT(vload, FU_VEC)
#define vstoreV CLPS_CAT(vstore, FU_VEC)

#define FU_OH (FU_BH - 2)
#define FU_OW (FU_BW - 2)
#define FU_FP (CLPS_DIV_UP(FU_F, FU_VEC) * FU_VEC)
#define FU_NFB (FU_FP / FU_VEC)
#define FU_COUTP (CLPS_DIV_UP(FU_COUT, FU_VEC) * FU_VEC)
#define FU_NCB (FU_COUTP / FU_VEC)
#define FU_UBLOCKS CLPS_DIV_UP(FU_W, FU_R)
#define FU_JBLOCKS CLPS_DIV_UP(FU_OW, FU_J)
#define FU_ZCOLS (FU_J + 2)
#define FU_CELLS (FU_W * FU_W)

// acc[r] += x[u0 - 1 + r + k] * wk over the three taps k of one input row, xs[t] holding the
// (clamped) input at cell u0 - 1 + t; the cells that are zero padding are zeroed here: t = 0
// (lo) and t = FU_R + 1 (hi) of a whole block, any past the map's edge of a partial one.
inline void fu_row_taps(floatV acc[FU_R], float xs[FU_R + 2], const floatV w0, const floatV w1, const floatV w2,
                        const int u0, const int lo, const int hi, const int partial) {
#pragma unroll
  for (int t = 0; t < FU_R + 2; ++t) {
    if (!partial) {
      if ((t == 0 && lo) || (t == FU_R + 1 && hi)) xs[t] = 0.0f;
    } else if (u0 - 1 + t < 0 || u0 - 1 + t >= FU_W) {
      xs[t] = 0.0f;
    }
  }
#pragma unroll
  for (int r = 0; r < FU_R; ++r) acc[r] = fma((floatV)(xs[r]), w0, acc[r]);
#pragma unroll
  for (int r = 0; r < FU_R; ++r) acc[r] = fma((floatV)(xs[r + 1]), w1, acc[r]);
#pragma unroll
  for (int r = 0; r < FU_R; ++r) acc[r] = fma((floatV)(xs[r + 2]), w2, acc[r]);
}

// z of FU_R cells at one map row, channel block fb, from one input map `xmap` ([W][W][CIN]).
// Same scheme as photometric_conv.cl (pointers per input cell, clamped, so LLVM's SLP vectoriser
// keeps the loads scalar; halo zeroed in registers).
inline void fu_photometric(floatV acc[FU_R], __global const float* restrict xmap, __global const float* restrict wo,
                           const int v, const int u0, const int fb) {
#pragma unroll
  for (int r = 0; r < FU_R; ++r) acc[r] = (floatV)(0.0f);
  const int lo = u0 == 0, hi = u0 + FU_R >= FU_W;
  const int partial = FU_W % FU_R != 0 && u0 + FU_R > FU_W;
  for (int kv = 0; kv < 3; ++kv) {
    const int vv = v + kv - 1;
    if (vv < 0 || vv >= FU_W) continue;
    __global const float* xrow = xmap + vv * FU_W * FU_CIN;
    __global const float* xp[FU_R + 2];
#pragma unroll
    for (int t = 0; t < FU_R + 2; ++t) xp[t] = xrow + clamp(u0 - 1 + t, 0, FU_W - 1) * FU_CIN;
    __global const float* wk = wo + kv * 3 * FU_CIN * FU_FP + fb * FU_VEC;
    for (int ci = 0; ci < FU_CIN; ++ci) {
      const floatV w0 = vloadV(0, wk + (0 * FU_CIN + ci) * FU_FP);
      const floatV w1 = vloadV(0, wk + (1 * FU_CIN + ci) * FU_FP);
      const floatV w2 = vloadV(0, wk + (2 * FU_CIN + ci) * FU_FP);
      float xs[FU_R + 2];
#pragma unroll
      for (int t = 0; t < FU_R + 2; ++t) {
        xs[t] = xp[t][ci];
      }
      fu_row_taps(acc, xs, w0, w1, w2, u0, lo, hi, partial);
    }
  }
}

CLPS_DEFINE_CHANNEL_IO(fu, FU_VEC, 0)

// Stores the FU_R output cells u0.. of channel block cb at yp (cell u0, block cb): [relu], cells
// past the row's end and channels past FU_COUT skipped.
inline void fu_store_outputs(floatV acc[FU_R], __global float* restrict yp, const int u0, const int cb) {
  const int valid = clps_block_lanes(cb, FU_VEC, FU_COUT);
#pragma unroll
  for (int r = 0; r < FU_R; ++r) {
    if (FU_W % FU_R != 0 && u0 + r >= FU_W) continue;
    floatV out = acc[r];
    if (FU_RELU) out = fmax(out, (floatV)(0.0f));
    fu_store_lanes(out, yp + r * FU_COUT, valid);
  }
}

__kernel void conv4d_fused_forward(__global const float* restrict x, __global const float* restrict wo,
                                   __global const float* restrict ws, __global float* restrict y, const int batch) {
  const int ub = get_global_id(0), row = get_global_id(1), jb = get_global_id(2);
  if (ub >= FU_UBLOCKS || row >= batch * FU_W || jb >= FU_JBLOCKS) return;
  const int v = row % FU_W, n = row / FU_W;
  const int u0 = ub * FU_R, j0 = jb * FU_J;
  const int jn = min(FU_J, FU_OW - j0);  // output columns of this item
  // Ring of three z rows: z[slot][column c = jj - j0][cell r][channel], channels padded to FU_FP.
  float z[3 * FU_ZCOLS * FU_R * FU_FP];
  // Cell offsets into z through min(): LLVM then keeps the broadcast loads scalar.
  int cellOff[FU_R];
#pragma unroll
  for (int r = 0; r < FU_R; ++r) cellOff[r] = min(u0 + r, FU_W - 1) - u0;
  __global const float* xs = x + (size_t)n * FU_BH * FU_BW * FU_W * FU_W * FU_CIN;
  for (int s = 0; s < FU_BH; ++s) {
    float* zrow = z + (s % 3) * FU_ZCOLS * FU_R * FU_FP;
    for (int c = 0; c < jn + 2; ++c) {
      __global const float* xmap = xs + ((size_t)s * FU_BW + j0 + c) * FU_W * FU_W * FU_CIN;
      for (int fb = 0; fb < FU_NFB; ++fb) {
        floatV acc[FU_R];
        fu_photometric(acc, xmap, wo, v, u0, fb);
#pragma unroll
        for (int r = 0; r < FU_R; ++r) vstoreV(acc[r], 0, zrow + (c * FU_R + r) * FU_FP + fb * FU_VEC);
      }
    }
    if (s < 2) continue;
    const int i = s - 2;  // output row
    for (int cb = 0; cb < FU_NCB; ++cb) {
      __global const float* wcb = ws + cb * FU_VEC;
      for (int jo = 0; jo < jn; ++jo) {
        floatV acc[FU_R];
#pragma unroll
        for (int r = 0; r < FU_R; ++r) acc[r] = (floatV)(0.0f);
        for (int ki = 0; ki < 3; ++ki) {
          const float* zk = z + ((i + ki) % 3) * FU_ZCOLS * FU_R * FU_FP;
          for (int kj = 0; kj < 3; ++kj) {
            const float* zc = zk + (jo + kj) * FU_R * FU_FP;
            const float* zp[FU_R];
#pragma unroll
            for (int r = 0; r < FU_R; ++r) zp[r] = zc + cellOff[r] * FU_FP;
            __global const float* wk = wcb + (ki * 3 + kj) * FU_F * FU_COUTP;
            for (int ci = 0; ci < FU_F; ++ci) {
              const floatV wv = vloadV(0, wk + ci * FU_COUTP);
#pragma unroll
              for (int r = 0; r < FU_R; ++r) acc[r] = fma((floatV)(zp[r][ci]), wv, acc[r]);
            }
          }
        }
        __global float* yp =
            y + (((((size_t)n * FU_OH + i) * FU_OW + j0 + jo) * FU_W + v) * FU_W + u0) * FU_COUT + cb * FU_VEC;
        fu_store_outputs(acc, yp, u0, cb);
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The network's first separable 4D convolution (FU_CIN = 1: the observation maps) forward as one
// non-separable 4D convolution with the combined weights
//   wc[kp][kq][tv][tu][co] = sum_f ws[kp][kq][f][co] * wo[tv][tu][0][f]
//   y[n][i][j][v][u][co]   = [relu](sum_{kp,kq,tv,tu} wc[kp][kq][tv][tu][co] * x[n][i+kp][j+kq][v+tv-1][u+tu-1])
// (no ReLU between the two convolutions, so the pair is linear up to its output). 81 multiply-adds
// per output cell and channel, where the two convolutions need 9 f (spatial) + 25 (photometric,
// 5 x 5 positions of z for 3 x 3 outputs, cout = f): 169 at f = 16, b = 5.
//   x  [N][FU_BH][FU_BW][W][W]           (one channel)
//   wc [81][FU_COUTP]                    conv4d_first_combine_weights; entry (kp * 3 + kq) * 9 + tv * 3 + tu
//   y  [N][FU_OH][FU_OW][W][W][FU_COUT]
// Launch: global (FU_UBLOCKS, N * FU_OH * FU_OW * W, FU_NCB), local (FU_UBLOCKS, rows, 1). Work-item =
// FU_R consecutive cells u0.. of map row v at output position (n, i, j), one channel block: FU_R
// vector accumulators; per (kp, kq, tv) three weight vectors and FU_R + 2 input values (clamped,
// halo zeroed), each value broadcast into three FMAs. The position's 9 input maps (83 kB at
// w = 48) stay in L2 for the rows of a work-group and the neighbouring positions.

// wc from the weights as the model stores them: wo [3][3][1][FU_F], ws [3][3][FU_F][FU_COUT];
// global 81 * FU_COUTP.
__kernel void conv4d_first_combine_weights(__global const float* restrict wo, __global const float* restrict ws,
                                           __global float* restrict wc) {
  const int i = get_global_id(0);
  if (i >= 81 * FU_COUTP) return;
  const int co = i % FU_COUTP, k = i / FU_COUTP, t = k % 9, pq = k / 9;
  float s = 0.0f;
  if (co < FU_COUT)
    for (int f = 0; f < FU_F; ++f) s = fma(ws[(pq * FU_F + f) * FU_COUT + co], wo[t * FU_F + f], s);
  wc[i] = s;
}

__kernel void conv4d_first_forward(__global const float* restrict x, __global const float* restrict wc,
                                   __global float* restrict y, const int batch) {
  const int ub = get_global_id(0), row = get_global_id(1), cb = get_global_id(2);
  if (ub >= FU_UBLOCKS || row >= batch * FU_OH * FU_OW * FU_W || cb >= FU_NCB) return;
  const int v = row % FU_W, pos = row / FU_W;
  const int j = pos % FU_OW, i = (pos / FU_OW) % FU_OH, n = pos / (FU_OW * FU_OH);
  const int u0 = ub * FU_R;
  const int lo = u0 == 0, hi = u0 + FU_R >= FU_W;
  const int partial = FU_W % FU_R != 0 && u0 + FU_R > FU_W;
  // Cell offsets through clamp(): LLVM then keeps the loads scalar (broadcasts), see fu_photometric.
  int off[FU_R + 2];
#pragma unroll
  for (int t = 0; t < FU_R + 2; ++t) off[t] = clamp(u0 - 1 + t, 0, FU_W - 1);
  floatV acc[FU_R];
#pragma unroll
  for (int r = 0; r < FU_R; ++r) acc[r] = (floatV)(0.0f);
  __global const float* wcb = wc + cb * FU_VEC;
  for (int pq = 0; pq < 9; ++pq) {
    __global const float* xmap = x + (((size_t)n * FU_BH + i + pq / 3) * FU_BW + j + pq % 3) * FU_CELLS;
    for (int tv = 0; tv < 3; ++tv) {
      const int vv = v + tv - 1;
      if (vv < 0 || vv >= FU_W) continue;
      __global const float* xrow = xmap + vv * FU_W;
      __global const float* wk = wcb + (pq * 9 + tv * 3) * FU_COUTP;
      const floatV w0 = vloadV(0, wk), w1 = vloadV(0, wk + FU_COUTP), w2 = vloadV(0, wk + 2 * FU_COUTP);
      float xs[FU_R + 2];
#pragma unroll
      for (int t = 0; t < FU_R + 2; ++t) {
        xs[t] = xrow[off[t]];
      }
      fu_row_taps(acc, xs, w0, w1, w2, u0, lo, hi, partial);
    }
  }
  __global float* yp = y + ((size_t)row * FU_W + u0) * FU_COUT + cb * FU_VEC;
  fu_store_outputs(acc, yp, u0, cb);
}

// The sum over the work-items' slices (no float atomics): slice k holds rows x cols values at row
// stride colsPadded; out[row * cols + col] = sum_k slice_k[row][col]. Compensated (Kahan)
// summation: there are tens of thousands of slices at training batches.
// conv4d_first_grad_correlations: rows 81 (correlations), cols FU_COUT, N * FU_OH * FU_OW slices.
__kernel void conv4d_reduce_slices(__global const float* restrict partial, __global float* restrict out,
                                   const int slices, const int rows, const int cols, const int colsPadded) {
  const int i = get_global_id(0);
  if (i >= rows * cols) return;
  __global const float* p = partial + (i / cols) * colsPadded + i % cols;
  const size_t stride = (size_t)rows * colsPadded;
  float s = 0.0f, c = 0.0f;
  for (int k = 0; k < slices; ++k) {
    const float y = p[(size_t)k * stride] - c, t = s + y;
    c = (t - s) - y;
    s = t;
  }
  out[i] = s;
}

// ---------------------------------------------------------------------------------------------
// The backward pass of the network's first separable 4D convolution (photometric 1 -> FU_F, then
// spatial FU_F -> FU_COUT), both weight gradients from the network input x and dy. The input
// needs no gradient, and there is one input channel and no ReLU between the two convolutions, so
// both gradients are contractions of the same 81 x FU_COUT correlations of x with dy,
//   G[kp][kq][tv][tu][co] = sum_{n,i,j,v,u} x[n][i+kp][j+kq][v+tv-1][u+tu-1] * dy[n][i][j][v][u][co]
// (x zero outside its map), with the other convolution's weights:
//   dws[kp][kq][f][co]  = sum_{n,i,j,v,u} z[n][i+kp][j+kq][v][u][f] * dy[n][i][j][v][u][co]
//                       = sum_{tv,tu} wo[tv][tu][0][f] * G[kp][kq][tv][tu][co]
//   dwo[tv][tu][0][f]   = sum_{n,s,t,v,u} x[n][s][t][v+tv-1][u+tu-1] * dz[n][s][t][v][u][f]
//                       = sum_{kp,kq,co} ws[kp][kq][f][co] * G[kp][kq][tv][tu][co]
// (z = photometric(x), dz = the spatial backwardData of dy). Per output cell and channel G costs
// 81 multiply-adds; the passes it replaces cost 9 f (the spatial weight gradient from z) + 9 f
// (dz) + 25 (dz into the photometric weight gradient, b = 5, cout = f): 313 at f = 16. Neither z
// nor dz is needed, so training runs the pair's forward fused as inference does.
//   x       [N][FU_BH][FU_BW][W][W]            (one channel)
//   dy      [N][FU_OH][FU_OW][W][W][FU_COUT]   gradient w.r.t. the spatial pre-ReLU output
//   partial [N * FU_OH * FU_OW][81][FU_COUTP]  one slice per output position (n, i, j); entry
//                                              (kp * 3 + kq) * 9 + tv * 3 + tu
// Launch: global N * FU_OH * FU_OW * 27, local 27. A work-group is one output position, a
// work-item one (kp, kq, tv) of it with the three tu in registers; PoCL runs a group's work-items
// one after the other on one core, so the position's dy maps (W x W x FU_COUT floats, 147 kB at
// w = 48) come from memory once and from L2 for the other 26. Per cell: one dy vector, one new x
// value (a sliding window of three along u), three vector FMAs.

// dy's channel block cb at one cell (zero-padded past FU_COUT).
inline floatV fu_load_cout(__global const float* restrict p, const int cb) {
  if (FU_COUT % FU_VEC == 0 || cb < FU_NCB - 1) return vloadV(0, p + cb * FU_VEC);
  float t[FU_VEC];
#pragma unroll
  for (int l = 0; l < FU_VEC; ++l) t[l] = cb * FU_VEC + l < FU_COUT ? p[min(cb * FU_VEC + l, FU_COUT - 1)] : 0.0f;
  return vloadV(0, t);
}

__kernel void conv4d_first_grad_correlations(__global const float* restrict x, __global const float* restrict dy,
                                             __global float* restrict partial, const int batch) {
  const int item = get_global_id(0);
  const int pos = item / 27, c = item % 27;
  if (pos >= batch * FU_OH * FU_OW) return;
  const int tv = c % 3, kq = (c / 3) % 3, kp = c / 9;
  const int j = pos % FU_OW, i = (pos / FU_OW) % FU_OH, n = pos / (FU_OW * FU_OH);
  __global const float* xmap = x + (((size_t)n * FU_BH + i + kp) * FU_BW + j + kq) * FU_CELLS;
  __global const float* dymap = dy + (size_t)pos * FU_CELLS * FU_COUT;
  __global float* part = partial + ((size_t)pos * 81 + (kp * 3 + kq) * 9 + tv * 3) * FU_COUTP;
  // Map rows v whose input row v + tv - 1 lies in the map.
  const int v0 = max(0, 1 - tv), v1 = min(FU_W, FU_W + 1 - tv);
  for (int cb = 0; cb < FU_NCB; ++cb) {
    floatV a0 = (floatV)(0.0f), a1 = (floatV)(0.0f), a2 = (floatV)(0.0f);  // tu = 0, 1, 2
    for (int v = v0; v < v1; ++v) {
      __global const float* xr = xmap + (v + tv - 1) * FU_W;
      __global const float* dyr = dymap + (size_t)v * FU_W * FU_COUT;
      float xl = 0.0f, xc = xr[0];  // x at u - 1 and u
      for (int u = 0; u < FU_W - 1; ++u) {
        const float xn = xr[u + 1];
        const floatV d = fu_load_cout(dyr + u * FU_COUT, cb);
        a0 = fma((floatV)(xl), d, a0);
        a1 = fma((floatV)(xc), d, a1);
        a2 = fma((floatV)(xn), d, a2);
        xl = xc;
        xc = xn;
      }
      const floatV d = fu_load_cout(dyr + (FU_W - 1) * FU_COUT, cb);  // the last cell: x at u + 1 is 0
      a0 = fma((floatV)(xl), d, a0);
      a1 = fma((floatV)(xc), d, a1);
    }
    vstoreV(a0, 0, part + cb * FU_VEC);
    vstoreV(a1, 0, part + FU_COUTP + cb * FU_VEC);
    vstoreV(a2, 0, part + 2 * FU_COUTP + cb * FU_VEC);
  }
}

// The two weight gradients from the reduced correlations G [81][FU_COUT] (conv4d_reduce_slices),
// both weights as the model stores them: wo [3][3][1][FU_F], ws [3][3][FU_F][FU_COUT].
// dws[k][f][co] = sum_t wo[t][0][f] * G[k * 9 + t][co]; global 9 * FU_F * FU_COUT.
__kernel void conv4d_first_spatial_grad_contract(__global const float* restrict g, __global const float* restrict wo,
                                                 __global float* restrict dws) {
  const int i = get_global_id(0);
  if (i >= 9 * FU_F * FU_COUT) return;
  const int co = i % FU_COUT, f = (i / FU_COUT) % FU_F, k = i / (FU_COUT * FU_F);
  float s = 0.0f;
  for (int t = 0; t < 9; ++t) s = fma(wo[t * FU_F + f], g[(k * 9 + t) * FU_COUT + co], s);
  dws[i] = s;
}

// dwo[t][0][f] = sum_{k,co} ws[k][f][co] * G[k * 9 + t][co]; global 9 * FU_F.
__kernel void conv4d_first_photometric_grad_contract(__global const float* restrict g,
                                                     __global const float* restrict ws,
                                                     __global float* restrict dwo) {
  const int i = get_global_id(0);
  if (i >= 9 * FU_F) return;
  const int f = i % FU_F, t = i / FU_F;
  float s = 0.0f;
  for (int k = 0; k < 9; ++k)
    for (int co = 0; co < FU_COUT; ++co) s = fma(ws[(k * FU_F + f) * FU_COUT + co], g[(k * 9 + t) * FU_COUT + co], s);
  dwo[i] = s;
}

// ---------------------------------------------------------------------------------------------
// The pair on a 3x3 neighbourhood (one output position: the network's last pair in training and
// in inference on patches) as one 4D convolution, CombinedConv4d: the photometric convolution of
// photometric_conv.cl over the 9 positions' maps read as 9 x FU_CIN stacked channels
// (PC_XPLANES = 9), with the combined weights
//   wc[t][p][ci][co] = sum_f wo[t][ci][f] ws[p][f][co]      (t: map tap, p = kp * 3 + kq)
// (81 FU_CIN FU_COUT multiply-adds per output cell where the two convolutions need
// 81 FU_CIN FU_F + 9 FU_F FU_COUT), and its weight gradient dwc contracted back to the two:
//   dwo[t][ci][f] = sum_{p,co} dwc[t][p][ci][co] ws[p][f][co]
//   dws[p][f][co] = sum_{t,ci} dwc[t][p][ci][co] wo[t][ci][f]
// Weights as the model stores them: wo [3][3][FU_CIN][FU_F], ws [3][3][FU_F][FU_COUT].

// wc [3][3][9 * FU_CIN][FU_COUT] (the photometric weight layout); global 81 * FU_CIN * FU_COUT.
__kernel void conv4d_combine_weights(__global const float* restrict wo, __global const float* restrict ws,
                                     __global float* restrict wc) {
  const int i = get_global_id(0);
  if (i >= 81 * FU_CIN * FU_COUT) return;
  const int co = i % FU_COUT, ci = (i / FU_COUT) % FU_CIN, p = (i / (FU_COUT * FU_CIN)) % 9,
            t = i / (FU_COUT * FU_CIN * 9);
  float s = 0.0f;
  for (int f = 0; f < FU_F; ++f) s = fma(wo[(t * FU_CIN + ci) * FU_F + f], ws[(p * FU_F + f) * FU_COUT + co], s);
  wc[i] = s;
}

// dwo from dwc [3][3][9 * FU_CIN][FU_COUT]; global 9 * FU_CIN * FU_F.
__kernel void conv4d_combined_photometric_grad_contract(__global const float* restrict dwc,
                                                        __global const float* restrict ws,
                                                        __global float* restrict dwo) {
  const int i = get_global_id(0);
  if (i >= 9 * FU_CIN * FU_F) return;
  const int f = i % FU_F, ci = (i / FU_F) % FU_CIN, t = i / (FU_F * FU_CIN);
  float s = 0.0f;
  for (int p = 0; p < 9; ++p) {
    __global const float* g = dwc + ((t * 9 + p) * FU_CIN + ci) * FU_COUT;
    __global const float* wsp = ws + (p * FU_F + f) * FU_COUT;
    for (int co = 0; co < FU_COUT; ++co) s = fma(g[co], wsp[co], s);
  }
  dwo[i] = s;
}

// dws from dwc; global 9 * FU_F * FU_COUT.
__kernel void conv4d_combined_spatial_grad_contract(__global const float* restrict dwc,
                                                    __global const float* restrict wo,
                                                    __global float* restrict dws) {
  const int i = get_global_id(0);
  if (i >= 9 * FU_F * FU_COUT) return;
  const int co = i % FU_COUT, f = (i / FU_COUT) % FU_F, p = i / (FU_COUT * FU_F);
  float s = 0.0f;
  for (int t = 0; t < 9; ++t)
    for (int ci = 0; ci < FU_CIN; ++ci)
      s = fma(dwc[((t * 9 + p) * FU_CIN + ci) * FU_COUT + co], wo[(t * FU_CIN + ci) * FU_F + f], s);
  dws[i] = s;
}
