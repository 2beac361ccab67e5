// Channel concatenation of two channel-last tensors with the same N, H, W:
//   a [N][H][W][Ca] (the decoder's upsampled tensor) and b [N][H][W][Cb] (the skip tensor)
//   -> y [N][H][W][Ca + Cb], a's channels first, then b's.
// Backward splits dy into da (overwritten) and db (overwritten, or added to when accumulate != 0:
// the skip tensor also receives gradient from the next encoder level).
//
// Launch geometry (both kernels): 1-D, one work-item per pixel (global N*H*W rounded up to the
// local size, guarded), looping over the channels in vectors of CONCAT_VW floats.
//
// Macros: CONCAT_VW (1, 2, 4, 8 or 16; must divide Ca and Cb; the host picks the largest that does).
#ifndef CONCAT_VW
#define CONCAT_VW 1
#endif

#if CONCAT_VW == 1
typedef float vfloat;
#define VLOAD(i, p) ((p)[i])
#define VSTORE(v, i, p) ((p)[i] = (v))
#else
typedef CLPS_CAT(float, CONCAT_VW) vfloat;
#define VLOAD(i, p) CLPS_CAT(vload, CONCAT_VW)(i, p)
#define VSTORE(v, i, p) CLPS_CAT(vstore, CONCAT_VW)(v, i, p)
#endif

__kernel void concat_channels_forward(__global const float* a, __global const float* b, __global float* y,
                                      const int pixels, const int ca, const int cb) {
  const int p = (int)get_global_id(0);
  if (p >= pixels) return;
  const int av = ca / CONCAT_VW, bv = cb / CONCAT_VW, yv = av + bv;
  for (int k = 0; k < av; ++k) VSTORE(VLOAD(p * av + k, a), p * yv + k, y);
  for (int k = 0; k < bv; ++k) VSTORE(VLOAD(p * bv + k, b), p * yv + av + k, y);
}

__kernel void concat_channels_backward(__global const float* dy, __global float* da, __global float* db,
                                       const int pixels, const int ca, const int cb, const int accumulateSkip) {
  const int p = (int)get_global_id(0);
  if (p >= pixels) return;
  const int av = ca / CONCAT_VW, bv = cb / CONCAT_VW, yv = av + bv;
  for (int k = 0; k < av; ++k) VSTORE(VLOAD(p * yv + k, dy), p * av + k, da);
  if (accumulateSkip) {
    for (int k = 0; k < bv; ++k) VSTORE(VLOAD(p * bv + k, db) + VLOAD(p * yv + av + k, dy), p * bv + k, db);
  } else {
    for (int k = 0; k < bv; ++k) VSTORE(VLOAD(p * yv + av + k, dy), p * bv + k, db);
  }
}
