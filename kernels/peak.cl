// Machine-peak probes for clps-bench peak. The later kernel benchmarks express their speed as a
// fraction of what these measure in the same run.
//
// fma_peak: each work-item runs `iters` rounds of 12 independent PEAK_VEC-lane FMA chains (12
// chains of 4-cycle latency cover two FMA ports), 2 * PEAK_VEC * 12 * iters FLOP per work-item.
// PEAK_VEC is the CPU's native float width (the host sets it): 16 lanes on AVX-512; on AVX2, where a
// float16 takes two registers, 12 float16 chains need 24 of the 16 and spill (the probe then read
// 81-115 GFLOP/s on a 2-core Zen 3 and the U-Net's kernels "exceeded" it). On GPUs the vectors
// unroll into scalar FMAs.
// Launch: 1-D, any global size; out[global id] receives a checksum so nothing is optimised away.
#ifndef PEAK_VEC
#define PEAK_VEC 16
#endif
#define peakV CLPS_CAT(float, PEAK_VEC)
__kernel void fma_peak(__global float* out, const int iters, const float mul, const float add) {
  const size_t gid = get_global_id(0);
  const peakV m = (peakV)(mul);
  const peakV c = (peakV)(add);
  peakV a0 = (peakV)(0.001f * (float)(gid & 7));
  peakV a1 = a0 + 0.01f, a2 = a0 + 0.02f, a3 = a0 + 0.03f, a4 = a0 + 0.04f, a5 = a0 + 0.05f;
  peakV a6 = a0 + 0.06f, a7 = a0 + 0.07f, a8 = a0 + 0.08f, a9 = a0 + 0.09f, a10 = a0 + 0.10f, a11 = a0 + 0.11f;
  for (int i = 0; i < iters; ++i) {
    a0 = fma(a0, m, c); a1 = fma(a1, m, c); a2 = fma(a2, m, c); a3 = fma(a3, m, c);
    a4 = fma(a4, m, c); a5 = fma(a5, m, c); a6 = fma(a6, m, c); a7 = fma(a7, m, c);
    a8 = fma(a8, m, c); a9 = fma(a9, m, c); a10 = fma(a10, m, c); a11 = fma(a11, m, c);
  }
  const peakV s = ((a0 + a1) + (a2 + a3)) + ((a4 + a5) + (a6 + a7)) + ((a8 + a9) + (a10 + a11));
#if PEAK_VEC == 16
  const float8 s8 = s.lo + s.hi;
#else
  const float8 s8 = s;
#endif
  const float4 s4 = s8.lo + s8.hi;
  out[gid] = (s4.x + s4.y) + (s4.z + s4.w);
}

// triad: dst = a + scale * b over n16 float16 elements (3 x 64 bytes moved per element).
__kernel void triad(__global float* dst, __global const float* a, __global const float* b, const float scale,
                    const int n16) {
  const int i = (int)get_global_id(0);
  if (i >= n16) return;
  vstore16(vload16(i, a) + scale * vload16(i, b), i, dst);
}

// copy: dst = src over n16 float16 elements (2 x 64 bytes moved per element).
__kernel void copy(__global float* dst, __global const float* src, const int n16) {
  const int i = (int)get_global_id(0);
  if (i >= n16) return;
  vstore16(vload16(i, src), i, dst);
}
