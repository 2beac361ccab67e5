// Winograd minimal filtering F(m x m, 3 x 3) (Lavin & Gray 2016) for the 3x3 'same' convolutions
// of conv2d.cl: the forward pass and, on flipped channel-swapped weights, the gradient w.r.t. the
// input. Host side: src/nn/winograd.cpp. Docs: docs/winograd.md.
//
// Layouts as conv2d.cl: x [N][H][W][Cin] (optionally two tensors, WG_C1 then WG_C2 channels),
// y [N][H][W][Cout], weights [3][3][Cin][Cout]. With a = m + 2 and P = a * a:
//   U = G g G^T per (ci, co)                 winograd_filter_transform, [P][Cin][COUTP], once per call
//   V = B^T d B per (tile, ci)               d: the a x a input patch of a tile, zero outside
//   M[p][t][co] = sum_ci V[p][t][ci] U[p][ci][co]    P independent GEMMs
//   y tile = A^T M A, then ReLU
// A work-group takes WG_TB consecutive tiles (of the flattened n, tile row, tile column) and runs
// the three stages over them with V and M in local memory (cache-resident on a CPU, where a
// separate pass through global memory would cost more than the multiplications saved); each stage
// is a loop of its units over the group's items, so any work-group size is correct.
//
// Macros (host: src/nn/winograd.cpp):
//   WG_M      output tile side, 2 or 4
//   WG_C1     channels of the first input; WG_C2 of the second (0: one input)
//   WG_COUT   output channels; WG_COUTP: padded to a multiple of WG_VEC * WG_NCV (U's row)
//   WG_IVEC   vector width of the input transform over channels (divides WG_C1 and WG_C2)
//   WG_OVEC   vector width of the output transform (divides WG_COUT)
//   WG_VEC    vector width of the GEMM over output channels; WG_NCV vectors per unit (1 or 2)
//   WG_TB     tiles per work-group; WG_TG tiles per GEMM unit (divides WG_TB): WG_TG x WG_NCV
//             vector accumulators
//   WG_RELU   1: y = max(., 0)
//   WG_XPLANES  > 1: the input of image n is WG_XPLANES stacked maps [P][H][W][WG_C1] read as
//             P x WG_C1 channels (channel p x WG_C1 + c; photometric_conv.cl's planes); WG_C2 = 0
//   WG_YPLANES  > 1: the output is written as WG_YPLANES maps of WG_COUT / WG_YPLANES channels

#ifndef WG_XPLANES
#define WG_XPLANES 1
#endif
#ifndef WG_YPLANES
#define WG_YPLANES 1
#endif
#define WG_COUT_PLANE (WG_COUT / WG_YPLANES)
#define WG_A (WG_M + 2)
#define WG_P (WG_A * WG_A)
#define WG_CIN (WG_C1 * WG_XPLANES + WG_C2)
// Local strides between transform positions, padded by 16 floats: at WG_TB * C floats (a power
// of two times 64 bytes) the a x a positions of one tile would share a few L1 sets and evict
// each other in the transforms.
#define WG_VS (WG_TB * WG_CIN + 16)
#define WG_MS (WG_TB * WG_COUTP + 16)
// Vector types of the three stages; width 1 (channel counts with no even divisor) is float.
#if WG_IVEC == 1
#define IVT float
#else
#define IVT CLPS_CAT(float, WG_IVEC)
#endif
#if WG_OVEC == 1
#define OVT float
#else
#define OVT CLPS_CAT(float, WG_OVEC)
#endif
#define GVT CLPS_CAT(float, WG_VEC)
// Vector loads and stores through vector pointers: every offset is a multiple of its vector's
// width (channel counts, WG_COUTP and the padded strides are) and buffers are aligned to at
// least 128 bytes, so they are aligned; PoCL splits a vstore16 into three stores.
#define WG_LD(T, space, p) (*(space const T*)(p))
#define WG_ST(T, space, p, v) (*(space T*)(p) = (v))

