// Max-pool 2x2, stride 2, over [N][H][W][C] (channel-last) -> [N][H/2][W/2][C].
//
// Odd H or W: the output is floor(H/2) x floor(W/2) (TF/Keras 'valid' pooling); the last input row
// or column is not looked at, and its gradient is zero.
// Ties: the first element in row-major window order wins ((0,0), (0,1), (1,0), (1,1)): a later
// element replaces the running maximum only when strictly greater. Forward and backward use the
// same comparisons, so the gradient goes to the element the forward pass returned.
// The backward pass recomputes the argmax from the forward input X instead of storing it: no state
// between the two passes, and X is kept for the decoder's skip connection anyway.
//
// Launch geometry (both kernels): 1-D, one work-item per window of the grid ceil(H/2) x ceil(W/2)
// per sample (global N * ceil(H/2) * ceil(W/2), rounded up to the local size, guarded); each
// work-item loops over the C channels in vectors of POOL_VW floats. The backward work-items of the
// odd last row/column only clear (or, accumulating, leave) their dX cells.
//
// Macros: POOL_VW (1, 2, 4, 8 or 16; must divide C; the host picks the largest that does).
#ifndef POOL_VW
#define POOL_VW 1
#endif

#if POOL_VW == 1
typedef float vfloat;
typedef int vint;
#define VLOAD(i, p) ((p)[i])
#define VSTORE(v, i, p) ((p)[i] = (v))
#else
typedef CLPS_CAT(float, POOL_VW) vfloat;
typedef CLPS_CAT(int, POOL_VW) vint;
#define VLOAD(i, p) CLPS_CAT(vload, POOL_VW)(i, p)
#define VSTORE(v, i, p) CLPS_CAT(vstore, POOL_VW)(v, i, p)
#endif

// y[n][oy][ox][c] = max over the window at (2oy, 2ox).
__kernel void maxpool2x2_forward(__global const float* x, __global float* y, const int n, const int h, const int w,
                                 const int c) {
  const int ho = h / 2, wo = w / 2;
  const int gid = (int)get_global_id(0);
  if (gid >= n * ho * wo) return;
  const int ox = gid % wo, oy = (gid / wo) % ho, s = gid / (wo * ho);
  const int cv = c / POOL_VW;
  // Window element offsets, in vectors.
  const int i00 = ((s * h + 2 * oy) * w + 2 * ox) * cv;
  const int i01 = i00 + cv, i10 = i00 + w * cv, i11 = i10 + cv;
  const int o = gid * cv;
  for (int k = 0; k < cv; ++k) {
    vfloat m = VLOAD(i00 + k, x);
    m = select(m, VLOAD(i01 + k, x), isgreater(VLOAD(i01 + k, x), m));
    m = select(m, VLOAD(i10 + k, x), isgreater(VLOAD(i10 + k, x), m));
    m = select(m, VLOAD(i11 + k, x), isgreater(VLOAD(i11 + k, x), m));
    VSTORE(m, o + k, y);
  }
}

// dx = dy routed to the argmax of each window (0 elsewhere); accumulate != 0 adds to dx instead of
// overwriting it (the skip tensors also receive gradient from the decoder's concatenation).
__kernel void maxpool2x2_backward(__global const float* x, __global const float* dy, __global float* dx, const int n,
                                  const int h, const int w, const int c, const int accumulate) {
  const int ho = h / 2, wo = w / 2;
  const int hc = (h + 1) / 2, wc = (w + 1) / 2;  // windows including the odd tail
  const int gid = (int)get_global_id(0);
  if (gid >= n * hc * wc) return;
  const int ox = gid % wc, oy = (gid / wc) % hc, s = gid / (wc * hc);
  const int cv = c / POOL_VW;
  const int i00 = ((s * h + 2 * oy) * w + 2 * ox) * cv;
  if (oy >= ho || ox >= wo) {  // odd tail: the cells of this partial window get no gradient
    if (accumulate) return;
    const vfloat zero = (vfloat)(0.0f);
    const bool hasRight = 2 * ox + 1 < w, hasBelow = 2 * oy + 1 < h;
    for (int k = 0; k < cv; ++k) {
      VSTORE(zero, i00 + k, dx);
      if (hasRight) VSTORE(zero, i00 + cv + k, dx);
      if (hasBelow) VSTORE(zero, i00 + w * cv + k, dx);
      if (hasRight && hasBelow) VSTORE(zero, i00 + w * cv + cv + k, dx);
    }
    return;
  }
  const int i01 = i00 + cv, i10 = i00 + w * cv, i11 = i10 + cv;
  const int o = (((s * ho) + oy) * wo + ox) * cv;
  const vfloat zero = (vfloat)(0.0f);
  for (int k = 0; k < cv; ++k) {
    const vfloat x00 = VLOAD(i00 + k, x), x01 = VLOAD(i01 + k, x), x10 = VLOAD(i10 + k, x), x11 = VLOAD(i11 + k, x);
    // Which element won: 0, 1, 2, 3 in row-major order, first one on ties.
    vfloat m = x00;
    vint arg = (vint)(0);
    vint t = isgreater(x01, m);
    m = select(m, x01, t);
    arg = select(arg, (vint)(1), t);
    t = isgreater(x10, m);
    m = select(m, x10, t);
    arg = select(arg, (vint)(2), t);
    t = isgreater(x11, m);
    arg = select(arg, (vint)(3), t);
    const vfloat g = VLOAD(o + k, dy);
    vfloat d00 = select(zero, g, arg == (vint)(0)), d01 = select(zero, g, arg == (vint)(1));
    vfloat d10 = select(zero, g, arg == (vint)(2)), d11 = select(zero, g, arg == (vint)(3));
    if (accumulate) {
      d00 += VLOAD(i00 + k, dx);
      d01 += VLOAD(i01 + k, dx);
      d10 += VLOAD(i10 + k, dx);
      d11 += VLOAD(i11 + k, dx);
    }
    VSTORE(d00, i00 + k, dx);
    VSTORE(d01, i01 + k, dx);
    VSTORE(d10, i10 + k, dx);
    VSTORE(d11, i11 + k, dx);
  }
}
