// Transposed 2D convolution of the U-Net's decoder: 3x3, stride 2, Keras Conv2DTranspose
// padding='same', output exactly 2H x 2W; no bias. Forward and backwardData here; the weight
// gradient uses conv2d_weight_grad and conv2d_reduce_splits of kernels/conv2d.cl (index map
// documented there), the backwardData weight transform conv2d_weight_transform (flip = 0).
// Host side: src/nn/transposed_conv2d.cpp. Docs: docs/kernels.md, "transposed_conv2d".
//
// Layouts: in [N][H][W][Cin], out [N][2H][2W][Cout], w [3][3][Cin][Cout] (our layout; note that
// Keras stores Conv2DTranspose kernels as [3][3][Cout][Cin]).
//
// Exact index map (scatter form; no flip of the kernel):
//   out[n][2i+ky][2j+kx][co] += in[n][i][j][ci] * w[ky][kx][ci][co],  ky, kx in {0, 1, 2},
//   keeping only 2i+ky < 2H and 2j+kx < 2W (the contributions of ky = 2 at i = H-1 and of
//   kx = 2 at j = W-1 fall off the bottom/right edge). Keras/TensorFlow define 'same' conv2d_transpose
//   as the input gradient of conv2d(stride 2, 'same') on a 2H input, whose padding is
//   pad_total = (H-1)*2 + 3 - 2H = 1, pad_top = pad_total / 2 = 0, pad_bottom = 1: hence
//   "out = 2i + ky" with nothing cropped at the top/left and one row/column cropped at the bottom/right.
// Gather form (what the forward kernel computes), a = input row, b = input column:
//   out[2a  ][2b  ] = in[a][b] w00 + in[a][b-1] w02 + in[a-1][b] w20 + in[a-1][b-1] w22
//   out[2a  ][2b+1] = in[a][b] w01 + in[a-1][b] w21
//   out[2a+1][2b  ] = in[a][b] w10 + in[a][b-1] w12
//   out[2a+1][2b+1] = in[a][b] w11                   (in[-1][.] and in[.][-1] read zero)
// PyTorch: ConvTranspose2d(k=3, s=2, padding=1, output_padding=1) computes
//   out[2i+ky-1][2j+kx-1] += in[i][j] * wt[ci][co][ky][kx], i.e. the full (2H+1)-sized result
//   cropped by one at the TOP/LEFT, whereas Keras crops at the BOTTOM/RIGHT: the two are NOT equal
//   (PyTorch's output is Keras' shifted by one pixel, and uses different taps at the edges).
//   The exact PyTorch equivalent of this op is ConvTranspose2d(k=3, s=2, padding=0,
//   output_padding=0) followed by out[:, :, :2H, :2W], with wt[ci][co][ky][kx] = w[ky][kx][ci][co]
//   (a permutation of axes, no flip). The tests check this op is the adjoint of a stride-2 'same'
//   conv2d with TensorFlow's padding (tests/nn/test_transposed_conv2d.cpp).
//
// backwardData: dIn[n][i][j][ci] = sum_{ky,kx,co} dOut[n][2i+ky][2j+kx][co] * w[ky][kx][ci][co]
// (inside dOut only): a stride-2 convolution, run on wT[ky][kx][co][ci] = w[ky][kx][ci][co].
//
// Macros (defaults below; the host sets them per shape, src/nn/transposed_conv2d.cpp):
//   TCONV_VEC         4, 8 or 16: output channels per vector (Cout forward, Cin backwardData)
//   TCONV_CO_PARTIAL  0, or the number of valid lanes when that channel count < TCONV_VEC
//   TCONV_PX          input columns per work-item (host: PX <= W forward, 2*PX <= W backwardData
//                     when W >= 2, pixels then two apart)
//   TCONV_NB          images per work-item
//   TCONV_IN_C        0, or the channel count of the tensor a kernel reads (Cin forward, Cout
//                     backwardData) as a compile-time constant: its pixel stride then folds into
//                     the load addresses
//   TCONV_RELU        1: the forward output is max(acc, 0)
//   TCONV_BV          channel vectors per work-item of tconv2d_backward_data (1 or 2; 2 only
//                     without TCONV_CO_PARTIAL)
#ifndef TCONV_VEC
#define TCONV_VEC 16
#endif
#ifndef TCONV_CO_PARTIAL
#define TCONV_CO_PARTIAL 0
#endif
#ifndef TCONV_PX
#define TCONV_PX 3
#endif
#ifndef TCONV_IN_C
#define TCONV_IN_C 0
#endif
#ifndef TCONV_NB
#define TCONV_NB 1
#endif
#ifndef TCONV_RELU
#define TCONV_RELU 0
#endif
#ifndef TCONV_BV
#define TCONV_BV 1
#endif

