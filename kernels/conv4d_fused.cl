// Fused forward of one separable 4D convolution: the photometric convolution (3x3 'same' over the
// map axes v, u; FU_CIN -> FU_F) followed by the spatial convolution (3x3 'valid' over the spatial
// axes; FU_F -> FU_COUT; optional ReLU), without writing the intermediate z to memory: it lives in
// a private (stack, L1-resident) ring of three spatial rows. Forward only (training keeps z for
// the backward passes and runs the two ops of photometric_conv.cl and spatial_conv.cl).
// Host side: src/nn/spatial_conv_fused.cpp; section in docs/kernels.md.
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

#define FU_CAT_(a, b) a##b
#define FU_CAT(a, b) FU_CAT_(a, b)
#define floatV FU_CAT(float, FU_VEC)
#define vloadV FU_CAT(vload, FU_VEC)
#define vstoreV FU_CAT(vstore, FU_VEC)

#define FU_OH (FU_BH - 2)
#define FU_OW (FU_BW - 2)
#define FU_FP (CLPS_DIV_UP(FU_F, FU_VEC) * FU_VEC)
#define FU_NFB (FU_FP / FU_VEC)
#define FU_COUTP (CLPS_DIV_UP(FU_COUT, FU_VEC) * FU_VEC)
#define FU_NCB (FU_COUTP / FU_VEC)
#define FU_UBLOCKS CLPS_DIV_UP(FU_W, FU_R)
#define FU_JBLOCKS CLPS_DIV_UP(FU_OW, FU_J)
#define FU_ZCOLS (FU_J + 2)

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
        const int valid = (FU_COUT % FU_VEC == 0 || cb < FU_NCB - 1) ? FU_VEC : FU_COUT - (FU_NCB - 1) * FU_VEC;
#pragma unroll
        for (int r = 0; r < FU_R; ++r) {
          if (FU_W % FU_R != 0 && u0 + r >= FU_W) continue;
          floatV out = acc[r];
          if (FU_RELU) out = fmax(out, (floatV)(0.0f));
          if (valid >= FU_VEC) {
            vstoreV(out, 0, yp + r * FU_COUT);
          } else {
            float t[FU_VEC];
            vstoreV(out, 0, t);
            for (int l = 0; l < valid; ++l) yp[r * FU_COUT + l] = t[l];
          }
        }
      }
    }
  }
}
