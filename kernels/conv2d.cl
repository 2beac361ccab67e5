// 2D convolution of the U-Net (3x3 'same' with zero padding 1, or 1x1; stride 1; no bias):
// forward (optionally fused ReLU), gradient w.r.t. the input (backwardData = this forward kernel
// run on transformed weights) and gradient w.r.t. the weights (split reduction + reduce kernel).
// Host side: src/nn/conv2d.cpp (and src/nn/transposed_conv2d.cpp, which reuses the weight
// transform, the weight-gradient and the reduce kernels). Docs: docs/kernels.md, "conv2d".
//
// Layouts (docs/kernels.md): activations [N][H][W][C], weights [K][K][Cin][Cout], float32.
//   forward:          out[n][y][x][co] = sum_{ky,kx,ci} in[n][y+ky-P][x+kx-P][ci] * w[ky][kx][ci][co]
//                     (P = K/2; taps outside the image read zero), then max(.,0) when CONV_RELU.
//   backwardData:     dIn = forward(dOut, w') with w'[ky][kx][co][ci] = w[K-1-ky][K-1-kx][ci][co]
//                     (conv2d_weight_transform with flip = 1), i.e. Cin and Cout swap roles.
//   backwardWeights:  dW[ky][kx][ci][co] = sum_{n,y,x} in[n][y+ky-P][x+kx-P][ci] * dOut[n][y][x][co]
//
// Vectorisation: output channels are innermost, so one CONV_VEC-wide vector holds CONV_VEC output
// channels; input values are broadcast scalars. A last tile that would run past the channel or
// pixel count is shifted back to end at the last one, so that every load stays inside its tensor
// and no tile needs a tail loop; it stores only the channels and pixels that the tiles before it
// do not (clps_owned_from, common.clh): no two work-items store the same element (a data race, even with
// equal values; Oclgrind reports it, scripts/oclgrind-tests.sh). Its full-width vectors cost what
// a padded tile would. Only when Cout < CONV_VEC are lanes masked (CONV_CO_PARTIAL = the number
// of valid lanes, a compile-time constant).
//
// Macros (all have defaults below; the host sets them per shape, src/nn/conv2d.cpp):
//   CONV_VEC         4, 8 or 16: output channels per vector
//   CONV_CO_PARTIAL  0, or the number of valid lanes when Cout < CONV_VEC
//   CONV_KSIZE       3 ('same', padding 1) or 1                      (conv2d_forward)
//   CONV_PX          output pixels along W per work-item, CONV_STEP apart (host: STEP*PX <= W)
//   CONV_STEP        3 (inputs of an item's pixels disjoint; 3x3 with W >= 3) or 1
//   CONV_NB          images per work-item (register blocking over the batch)
//   CONV_RELU        1: the forward output is max(acc, 0)
//   CONV_CIN         0, or Cin as a compile-time constant for conv2d_forward: the pixel stride of
//                    the input then folds into the load addresses (else one integer add per FMA)
//   CONV_CIN_SECOND  0, or (3x3 forward only) the channel count of a second input tensor `in2`:
//                    the convolution's input is then in's Cin channels followed by in2's, a
//                    concatenation that is never stored (the U-Net decoder's skip joins, inference)
//   CONV_CI_BLK      input channels per work-item of conv2d_weight_grad (host makes it <= Cin)
//   CONV_GRAD_COV    output-channel vectors per work-item of conv2d_weight_grad (1 or 2)
//   CONV_ROW_SHARED_A, CONV_ROW_BC   conv2d_weight_grad_row (see there)
#ifndef CONV_VEC
#define CONV_VEC 16
#endif
#ifndef CONV_CO_PARTIAL
#define CONV_CO_PARTIAL 0
#endif
#ifndef CONV_KSIZE
#define CONV_KSIZE 3
#endif
#ifndef CONV_PX
#define CONV_PX 8
#endif
#ifndef CONV_STEP
#define CONV_STEP 3
#endif
#ifndef CONV_NB
#define CONV_NB 1
#endif
#ifndef CONV_RELU
#define CONV_RELU 0
#endif
#ifndef CONV_CIN
#define CONV_CIN 0
#endif
#ifndef CONV_CIN_SECOND
#define CONV_CIN_SECOND 0
#endif
#if CONV_CIN_SECOND && CONV_KSIZE != 3
#error "CONV_CIN_SECOND: 3x3 convolutions only"
#endif
#ifndef CONV_CI_BLK
#define CONV_CI_BLK 8
#endif
#ifndef CONV_GRAD_COV
#define CONV_GRAD_COV 1
#endif