#define vec_t CLPS_CAT(float, TCONV_VEC)
#define VLOAD CLPS_CAT(vload, TCONV_VEC)
#define VSTORE CLPS_CAT(vstore, TCONV_VEC)

// TCONV_VEC consecutive channels, lanes past TCONV_CO_PARTIAL masked (common.clh).
CLPS_DEFINE_CHANNEL_IO(tconv, TCONV_VEC, TCONV_CO_PARTIAL)

// One pass of the forward over Cin for kernel row KY, reading input row a + ROW_SHIFT of each image
// into the accumulators of one output row: ev[m][p] (output column 2(b0+p)) gets tap (KY,0) of
// input column b0+p and tap (KY,2) of column b0+p-1, od[m][p] (column 2(b0+p)+1) tap (KY,1) of
// column b0+p. Each input value is broadcast once and feeds its three FMAs at once (the tap (KY,2)
// one into the next pixel), so only one broadcast is live beside the accumulators and the three
// weight vectors. HAS_LEFT (a literal, so each expansion compiles its own loop) says whether
// column b0-1 exists; at the left edge its taps read zero and are skipped.
#define TCONV_ROW_PASS(ROW_SHIFT, KY, HAS_LEFT)                                                    \
  {                                                                                                \
    __global const float* src[TCONV_NB];                                                           \
    _Pragma("unroll") for (int m = 0; m < TCONV_NB; ++m) src[m] =                                  \
        in + ((size_t)(row[m] + (ROW_SHIFT)) * W + b0) * Cin;                                      \
    __global const float* w = wgt + (size_t)(3 * (KY)) * tapStride + co0;                          \
    for (int ci = 0; ci < Cin; ++ci) {                                                             \
      const size_t wi = (size_t)ci * Cout;                                                         \
      const vec_t wCur = tconv_load_channels(w + wi);                 /* tap (KY,0) */             \
      const vec_t wOdd = tconv_load_channels(w + tapStride + wi);     /* tap (KY,1) */             \
      const vec_t wLeft = tconv_load_channels(w + 2 * tapStride + wi); /* tap (KY,2) */            \
      _Pragma("unroll") for (int m = 0; m < TCONV_NB; ++m) {                                       \
        __global const float* s = src[m] + ci;                                                     \
        if (HAS_LEFT) ev[m][0] = fma((vec_t)(s[-Cin]), wLeft, ev[m][0]);                           \
        _Pragma("unroll") for (int p = 0; p < TCONV_PX; ++p) {                                     \
          const vec_t x = (vec_t)(s[p * Cin]);                                                     \
          ev[m][p] = fma(x, wCur, ev[m][p]);                                                       \
          od[m][p] = fma(x, wOdd, od[m][p]);                                                       \
          if (p + 1 < TCONV_PX) ev[m][p + 1] = fma(x, wLeft, ev[m][p + 1]);                        \
        }                                                                                          \
      }                                                                                            \
    }                                                                                              \
  }