#if WG_M == 2
// B^T (4 x 4) applied to a column of 4: the input transform along one axis.
#define WG_IN_1D(T, d)          \
  {                             \
    const T d0 = d[0], d1 = d[1], d2 = d[2], d3 = d[3]; \
    d[0] = d0 - d2;             \
    d[1] = d1 + d2;             \
    d[2] = d2 - d1;             \
    d[3] = d1 - d3;             \
  }
// A^T (2 x 4): 4 transformed values to 2 outputs.
#define WG_OUT_1D(T, s, o) \
  {                        \
    o[0] = s[0] + s[1] + s[2]; \
    o[1] = s[1] - s[2] - s[3]; \
  }
__constant float kWinogradG[4][3] = {{1, 0, 0}, {0.5f, 0.5f, 0.5f}, {0.5f, -0.5f, 0.5f}, {0, 0, 1}};
#elif WG_M == 4
// B^T (6 x 6), the factorisation of Lavin & Gray: 12 operations per column.
#define WG_IN_1D(T, d)                                          \
  {                                                             \
    const T d0 = d[0], d1 = d[1], d2 = d[2], d3 = d[3], d4 = d[4], d5 = d[5]; \
    const T a = d4 - 4.0f * d2, b = d3 - 4.0f * d1;             \
    const T c = d4 - d2, e = 2.0f * (d3 - d1);                  \
    d[0] = 4.0f * d0 - 5.0f * d2 + d4;                          \
    d[1] = a + b;                                               \
    d[2] = a - b;                                               \
    d[3] = c + e;                                               \
    d[4] = c - e;                                               \
    d[5] = 4.0f * d1 - 5.0f * d3 + d5;                          \
  }
// A^T (4 x 6).
#define WG_OUT_1D(T, s, o)                              \
  {                                                     \
    const T p12 = s[1] + s[2], m12 = s[1] - s[2];       \
    const T p34 = s[3] + s[4], m34 = s[3] - s[4];       \
    o[0] = s[0] + p12 + p34;                            \
    o[1] = m12 + 2.0f * m34;                            \
    o[2] = p12 + 4.0f * p34;                            \
    o[3] = m12 + 8.0f * m34 + s[5];                     \
  }
__constant float kWinogradG[6][3] = {{0.25f, 0, 0},
                                     {-1.0f / 6, -1.0f / 6, -1.0f / 6},
                                     {-1.0f / 6, 1.0f / 6, -1.0f / 6},
                                     {1.0f / 24, 1.0f / 12, 1.0f / 6},
                                     {1.0f / 24, -1.0f / 12, 1.0f / 6},
                                     {0, 0, 1}};
#else
#error "WG_M must be 2 or 4"
#endif

// U[p][a][b] = (G g G^T)[p] for the 3x3 filter g of target channels (a, b): with flip = 0 the
// forward filter w[ky][kx][a][b]; with flip = 1 the backward-data filter w[2-ky][2-kx][b][a] (a an
// output channel of the forward convolution). b in cols..COUTP-1 (padding) is zero. One
// work-item per (a, b).
__kernel void winograd_filter_transform(__global const float* w, __global float* U, const int rows,
                                        const int cols, const int flip) {
  const int id = get_global_id(0);
  if (id >= rows * WG_COUTP) return;
  const int a = id / WG_COUTP, b = id % WG_COUTP;
  float g[3][3];
  #pragma unroll
  for (int ky = 0; ky < 3; ++ky)
    #pragma unroll
    for (int kx = 0; kx < 3; ++kx)
      g[ky][kx] = b >= cols ? 0.0f
                 : flip ? w[(((2 - ky) * 3 + (2 - kx)) * cols + b) * rows + a]
                        : w[((ky * 3 + kx) * rows + a) * cols + b];
  float t[WG_A][3];  // G g
  #pragma unroll
  for (int i = 0; i < WG_A; ++i)
    #pragma unroll
    for (int kx = 0; kx < 3; ++kx)
      t[i][kx] = kWinogradG[i][0] * g[0][kx] + kWinogradG[i][1] * g[1][kx] + kWinogradG[i][2] * g[2][kx];
  #pragma unroll
  for (int i = 0; i < WG_A; ++i)
    #pragma unroll
    for (int j = 0; j < WG_A; ++j)
      U[((i * WG_A + j) * rows + a) * WG_COUTP + b] =
          t[i][0] * kWinogradG[j][0] + t[i][1] * kWinogradG[j][1] + t[i][2] * kWinogradG[j][2];
}