#define vec_t CLPS_CAT(float, CONV_VEC)
#define VLOAD CLPS_CAT(vload, CONV_VEC)
#define VSTORE CLPS_CAT(vstore, CONV_VEC)

// CONV_VEC consecutive channels, lanes past CONV_CO_PARTIAL masked (common.clh).
CLPS_DEFINE_CHANNEL_IO(conv, CONV_VEC, CONV_CO_PARTIAL)

// Forward convolution (also backwardData on transformed weights).
// Launch: 1-D, global >= coTiles * CONV_STEP * xTiles * H * nBlocks (guarded), any local size;
// work-item order: channel tile fastest, then phase, pixel tile along W, row y, image block.
// Each work-item: CONV_NB images x CONV_PX pixels of one row, x = x0 + CONV_STEP*m (x0 = tile
// start + phase), x one CONV_VEC channel tile: CONV_NB*CONV_PX vector accumulators. With
// CONV_STEP = 3 the 3-pixel input windows of the pixels do not overlap, so every input value is
// used by exactly one FMA of the item: the compiler folds its load into the FMA as an embedded
// broadcast ({1to16} on AVX-512) instead of a separate shuffle on an FMA port, which is what
// limited a contiguous pixel block. Per input channel and kernel row: 3 weight vectors and
// 3*NB*PX FMAs. Zero padding: rows outside the image are skipped; the two taps that can fall
// left/right of the image (first pixel kx = 0, last pixel kx = 2) use a weight scaled by 0 or 1.
// One kernel row's taps of the input channels [CI0, CI0 + PART) of the convolution, read from
// INPUT, a tensor of PART channels (the whole input, or one of the two of CONV_CIN_SECOND).
#define CONV_3X3_ROW_TAPS(INPUT, PART, CI0)                                                          \
  {                                                                                                \
    const size_t pixStride = (size_t)CONV_STEP * (PART); /* between the item's pixels */           \
    const int leftOffset = hasLeft ? -(PART) : 0;                                                  \
    const int rightOffset = (CONV_PX - 1) * CONV_STEP * (PART) + (hasRight ? (PART) : 0);          \
    __global const float* src[CONV_NB]; /* pixel x0 of row yy of each image */                     \
    _Pragma("unroll") for (int b = 0; b < CONV_NB; ++b) src[b] =                                   \
        (INPUT) + ((size_t)(image[b] * H + yy) * W + x0) * (PART);                                 \
    for (int ci = 0; ci < (PART); ++ci) {                                                          \
      const vec_t w0 = conv_load_channels(wrow + (size_t)((CI0) + ci) * Cout);                     \
      const vec_t w1 = conv_load_channels(wrow + (size_t)(CinAll + (CI0) + ci) * Cout);            \
      const vec_t w2 = conv_load_channels(wrow + (size_t)(2 * CinAll + (CI0) + ci) * Cout);        \
      const vec_t w0Edge = w0 * leftScale, w2Edge = w2 * rightScale;                               \
      /* Every pixel adds its taps in the same order (kx = 0, 1, 2), whatever its place in the     \
         tile: an output pixel that two overlapping tiles compute must get the same bits from      \
         both, or the value kept would depend on which work-group writes last (PoCL's thread      \
         timing: training runs were not reproducible). */                                         \
      _Pragma("unroll") for (int b = 0; b < CONV_NB; ++b) {                                        \
        acc[b][0] = fma((vec_t)(src[b][leftOffset + ci]), w0Edge, acc[b][0]);                      \
        _Pragma("unroll") for (int m = 0; m < CONV_PX; ++m) {                                      \
          __global const float* px = src[b] + m * pixStride + ci; /* input pixel x0 + STEP*m */    \
          if (m > 0) acc[b][m] = fma((vec_t)(px[-(PART)]), w0, acc[b][m]);                         \
          acc[b][m] = fma((vec_t)(px[0]), w1, acc[b][m]);                                          \
          if (m < CONV_PX - 1) acc[b][m] = fma((vec_t)(px[(PART)]), w2, acc[b][m]);                \
        }                                                                                          \
        acc[b][CONV_PX - 1] = fma((vec_t)(src[b][rightOffset + ci]), w2Edge, acc[b][CONV_PX - 1]); \
      }                                                                                            \
    }                                                                                              \
  }