// Forward. Launch: 1-D, global >= coTiles * bTiles * nBlocks * H (guarded); order: channel tile
// fastest, then column tile, then input row (nBlock * H + a). Each work-item: input row a, input
// columns b0..b0+PX-1 (tiles shifted back to end at W; such a tile stores only the columns from
// bTile * PX) of TCONV_NB images (images past the batch are computed again, not stored), one
// TCONV_VEC channel tile: the 2 x 2*PX output pixels rows 2a, 2a+1, columns 2b0 .. 2b0+2PX-1 of
// each image. The two output rows are computed one after the other in the same 2*PX*NB vector
// accumulators (4*PX*NB for both at once spilled AVX2's 16 registers on every FMA): row 2a from
// kernel rows 0 (input row a) and 2 (row a-1, none for a = 0), then row 2a+1 from kernel row 1.
// Every weight vector loaded feeds PX*NB pixels.
__kernel void tconv2d_forward(__global const float* restrict in, __global const float* restrict wgt,
                              __global float* restrict out, const int N, const int H, const int W, const int CinArg,
                              const int Cout) {
#if TCONV_IN_C
  const int Cin = TCONV_IN_C;  // the host passes the same value as CinArg
#else
  const int Cin = CinArg;
#endif
  const int coTiles = CLPS_DIV_UP(Cout, TCONV_VEC);
  const int bTiles = CLPS_DIV_UP(W, TCONV_PX);
  const int nBlocks = CLPS_DIV_UP(N, TCONV_NB);
  const int gid = (int)get_global_id(0);
  if (gid >= coTiles * bTiles * nBlocks * H) return;
  const int coTile = gid % coTiles;
  const int bTile = (gid / coTiles) % bTiles;
  const int rowBlock = gid / (coTiles * bTiles);  // nBlock * H + a
  const int a = rowBlock % H, nBlock = rowBlock / H;
  const int co0 = tconv_tile_start(coTile, TCONV_VEC, Cout);
  const int b0 = min(bTile * TCONV_PX, W - TCONV_PX);
  const int coFirst = clps_owned_from(co0, coTile * TCONV_VEC), bOwned = bTile * TCONV_PX;
  const bool hasLeft = b0 > 0;
  const size_t tapStride = (size_t)Cin * Cout;  // distance between w[ky][kx] and the next tap
  const int Wo = 2 * W;
  int row[TCONV_NB];                            // n * H + a of each image
#pragma unroll
  for (int m = 0; m < TCONV_NB; ++m) row[m] = min(nBlock * TCONV_NB + m, N - 1) * H + a;

  vec_t ev[TCONV_NB][TCONV_PX], od[TCONV_NB][TCONV_PX];  // output row's even / odd columns
  for (int outParity = 0; outParity < 2; ++outParity) {
#pragma unroll
    for (int m = 0; m < TCONV_NB; ++m)
#pragma unroll
      for (int p = 0; p < TCONV_PX; ++p) ev[m][p] = od[m][p] = (vec_t)(0.0f);
    if (outParity == 0) {  // output row 2a: kernel row 0 on input row a, kernel row 2 on row a-1
      if (hasLeft) {
        TCONV_ROW_PASS(0, 0, 1)
        if (a > 0) TCONV_ROW_PASS(-1, 2, 1)
      } else {
        TCONV_ROW_PASS(0, 0, 0)
        if (a > 0) TCONV_ROW_PASS(-1, 2, 0)
      }
    } else {  // output row 2a+1: kernel row 1 on input row a
      if (hasLeft) {
        TCONV_ROW_PASS(0, 1, 1)
      } else {
        TCONV_ROW_PASS(0, 1, 0)
      }
    }
#pragma unroll
    for (int m = 0; m < TCONV_NB; ++m) {
      // continue, not break: a loop with an early exit cannot be unrolled (clang warns)
      if (nBlock * TCONV_NB + m >= N) continue;
      __global float* dst = out + ((size_t)(2 * row[m] + outParity) * Wo + 2 * b0) * Cout + co0;
#pragma unroll
      for (int p = 0; p < TCONV_PX; ++p) {
        if (b0 + p < bOwned) continue;
        vec_t v0 = ev[m][p], v1 = od[m][p];
#if TCONV_RELU
        v0 = fmax(v0, (vec_t)(0.0f));
        v1 = fmax(v1, (vec_t)(0.0f));
#endif
        tconv_store_channels_from(v0, dst + (size_t)(2 * p) * Cout, coFirst);
        tconv_store_channels_from(v1, dst + (size_t)(2 * p + 1) * Cout, coFirst);
      }
    }
  }
}