__kernel void winograd_conv3x3(__global const float* x1, __global const float* x2, __global const float* U,
                               __global float* y, const int n, const int h, const int w) {
  __local float V[WG_P * WG_VS] __attribute__((aligned(64)));  // [p][t][ci], positions WG_VS apart
  __local float M[WG_P * WG_MS] __attribute__((aligned(64)));  // [p][t][co], positions WG_MS apart
  const int lid = get_local_id(0), lsz = get_local_size(0);
  const int tilesW = CLPS_DIV_UP(w, WG_M), tilesH = CLPS_DIV_UP(h, WG_M);
  const int tileCount = n * tilesH * tilesW;
  const int firstTile = get_group_id(0) * WG_TB;

  // 1. Input transform, vectors over input channels; tiles past the last are zeros.
  const int civ = WG_CIN / WG_IVEC;
  for (int u = lid; u < WG_TB * civ; u += lsz) {
    const int t = u / civ, ci = (u % civ) * WG_IVEC;
    const int tile = firstTile + t;
    const int img = tile / (tilesH * tilesW), r = tile % (tilesH * tilesW);
    const int y0 = (r / tilesW) * WG_M - 1, xs = (r % tilesW) * WG_M - 1;
#if WG_XPLANES > 1
    const int plane = ci / WG_C1, stride = WG_C1;
    __global const float* src = x1 + (size_t)(img * WG_XPLANES + plane) * h * w * WG_C1 + (ci - plane * WG_C1);
#else
    const int stride = ci < WG_C1 ? WG_C1 : WG_C2;
    __global const float* src = (ci < WG_C1 ? x1 + ci : x2 + (ci - WG_C1)) + (size_t)img * h * w * stride;
#endif
    __local float* dst = V + t * WG_CIN + ci;
    // Columns first (B^T along y), into V; then rows (along x), in place.
    #pragma unroll
    for (int j = 0; j < WG_A; ++j) {
      IVT d[WG_A];
      const int xx = xs + j;
      #pragma unroll
      for (int i = 0; i < WG_A; ++i) {
        const int yy = y0 + i;
        const bool inside = tile < tileCount && yy >= 0 && yy < h && xx >= 0 && xx < w;
        d[i] = inside ? WG_LD(IVT, __global, src + (size_t)(yy * w + xx) * stride) : (IVT)(0.0f);
      }
      WG_IN_1D(IVT, d)
      #pragma unroll
      for (int i = 0; i < WG_A; ++i) WG_ST(IVT, __local, dst + (i * WG_A + j) * WG_VS, d[i]);
    }
    #pragma unroll
    for (int i = 0; i < WG_A; ++i) {
      IVT d[WG_A];
      #pragma unroll
      for (int j = 0; j < WG_A; ++j) d[j] = WG_LD(IVT, __local, dst + (i * WG_A + j) * WG_VS);
      WG_IN_1D(IVT, d)
      #pragma unroll
      for (int j = 0; j < WG_A; ++j) WG_ST(IVT, __local, dst + (i * WG_A + j) * WG_VS, d[j]);
    }
  }
  barrier(CLK_LOCAL_MEM_FENCE);

  // 2. The P GEMMs: a unit is (p, WG_TG tiles, WG_NCV output-channel vectors), V broadcast.
  const int cob = WG_COUTP / (WG_VEC * WG_NCV), tgs = WG_TB / WG_TG;
  for (int u = lid; u < WG_P * tgs * cob; u += lsz) {
    const int co = (u % cob) * (WG_VEC * WG_NCV), tg = (u / cob) % tgs, p = u / (cob * tgs);
    GVT acc[WG_TG][WG_NCV];
    #pragma unroll
    for (int t = 0; t < WG_TG; ++t)
      #pragma unroll
      for (int k = 0; k < WG_NCV; ++k) acc[t][k] = (GVT)(0.0f);
    __local const float* v = V + p * WG_VS + tg * WG_TG * WG_CIN;
    __global const float* uw = U + (size_t)p * WG_CIN * WG_COUTP + co;
    for (int ci = 0; ci < WG_CIN; ++ci) {
      GVT wv[WG_NCV];
      #pragma unroll
      for (int k = 0; k < WG_NCV; ++k) wv[k] = WG_LD(GVT, __global, uw + ci * WG_COUTP + k * WG_VEC);
      #pragma unroll
      for (int t = 0; t < WG_TG; ++t) {
        const float a = v[t * WG_CIN + ci];
        #pragma unroll
        for (int k = 0; k < WG_NCV; ++k) acc[t][k] = fma((GVT)(a), wv[k], acc[t][k]);
      }
    }
    __local float* m = M + p * WG_MS + tg * WG_TG * WG_COUTP + co;
    #pragma unroll
    for (int t = 0; t < WG_TG; ++t)
      #pragma unroll
      for (int k = 0; k < WG_NCV; ++k) WG_ST(GVT, __local, m + t * WG_COUTP + k * WG_VEC, acc[t][k]);
  }
  barrier(CLK_LOCAL_MEM_FENCE);

  // 3. Output transform, vectors over output channels, ReLU, store inside the image.
  const int cov = WG_COUT / WG_OVEC;
  for (int u = lid; u < WG_TB * cov; u += lsz) {
    const int t = u / cov, co = (u % cov) * WG_OVEC;
    const int tile = firstTile + t;
    if (tile >= tileCount) continue;
    const int img = tile / (tilesH * tilesW), r = tile % (tilesH * tilesW);
    const int oy = (r / tilesW) * WG_M, ox = (r % tilesW) * WG_M;
    __local float* src = M + t * WG_COUTP + co;
    const int plane = co / WG_COUT_PLANE;
    __global float* dst = y + (size_t)(img * WG_YPLANES + plane) * h * w * WG_COUT_PLANE + (co - plane * WG_COUT_PLANE);
    // Rows first (A^T along x): row i's a values give m values, kept in place.
    #pragma unroll
    for (int i = 0; i < WG_A; ++i) {
      OVT s[WG_A], o[WG_M];
      #pragma unroll
      for (int j = 0; j < WG_A; ++j) s[j] = WG_LD(OVT, __local, src + (i * WG_A + j) * WG_MS);
      WG_OUT_1D(OVT, s, o)
      #pragma unroll
      for (int j = 0; j < WG_M; ++j) WG_ST(OVT, __local, src + (i * WG_A + j) * WG_MS, o[j]);
    }
    #pragma unroll
    for (int j = 0; j < WG_M; ++j) {
      OVT s[WG_A], o[WG_M];
      #pragma unroll
      for (int i = 0; i < WG_A; ++i) s[i] = WG_LD(OVT, __local, src + (i * WG_A + j) * WG_MS);
      WG_OUT_1D(OVT, s, o)
      const int xx = ox + j;
      #pragma unroll
      for (int i = 0; i < WG_M; ++i) {
        const int yy = oy + i;
        if (yy < h && xx < w) {
#if WG_RELU
          o[i] = fmax(o[i], (OVT)(0.0f));
#endif
          WG_ST(OVT, __global, dst + (size_t)(yy * w + xx) * WG_COUT_PLANE, o[i]);
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The weight gradient by Winograd. The forward y_t = A^T [U . V_t] A is linear in U, so
//   dU[p][ci][co] = sum_t V[p][t][ci] Z[p][t][co],   Z_t = A dy_t A^T (a x a from the m x m dy tile,
//   zero outside the image),   dw = G^T dU G  per (ci, co).
// winograd_weight_grad: a work-group is one split of the tiles (splitTiles consecutive ones),
// walked in chunks of WG_TB: per chunk the input transform (as the forward's) into V and dy's
// transform into Z, both in local memory, then the P GEMMs' reduction over the chunk's tiles, a
// unit (p, WG_CB input channels, WG_NCV output-channel vectors) adding its WG_CB x WG_NCV vector
// accumulators into partial[split][p][WG_CINP][WG_COUTP] (zeroed by the first chunk: the split
// owns that slice). winograd_weight_grad_reduce sums the splits and applies G^T . G.
//   x [N][H][W][WG_CIN] (WG_XPLANES > 1: stacked maps, as the forward), dy [N][H][W][WG_COUT]
//   WG_CINP  WG_CIN rounded up to WG_CB (V's padding channels are zero)
//   WG_CB    input channels per GEMM unit
#ifdef WG_CB
#define WG_ZS (WG_TB * WG_COUTP + 16)
#define WG_VWS (WG_TB * WG_CINP + 16)

#if WG_M == 2
// A (4 x 2) applied to a column of 2 dy values: 4 transformed values.
#define WG_DY_1D(s, o) \
  {                    \
    o[0] = s[0];       \
    o[1] = s[0] + s[1]; \
    o[2] = s[0] - s[1]; \
    o[3] = -s[1];      \
  }
#else
// A (6 x 4): the rows of A^T's columns.
#define WG_DY_1D(s, o)                                        \
  {                                                           \
    const OVT e1 = s[0] + s[2], o1 = s[1] + s[3];             \
    const OVT e2 = s[0] + 4.0f * s[2], o2 = 2.0f * s[1] + 8.0f * s[3]; \
    o[0] = s[0];                                              \
    o[1] = e1 + o1;                                           \
    o[2] = e1 - o1;                                           \
    o[3] = e2 + o2;                                           \
    o[4] = e2 - o2;                                           \
    o[5] = s[3];                                              \
  }
#endif

__kernel void winograd_weight_grad(__global const float* x, __global const float* dy, __global float* partial,
                                   const int n, const int h, const int w, const int splitTiles) {
  __local float V[WG_P * WG_VWS] __attribute__((aligned(64)));  // [p][t][ci]
  __local float Z[WG_P * WG_ZS] __attribute__((aligned(64)));   // [p][t][co]
  const int lid = get_local_id(0), lsz = get_local_size(0);
  const int tilesW = CLPS_DIV_UP(w, WG_M), tilesH = CLPS_DIV_UP(h, WG_M);
  const int tileCount = n * tilesH * tilesW;
  const int split = get_group_id(0);
  const int splitBegin = split * splitTiles, splitEnd = min(tileCount, splitBegin + splitTiles);
  __global float* part = partial + (size_t)split * WG_P * WG_CINP * WG_COUTP;
  // splitEnd is the same for the whole group: the barriers stay in uniform control flow. The host
  // leaves no split empty (each zeroes its slice of partial in its first chunk).
  for (int chunk = splitBegin; chunk < splitEnd; chunk += WG_TB) {
    barrier(CLK_LOCAL_MEM_FENCE);  // the previous chunk's GEMMs are done with V and Z
    // 1a. Input transform (the forward's), tiles past the split zero.
    const int civ = WG_CIN / WG_IVEC;
    for (int u = lid; u < WG_TB * civ; u += lsz) {
      const int t = u / civ, ci = (u % civ) * WG_IVEC;
      const int tile = chunk + t;
      const int img = tile / (tilesH * tilesW), r = tile % (tilesH * tilesW);
      const int y0 = (r / tilesW) * WG_M - 1, xs = (r % tilesW) * WG_M - 1;
#if WG_XPLANES > 1
      const int plane = ci / WG_C1;
      __global const float* src = x + (size_t)(img * WG_XPLANES + plane) * h * w * WG_C1 + (ci - plane * WG_C1);
      const int stride = WG_C1;
#else
      __global const float* src = x + ci + (size_t)img * h * w * WG_CIN;
      const int stride = WG_CIN;
#endif
      __local float* dst = V + t * WG_CINP + ci;
      #pragma unroll
      for (int j = 0; j < WG_A; ++j) {
        IVT d[WG_A];
        const int xx = xs + j;
        #pragma unroll
        for (int i = 0; i < WG_A; ++i) {
          const int yy = y0 + i;
          const bool inside = tile < splitEnd && yy >= 0 && yy < h && xx >= 0 && xx < w;
          d[i] = inside ? WG_LD(IVT, __global, src + (size_t)(yy * w + xx) * stride) : (IVT)(0.0f);
        }
        WG_IN_1D(IVT, d)
        #pragma unroll
        for (int i = 0; i < WG_A; ++i) WG_ST(IVT, __local, dst + (i * WG_A + j) * WG_VWS, d[i]);
      }
      #pragma unroll
      for (int i = 0; i < WG_A; ++i) {
        IVT d[WG_A];
        #pragma unroll
        for (int j = 0; j < WG_A; ++j) d[j] = WG_LD(IVT, __local, dst + (i * WG_A + j) * WG_VWS);
        WG_IN_1D(IVT, d)
        #pragma unroll
        for (int j = 0; j < WG_A; ++j) WG_ST(IVT, __local, dst + (i * WG_A + j) * WG_VWS, d[j]);
      }
    }
#if WG_CINP > WG_CIN
    for (int u = lid; u < WG_P * WG_TB * (WG_CINP - WG_CIN); u += lsz) {
      const int c = u % (WG_CINP - WG_CIN), t = (u / (WG_CINP - WG_CIN)) % WG_TB, p = u / ((WG_CINP - WG_CIN) * WG_TB);
      V[p * WG_VWS + t * WG_CINP + WG_CIN + c] = 0.0f;
    }
#endif
    // 1b. dy's transform Z = A dy A^T, vectors over output channels; tiles past the split and
    // pixels past the image zero.
    const int cov = WG_COUT / WG_OVEC;
    for (int u = lid; u < WG_TB * cov; u += lsz) {
      const int t = u / cov, co = (u % cov) * WG_OVEC;
      const int tile = chunk + t;
      const int img = tile / (tilesH * tilesW), r = tile % (tilesH * tilesW);
      const int oy = (r / tilesW) * WG_M, ox = (r % tilesW) * WG_M;
      __global const float* src = dy + (size_t)img * h * w * WG_COUT + co;
      __local float* dst = Z + t * WG_COUTP + co;
      // Columns first (A along y): column j's m values give a, kept in Z's rows i, column j < m.
      #pragma unroll
      for (int j = 0; j < WG_M; ++j) {
        OVT s[WG_M], o[WG_A];
        const int xx = ox + j;
        #pragma unroll
        for (int i = 0; i < WG_M; ++i) {
          const int yy = oy + i;
          const bool inside = tile < splitEnd && yy < h && xx < w;
          s[i] = inside ? WG_LD(OVT, __global, src + (size_t)(yy * w + xx) * WG_COUT) : (OVT)(0.0f);
        }
        WG_DY_1D(s, o)
        #pragma unroll
        for (int i = 0; i < WG_A; ++i) WG_ST(OVT, __local, dst + (i * WG_A + j) * WG_ZS, o[i]);
      }
      // Rows (A along x): row i's m values give its a.
      #pragma unroll
      for (int i = 0; i < WG_A; ++i) {
        OVT s[WG_M], o[WG_A];
        #pragma unroll
        for (int j = 0; j < WG_M; ++j) s[j] = WG_LD(OVT, __local, dst + (i * WG_A + j) * WG_ZS);
        WG_DY_1D(s, o)
        #pragma unroll
        for (int j = 0; j < WG_A; ++j) WG_ST(OVT, __local, dst + (i * WG_A + j) * WG_ZS, o[j]);
      }
    }
#if WG_COUTP > WG_COUT
    for (int u = lid; u < WG_P * WG_TB * (WG_COUTP - WG_COUT); u += lsz) {
      const int c = u % (WG_COUTP - WG_COUT), t = (u / (WG_COUTP - WG_COUT)) % WG_TB,
                p = u / ((WG_COUTP - WG_COUT) * WG_TB);
      Z[p * WG_ZS + t * WG_COUTP + WG_COUT + c] = 0.0f;
    }
#endif
    barrier(CLK_LOCAL_MEM_FENCE);

    // 2. dU[p] += V[p]^T Z[p] over the chunk's tiles: a unit is (p, WG_CB input channels,
    // WG_NCV output-channel vectors); Z loaded as vectors, V broadcast.
    const int cib = WG_CINP / WG_CB, cob = WG_COUTP / (WG_VEC * WG_NCV);
    const bool first = chunk == splitBegin;
    for (int u = lid; u < WG_P * cib * cob; u += lsz) {
      const int co = (u % cob) * (WG_VEC * WG_NCV), ci = ((u / cob) % cib) * WG_CB, p = u / (cob * cib);
      __global float* dst = part + ((size_t)p * WG_CINP + ci) * WG_COUTP + co;
      GVT acc[WG_CB][WG_NCV];
      #pragma unroll
      for (int i = 0; i < WG_CB; ++i)
        #pragma unroll
        for (int k = 0; k < WG_NCV; ++k)
          acc[i][k] = first ? (GVT)(0.0f) : WG_LD(GVT, __global, dst + i * WG_COUTP + k * WG_VEC);
      __local const float* v = V + p * WG_VWS + ci;
      __local const float* z = Z + p * WG_ZS + co;
      for (int t = 0; t < WG_TB; ++t) {
        GVT zv[WG_NCV];
        #pragma unroll
        for (int k = 0; k < WG_NCV; ++k) zv[k] = WG_LD(GVT, __local, z + t * WG_COUTP + k * WG_VEC);
        #pragma unroll
        for (int i = 0; i < WG_CB; ++i) {
          const float a = v[t * WG_CINP + i];
          #pragma unroll
          for (int k = 0; k < WG_NCV; ++k) acc[i][k] = fma((GVT)(a), zv[k], acc[i][k]);
        }
      }
      #pragma unroll
      for (int i = 0; i < WG_CB; ++i)
        #pragma unroll
        for (int k = 0; k < WG_NCV; ++k) WG_ST(GVT, __global, dst + i * WG_COUTP + k * WG_VEC, acc[i][k]);
    }
  }
}

// dw[ky][kx][ci][co] = (G^T (sum_s partial[s]) G)[ky][kx], one work-item per (ci, co); overwrites dw.
__kernel void winograd_weight_grad_reduce(__global const float* partial, __global float* dw, const int splits) {
  const int id = get_global_id(0);
  if (id >= WG_CIN * WG_COUT) return;
  const int ci = id / WG_COUT, co = id % WG_COUT;
  float d[WG_A][WG_A];
  #pragma unroll
  for (int i = 0; i < WG_A; ++i)
    #pragma unroll
    for (int j = 0; j < WG_A; ++j) {
      __global const float* p = partial + ((size_t)(i * WG_A + j) * WG_CINP + ci) * WG_COUTP + co;
      float s = 0.0f;
      for (int k = 0; k < splits; ++k) s += p[(size_t)k * WG_P * WG_CINP * WG_COUTP];
      d[i][j] = s;
    }
  float t[3][WG_A];  // G^T d
  #pragma unroll
  for (int ky = 0; ky < 3; ++ky)
    #pragma unroll
    for (int j = 0; j < WG_A; ++j) {
      float s = 0.0f;
      #pragma unroll
      for (int i = 0; i < WG_A; ++i) s += kWinogradG[i][ky] * d[i][j];
      t[ky][j] = s;
    }
  #pragma unroll
  for (int ky = 0; ky < 3; ++ky)
    #pragma unroll
    for (int kx = 0; kx < 3; ++kx) {
      float s = 0.0f;
      #pragma unroll
      for (int j = 0; j < WG_A; ++j) s += t[ky][j] * kWinogradG[j][kx];
      dw[((ky * 3 + kx) * WG_CIN + ci) * WG_COUT + co] = s;
    }
}
#endif