__kernel void conv2d_forward(__global const float* restrict in, __global const float* restrict in2,
                             __global const float* restrict wgt, __global float* restrict out, const int N,
                             const int H, const int W, const int CinArg, const int Cout) {
#if CONV_CIN
  const int Cin = CONV_CIN;  // the host passes the same value as CinArg
#else
  const int Cin = CinArg;
#endif
  const int CinAll = Cin + CONV_CIN_SECOND;  // the weights' input channels
  const int coTiles = CLPS_DIV_UP(Cout, CONV_VEC);
  const int span = CONV_STEP * CONV_PX;  // pixels covered by the CONV_STEP phases of a tile
  const int xTiles = CLPS_DIV_UP(W, span);
  const int nBlocks = CLPS_DIV_UP(N, CONV_NB);
  const int gid = (int)get_global_id(0);
  if (gid >= coTiles * CONV_STEP * xTiles * H * nBlocks) return;
  const int coTile = gid % coTiles;
  int rest = gid / coTiles;
  const int phase = rest % CONV_STEP;
  rest /= CONV_STEP;
  const int xTile = rest % xTiles;
  rest /= xTiles;
  const int y = rest % H;
  const int nBlock = rest / H;
  const int co0 = conv_tile_start(coTile, CONV_VEC, Cout);
  const int x0 = min(xTile * span, W - span) + phase;
  // A shifted-back last tile stores channels from coTile * CONV_VEC and pixels from xTile * span.
  const int coFirst = clps_owned_from(co0, coTile * CONV_VEC), xOwned = xTile * span;
  // Images of this item; past the batch, the last image again (computed, not stored).
  int image[CONV_NB];
#pragma unroll
  for (int b = 0; b < CONV_NB; ++b) image[b] = min(nBlock * CONV_NB + b, N - 1);

  vec_t acc[CONV_NB][CONV_PX];
#pragma unroll
  for (int b = 0; b < CONV_NB; ++b)
#pragma unroll
    for (int m = 0; m < CONV_PX; ++m) acc[b][m] = (vec_t)(0.0f);

#if CONV_KSIZE == 3
  // The two taps that may fall outside the image (first pixel kx = 0, last pixel kx = 2) read,
  // at an edge, the pixel itself with a zeroed weight: no branch in the channel loop. (A
  // non-finite input then gives NaN where a padded zero would give +-Inf: both are non-finite.)
  const bool hasLeft = x0 > 0;
  const bool hasRight = x0 + CONV_STEP * (CONV_PX - 1) + 1 < W;
  const float leftScale = hasLeft ? 1.0f : 0.0f, rightScale = hasRight ? 1.0f : 0.0f;
  for (int ky = 0; ky < 3; ++ky) {
    const int yy = y + ky - 1;
    if (yy < 0 || yy >= H) continue;
    __global const float* wrow = wgt + (size_t)ky * 3 * CinAll * Cout + co0;
    CONV_3X3_ROW_TAPS(in, Cin, 0)
#if CONV_CIN_SECOND
    CONV_3X3_ROW_TAPS(in2, CONV_CIN_SECOND, Cin)
#endif
  }
#else  // 1x1
  const size_t pixStride = (size_t)CONV_STEP * Cin;  // between the item's pixels
  __global const float* src[CONV_NB];
#pragma unroll
  for (int b = 0; b < CONV_NB; ++b) src[b] = in + ((size_t)(image[b] * H + y) * W + x0) * Cin;
  for (int ci = 0; ci < Cin; ++ci) {
    const vec_t wv = conv_load_channels(wgt + (size_t)ci * Cout + co0);
#pragma unroll
    for (int b = 0; b < CONV_NB; ++b)
#pragma unroll
      for (int m = 0; m < CONV_PX; ++m) acc[b][m] = fma((vec_t)(src[b][m * pixStride + ci]), wv, acc[b][m]);
  }
#endif

#pragma unroll
  for (int b = 0; b < CONV_NB; ++b) {
    // continue, not break: a loop with an early exit cannot be unrolled (clang warns)
    if (nBlock * CONV_NB + b >= N) continue;
    __global float* dst = out + ((size_t)(image[b] * H + y) * W + x0) * Cout + co0;
#pragma unroll
    for (int m = 0; m < CONV_PX; ++m) {
      if (x0 + CONV_STEP * m < xOwned) continue;
#if CONV_RELU
      conv_store_channels_from(fmax(acc[b][m], (vec_t)(0.0f)), dst + (size_t)m * CONV_STEP * Cout, coFirst);
#else
      conv_store_channels_from(acc[b][m], dst + (size_t)m * CONV_STEP * Cout, coFirst);
#endif
    }
  }
}