// backwardData: a stride-2 convolution of dOut [N][2H][2W][Cout] with wT [3][3][Cout][Cin] giving
// dIn [N][H][W][Cin] (here the vector runs over Cin, so TCONV_VEC/TCONV_CO_PARTIAL refer to Cin).
// Launch: 1-D, global >= ciTiles * 2 * jTiles * H * nBlocks (guarded); order: channel tile
// fastest, then phase, column tile, row i, image block. Each work-item: TCONV_NB images x
// TCONV_PX pixels j = j0 + 2m of row i (j0 = tile start + phase) x TCONV_BV channel vectors (a
// channel tile). Pixels two apart read disjoint dOut columns 2j .. 2j+2, so every dOut value
// loaded (broadcast) feeds TCONV_BV FMAs. dOut row 2i+2 is skipped past the bottom; column 2j+2 of the last pixel of the
// image (j = W-1) lies past the right edge (weight scaled by 0 there).
__kernel void tconv2d_backward_data(__global const float* restrict dOut, __global const float* restrict wT,
                                    __global float* restrict dIn, const int N, const int H, const int W,
                                    const int Cin, const int CoutArg) {
#if TCONV_IN_C
  const int Cout = TCONV_IN_C;  // the host passes the same value as CoutArg
#else
  const int Cout = CoutArg;
#endif
  const int ciTiles = CLPS_DIV_UP(Cin, TCONV_BV * TCONV_VEC);
  const int step = W >= 2 ? 2 : 1;
  const int span = step * TCONV_PX;
  const int jTiles = CLPS_DIV_UP(W, span);
  const int nBlocks = CLPS_DIV_UP(N, TCONV_NB);
  const int gid = (int)get_global_id(0);
  if (gid >= ciTiles * 2 * jTiles * H * nBlocks) return;
  const int ciTile = gid % ciTiles;
  int rest = gid / ciTiles;
  const int phase = rest % 2;
  rest /= 2;
  if (phase >= step) return;
  const int jTile = rest % jTiles;
  rest /= jTiles;
  const int i = rest % H;
  const int nBlock = rest / H;
  const int ci0 = tconv_tile_start(ciTile, TCONV_BV * TCONV_VEC, Cin);
  const int j0 = min(jTile * span, W - span) + phase;
  // A shifted-back last tile stores channels from ciTile * TCONV_BV * TCONV_VEC, pixels from jTile * span.
  const int ciOwned = ciTile * TCONV_BV * TCONV_VEC, jOwned = jTile * span;
  const int jLast = j0 + step * (TCONV_PX - 1);
  const bool hasRight = jLast < W - 1;
  const int Ho = 2 * H, Wo = 2 * W;
  int image[TCONV_NB];
#pragma unroll
  for (int b = 0; b < TCONV_NB; ++b) image[b] = min(nBlock * TCONV_NB + b, N - 1);
  const size_t pixStride = (size_t)2 * step * Cout;  // dOut distance between the item's pixels

  vec_t acc[TCONV_NB][TCONV_PX][TCONV_BV];
#pragma unroll
  for (int b = 0; b < TCONV_NB; ++b)
#pragma unroll
    for (int m = 0; m < TCONV_PX; ++m)
#pragma unroll
      for (int v = 0; v < TCONV_BV; ++v) acc[b][m][v] = (vec_t)(0.0f);

  // The last pixel's kx = 2 tap (dOut column 2j+2) lies past the right edge for j = W-1: there it
  // reads column 2j with a zeroed weight (no branch in the channel loop).
  const int rightOffset = (TCONV_PX - 1) * pixStride + (hasRight ? 2 * Cout : 0);
  const float rightScale = hasRight ? 1.0f : 0.0f;
  for (int ky = 0; ky < 3; ++ky) {
    const int oy = 2 * i + ky;
    if (oy >= Ho) continue;
    __global const float* src[TCONV_NB];  // dOut[image][oy][2*j0]
#pragma unroll
    for (int b = 0; b < TCONV_NB; ++b) src[b] = dOut + ((size_t)(image[b] * Ho + oy) * Wo + 2 * j0) * Cout;
    __global const float* wrow = wT + (size_t)ky * 3 * Cout * Cin + ci0;
    for (int co = 0; co < Cout; ++co) {
      vec_t w0[TCONV_BV], w1[TCONV_BV], w2[TCONV_BV], w2Edge[TCONV_BV];
#pragma unroll
      for (int v = 0; v < TCONV_BV; ++v) {
        w0[v] = tconv_load_channels(wrow + (size_t)co * Cin + v * TCONV_VEC);
        w1[v] = tconv_load_channels(wrow + (size_t)(Cout + co) * Cin + v * TCONV_VEC);
        w2[v] = tconv_load_channels(wrow + (size_t)(2 * Cout + co) * Cin + v * TCONV_VEC);
        w2Edge[v] = w2[v] * rightScale;
      }
      // Every pixel adds its taps in the same order (kx = 0, 1, 2), the last one's edge tap after
      // its others: a pixel that two overlapping tiles compute gets the same bits from both (else
      // the value kept depends on which work-group writes last).
#pragma unroll
      for (int b = 0; b < TCONV_NB; ++b) {
#pragma unroll
        for (int m = 0; m < TCONV_PX; ++m) {
          __global const float* px = src[b] + m * pixStride + co;  // dOut column 2j
          const vec_t d0 = (vec_t)(px[0]), d1 = (vec_t)(px[Cout]);
#pragma unroll
          for (int v = 0; v < TCONV_BV; ++v) {
            acc[b][m][v] = fma(d0, w0[v], acc[b][m][v]);
            acc[b][m][v] = fma(d1, w1[v], acc[b][m][v]);
          }
          if (m < TCONV_PX - 1) {
            const vec_t d2 = (vec_t)(px[2 * Cout]);
#pragma unroll
            for (int v = 0; v < TCONV_BV; ++v) acc[b][m][v] = fma(d2, w2[v], acc[b][m][v]);
          }
        }
        const vec_t edge = (vec_t)(src[b][rightOffset + co]);
#pragma unroll
        for (int v = 0; v < TCONV_BV; ++v)
          acc[b][TCONV_PX - 1][v] = fma(edge, w2Edge[v], acc[b][TCONV_PX - 1][v]);
      }
    }
  }

#pragma unroll
  for (int b = 0; b < TCONV_NB; ++b) {
    // continue, not break: a loop with an early exit cannot be unrolled (clang warns)
    if (nBlock * TCONV_NB + b >= N) continue;
    __global float* dst = dIn + ((size_t)(image[b] * H + i) * W + j0) * Cin + ci0;
#pragma unroll
    for (int m = 0; m < TCONV_PX; ++m) {
      if (j0 + step * m < jOwned) continue;
#pragma unroll
      for (int v = 0; v < TCONV_BV; ++v) {
        const int first = clps_owned_from(ci0 + v * TCONV_VEC, ciOwned);
        if (first < TCONV_VEC)
          tconv_store_channels_from(acc[b][m][v], dst + (size_t)m * step * Cin + v * TCONV_VEC, first);
      }
    }
  }
}
