// dst += alpha * src over a flat float buffer of `count` elements: sums gradients that reach one
// tensor along two paths. dst must not alias src.
// Launch geometry: 1-D, one work-item per 16 consecutive elements (global ceil(count/16) rounded
// up to the local size, guarded); the last work-item handles a partial tail with scalar code.
// Macros: none.

__kernel void axpy(__global float* dst, __global const float* src, const float alpha, const int count) {
  const int i = (int)get_global_id(0);
  const int base = i * 16;
  if (base >= count) return;
  if (base + 16 <= count) {
    vstore16(fma((float16)(alpha), vload16(i, src), vload16(i, dst)), i, dst);
  } else {
    for (int j = base; j < count; ++j) dst[j] = fma(alpha, src[j], dst[j]);
  }
}