// dst[t][b][a] = src[flip ? taps-1-t : t][a][b] for t < taps, a < A, b < B: with flip = 1 the
// backwardData weights of conv2d_forward, with flip = 0 those of the transposed convolution.
// Launch: 1-D, global >= taps * A * B (guarded); work-item = one destination element.
__kernel void conv2d_weight_transform(__global const float* restrict src, __global float* restrict dst,
                                      const int taps, const int A, const int B, const int flip) {
  const int gid = (int)get_global_id(0);
  if (gid >= taps * A * B) return;
  const int a = gid % A;
  const int b = (gid / A) % B;
  const int t = gid / (A * B);
  const int st = flip ? taps - 1 - t : t;
  dst[gid] = src[((size_t)st * A + a) * B + b];
}

// The part of the weight-gradient reduction one work-item walks (see the index map below): the
// A and B offsets of tap (ky, kx), the (r, c) ranges where both rows/columns are inside their
// images, and the item's chunk [rowBegin, rowEnd) of the N x R rows.
typedef struct {
  int aOffY, aOffX, bOffY, bOffX, rLo, rHi, cLo, cHi, rowBegin, rowEnd;
} ConvGradRange;

inline ConvGradRange conv_grad_range(const int N, const int Ha, const int Wa, const int Hb, const int Wb, const int R,
                                     const int C, const int ky, const int kx, const int aTap, const int aPad,
                                     const int bStride, const int bTap, const int split, const int splits) {
  ConvGradRange g;
  g.aOffY = ky * aTap - aPad, g.aOffX = kx * aTap - aPad;
  g.bOffY = ky * bTap, g.bOffX = kx * bTap;
  g.rLo = max(0, -g.aOffY), g.cLo = max(0, -g.aOffX);
  g.rHi = min(min(R, Ha - g.aOffY), g.bOffY < Hb ? (Hb - 1 - g.bOffY) / bStride + 1 : 0);
  g.cHi = min(min(C, Wa - g.aOffX), g.bOffX < Wb ? (Wb - 1 - g.bOffX) / bStride + 1 : 0);
  const int rows = N * R, rowsPerSplit = CLPS_DIV_UP(rows, splits);
  g.rowBegin = split * rowsPerSplit;
  g.rowEnd = min(rows, g.rowBegin + rowsPerSplit);
  return g;
}

