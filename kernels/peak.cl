// Machine-peak probes for clps-bench peak. The later kernel benchmarks express their speed as a
// fraction of what these measure in the same run.
//
// fma_peak: each work-item runs `iters` rounds of 12 independent float16 FMA chains (12 chains of
// 4-cycle latency cover two FMA ports), 2 * 16 * 12 * iters FLOP per work-item. Explicit float16
// vectors: PoCL maps them onto AVX-512 registers; on GPUs they unroll into scalar FMAs.
// Launch: 1-D, any global size; out[global id] receives a checksum so nothing is optimised away.
__kernel void fma_peak(__global float* out, const int iters, const float mul, const float add) {
  const size_t gid = get_global_id(0);
  const float16 m = (float16)(mul);
  const float16 c = (float16)(add);
  float16 a0 = (float16)(0.001f * (float)(gid & 7));
  float16 a1 = a0 + 0.01f, a2 = a0 + 0.02f, a3 = a0 + 0.03f, a4 = a0 + 0.04f, a5 = a0 + 0.05f;
  float16 a6 = a0 + 0.06f, a7 = a0 + 0.07f, a8 = a0 + 0.08f, a9 = a0 + 0.09f, a10 = a0 + 0.10f, a11 = a0 + 0.11f;
  for (int i = 0; i < iters; ++i) {
    a0 = fma(a0, m, c); a1 = fma(a1, m, c); a2 = fma(a2, m, c); a3 = fma(a3, m, c);
    a4 = fma(a4, m, c); a5 = fma(a5, m, c); a6 = fma(a6, m, c); a7 = fma(a7, m, c);
    a8 = fma(a8, m, c); a9 = fma(a9, m, c); a10 = fma(a10, m, c); a11 = fma(a11, m, c);
  }
  const float16 s = ((a0 + a1) + (a2 + a3)) + ((a4 + a5) + (a6 + a7)) + ((a8 + a9) + (a10 + a11));
  const float8 s8 = s.lo + s.hi;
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