// Weight gradient as a reduction over pixels, split into `splits` chunks of image rows; chunk s
// writes partial[s][ky][kx][ci][co] (the reduce kernel below sums the chunks; with splits = 1
// `partial` is the gradient itself). One kernel serves both convolutions through the index map
//   A row = r + ky*aTap - aPad,   B row = r*bStride + ky*bTap   (columns alike, with kx),
// summed over the R x C grid of (r, c) where both rows/columns are inside their images:
//   conv2d:             A = input, B = dOut, R x C = H x W, aTap = 1, aPad = K/2, bStride = 1, bTap = 0
//   transposed conv2d:  A = input, B = dOut (2H x 2W), R x C = H x W, aTap = 0, aPad = 0, bStride = 2, bTap = 1
// Launch: 1-D, global >= splits * K*K * ciBlocks * coTiles (guarded); order: channel tile fastest,
// then input-channel block, tap, chunk (work-items of one chunk share its rows in cache).
// Each work-item: CONV_CI_BLK input channels x CONV_GRAD_COV * CONV_VEC output channels of one tap
// (a channel tile is CONV_GRAD_COV vectors wide), CONV_CI_BLK x CONV_GRAD_COV vector accumulators;
// per pixel CONV_GRAD_COV vector loads of B and CONV_CI_BLK broadcasts of A: with two vectors and
// 8 input channels 0.63 loads per FMA instead of 1.06 (16 x 1), as the load ports are the limit.
__kernel void conv2d_weight_grad(__global const float* restrict a, __global const float* restrict b,
                                 __global float* restrict partial, const int N, const int Ha, const int Wa,
                                 const int Cin, const int Hb, const int Wb, const int Cout, const int R, const int C,
                                 const int K, const int aTap, const int aPad, const int bStride, const int bTap,
                                 const int splits) {
  const int tileWidth = CONV_GRAD_COV * CONV_VEC;
  const int coTiles = CLPS_DIV_UP(Cout, tileWidth);
  const int ciBlocks = CLPS_DIV_UP(Cin, CONV_CI_BLK);
  const int taps = K * K;
  const int gid = (int)get_global_id(0);
  if (gid >= splits * taps * ciBlocks * coTiles) return;
  const int coTile = gid % coTiles;
  const int ciBlock = (gid / coTiles) % ciBlocks;
  const int tap = (gid / (coTiles * ciBlocks)) % taps;
  const int split = gid / (coTiles * ciBlocks * taps);
  const int co0 = conv_tile_start(coTile, tileWidth, Cout);
  const int ci0 = min(ciBlock * CONV_CI_BLK, Cin - CONV_CI_BLK);
  const int ky = tap / K, kx = tap % K;

  const ConvGradRange g = conv_grad_range(N, Ha, Wa, Hb, Wb, R, C, ky, kx, aTap, aPad, bStride, bTap, split, splits);

  vec_t acc[CONV_GRAD_COV][CONV_CI_BLK];
#pragma unroll
  for (int v = 0; v < CONV_GRAD_COV; ++v)
#pragma unroll
    for (int i = 0; i < CONV_CI_BLK; ++i) acc[v][i] = (vec_t)(0.0f);

  for (int nr = g.rowBegin; nr < g.rowEnd; ++nr) {
    const int n = nr / R, r = nr % R;
    if (r < g.rLo || r >= g.rHi) continue;
    __global const float* pa = a + ((size_t)(n * Ha + r + g.aOffY) * Wa + g.cLo + g.aOffX) * Cin + ci0;
    __global const float* pb =
        b + ((size_t)(n * Hb + r * bStride + g.bOffY) * Wb + g.cLo * bStride + g.bOffX) * Cout + co0;
    const int bStep = bStride * Cout;
    for (int c = g.cLo; c < g.cHi; ++c) {
      vec_t bv[CONV_GRAD_COV];
#pragma unroll
      for (int v = 0; v < CONV_GRAD_COV; ++v) bv[v] = conv_load_channels(pb + v * CONV_VEC);
#pragma unroll
      for (int i = 0; i < CONV_CI_BLK; ++i) {
        const vec_t av = (vec_t)(pa[i]);
#pragma unroll
        for (int v = 0; v < CONV_GRAD_COV; ++v) acc[v][i] = fma(av, bv[v], acc[v][i]);
      }
      pa += Cin;
      pb += bStep;
    }
  }

  // A shifted-back last tile or block stores what the ones before it do not.
  __global float* dst = partial + (((size_t)split * taps + tap) * Cin + ci0) * Cout + co0;
  const int ciFirst = clps_owned_from(ci0, ciBlock * CONV_CI_BLK);
#pragma unroll
  for (int v = 0; v < CONV_GRAD_COV; ++v) {
    const int coFirst = clps_owned_from(co0 + v * CONV_VEC, coTile * tileWidth);
    if (coFirst >= CONV_VEC) continue;
#pragma unroll
    for (int i = 0; i < CONV_CI_BLK; ++i)
      if (i >= ciFirst) conv_store_channels_from(acc[v][i], dst + (size_t)i * Cout + v * CONV_VEC, coFirst);
  }
}

// The same weight gradient for one tap row ky and all three taps kx of a 3x3 kernel per
// work-item. Along a tap row one operand does not move with kx: B (dOut) for a convolution (bTap
// = 0), A (the input) for the transposed convolution (aTap = 0). That operand is broadcast, CONV_ROW_BC
// channels of it per pixel, and feeds all three taps; the other is loaded as one vector per tap:
// 3 x CONV_ROW_BC accumulators for 3 + CONV_ROW_BC loads per pixel (0.46 per FMA at 8) where the
// one-tap kernels above need 0.63-1.06. CONV_ROW_SHARED_A = 1 (transposed): vectors over Cout
// (B), A's input channels broadcast. CONV_ROW_SHARED_A = 0 (convolution): vectors over Cin (A),
// B's output channels broadcast, the result stored lane by lane. Host: the vector axis holds at
// least one vector and the broadcast axis at least CONV_ROW_BC channels (overlapping last tiles).
// Launch: 1-D, global >= splits * 3 * bcBlocks * vecTiles (guarded); order: vector tile fastest,
// then broadcast block, tap row, chunk. Columns where a tap falls outside its image (the image
// edges) are done one tap at a time after the interior ones.
#ifndef CONV_ROW_SHARED_A
#define CONV_ROW_SHARED_A 1
#endif
#ifndef CONV_ROW_BC
#define CONV_ROW_BC 8
#endif
__kernel void conv2d_weight_grad_row(__global const float* restrict a, __global const float* restrict b,
                                     __global float* restrict partial, const int N, const int Ha, const int Wa,
                                     const int Cin, const int Hb, const int Wb, const int Cout, const int R,
                                     const int C, const int K, const int aTap, const int aPad, const int bStride,
                                     const int bTap, const int splits) {
  const int vecCount = CONV_ROW_SHARED_A ? Cout : Cin, bcCount = CONV_ROW_SHARED_A ? Cin : Cout;
  const int vecTiles = CLPS_DIV_UP(vecCount, CONV_VEC), bcBlocks = CLPS_DIV_UP(bcCount, CONV_ROW_BC);
  const int gid = (int)get_global_id(0);
  if (gid >= splits * 3 * bcBlocks * vecTiles) return;
  const int vecTile = gid % vecTiles;
  const int bcBlock = (gid / vecTiles) % bcBlocks;
  const int ky = (gid / (vecTiles * bcBlocks)) % 3;
  const int split = gid / (vecTiles * bcBlocks * 3);
  const int v0 = min(vecTile * CONV_VEC, vecCount - CONV_VEC);
  const int s0 = min(bcBlock * CONV_ROW_BC, bcCount - CONV_ROW_BC);
  const int ci0 = CONV_ROW_SHARED_A ? s0 : v0, co0 = CONV_ROW_SHARED_A ? v0 : s0;
  // A shifted-back last tile or block stores what the ones before it do not.
  const int vFirst = clps_owned_from(v0, vecTile * CONV_VEC), sFirst = clps_owned_from(s0, bcBlock * CONV_ROW_BC);

  // Rows depend on ky only; columns on kx: the interior [cIn0, cIn1) is inside for all three.
  ConvGradRange g[3];
#pragma unroll
  for (int kx = 0; kx < 3; ++kx)
    g[kx] = conv_grad_range(N, Ha, Wa, Hb, Wb, R, C, ky, kx, aTap, aPad, bStride, bTap, split, splits);
  const int cAll0 = min(g[0].cLo, min(g[1].cLo, g[2].cLo)), cAll1 = max(g[0].cHi, max(g[1].cHi, g[2].cHi));
  const int cIn0 = max(g[0].cLo, max(g[1].cLo, g[2].cLo)), cIn1 = max(cIn0, min(g[0].cHi, min(g[1].cHi, g[2].cHi)));
  // Per column c and tap kx: A at column c - aPad + kx * aTap, B at column c * bStride + kx * bTap.
  const int aStep = Cin, bStep = bStride * Cout, aTapStep = aTap * Cin, bTapStep = bTap * Cout;

  vec_t acc[3][CONV_ROW_BC];
#pragma unroll
  for (int kx = 0; kx < 3; ++kx)
#pragma unroll
    for (int j = 0; j < CONV_ROW_BC; ++j) acc[kx][j] = (vec_t)(0.0f);

  for (int nr = g[0].rowBegin; nr < g[0].rowEnd; ++nr) {
    const int n = nr / R, r = nr % R;
    if (r < g[0].rLo || r >= g[0].rHi) continue;
    // Column 0 of this row of the grid (pointers may lie before the row: used at valid columns only).
    __global const float* pa = a + ((long)(n * Ha + r + ky * aTap - aPad) * Wa - aPad) * Cin + ci0;
    __global const float* pb = b + (long)(n * Hb + r * bStride + ky * bTap) * Wb * Cout + co0;
#if CONV_ROW_SHARED_A
    __global const float* ps = pa;
    __global const float* pv = pb;
    const int sStep = aStep, vStep = bStep, vTapStep = bTapStep;
#else
    __global const float* ps = pb;
    __global const float* pv = pa;
    const int sStep = bStep, vStep = aStep, vTapStep = aTapStep;
#endif
    for (int c = cIn0; c < cIn1; ++c) {
      __global const float* vp = pv + (long)c * vStep;
      const vec_t v0v = VLOAD(0, vp), v1v = VLOAD(0, vp + vTapStep), v2v = VLOAD(0, vp + 2 * vTapStep);
      __global const float* sp = ps + (long)c * sStep;
#pragma unroll
      for (int j = 0; j < CONV_ROW_BC; ++j) {
        const vec_t sb = (vec_t)(sp[j]);
        acc[0][j] = fma(v0v, sb, acc[0][j]);
        acc[1][j] = fma(v1v, sb, acc[1][j]);
        acc[2][j] = fma(v2v, sb, acc[2][j]);
      }
    }
    // Edge columns [cAll0, cIn0) and [cIn1, cAll1): each tap where it is inside.
    for (int seg = 0; seg < 2; ++seg) {
      const int cBegin = seg == 0 ? cAll0 : cIn1, cEnd = seg == 0 ? cIn0 : cAll1;
      for (int c = cBegin; c < cEnd; ++c) {
#pragma unroll
        for (int kx = 0; kx < 3; ++kx) {
          if (c < g[kx].cLo || c >= g[kx].cHi) continue;
          const vec_t vv = VLOAD(0, pv + (long)c * vStep + kx * vTapStep);
          __global const float* sp = ps + (long)c * sStep;
#pragma unroll
          for (int j = 0; j < CONV_ROW_BC; ++j) acc[kx][j] = fma(vv, (vec_t)(sp[j]), acc[kx][j]);
        }
      }
    }
  }

#pragma unroll
  for (int kx = 0; kx < 3; ++kx) {
    __global float* dst = partial + (((size_t)split * 9 + ky * 3 + kx) * Cin + ci0) * Cout + co0;
#pragma unroll
    for (int j = 0; j < CONV_ROW_BC; ++j) {
      if (j < sFirst) continue;
#if CONV_ROW_SHARED_A
      conv_store_channels_from(acc[kx][j], dst + (size_t)j * Cout, vFirst);
#else
      float lanes[CONV_VEC];
      VSTORE(acc[kx][j], 0, lanes);
      for (int l = vFirst; l < CONV_VEC; ++l) dst[(size_t)l * Cout + j] = lanes[l];
#endif
    }
  }
}

// out[i] = sum_{s < splits} partial[s * count + i], i < count (overwrites out).
// Launch: 1-D, global >= ceil(count / 16) (guarded); work-item = 16 consecutive elements
// (clps_owned16).
__kernel void conv2d_reduce_splits(__global const float* restrict partial, __global float* restrict out,
                                   const int count, const int splits) {
  const int i0 = (int)get_global_id(0) * 16, owned = clps_owned16(i0 / 16, count);
  if (owned == 16) {
    float16 s = vload16(0, partial + i0);
    for (int k = 1; k < splits; ++k) s += vload16(0, partial + (size_t)k * count + i0);
    vstore16(s, 0, out + i0);
  } else {
    for (int i = i0; i < i0 + owned; ++i) {
      float s = partial[i];
      for (int k = 1; k < splits; ++k) s += partial[(size_t)k * count + i];
      out[i] = s;
    }
  }
}
