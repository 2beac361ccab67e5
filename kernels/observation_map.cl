// Observation maps (docs/method.md; scalar reference: src/ps/observation_map.cpp).
//
// Inputs (uploaded once per object by clps::ps::DeviceObservationMaps):
//   values  [H][W][L] float  every light's grey value / intensity, pixel-major (one pixel's L
//                            lights contiguous: a map gathers them, its 16 bicubic taps too)
//   mask    [H][W]    uchar  non-zero inside the object
//   light   [A]       int    the active lights (indices into L), in map-writing order
//   cells   [A]       int    their map cell v * OBS_W + u after rotating the light directions
//                            (computed on the host: clps::ps::lightCells)
// Rotation of the sampling grid by (c, s) = (cos t, sin t): offset (dc, dr) samples the image at
//   column x + c * dc - s * dr, row y + s * dc + c * dr, bicubically (Keys, a = -0.5, taps clamped
//   to the border); at an exactly integral position the pixel itself. The nearest pixel must be
//   inside the image and the mask, else the map is zero. Every map is zeroed, then the active
//   lights are written in order: on a collision the last light wins (as the reference).
//
// obs_patches: out [N][OBS_B][OBS_B][OBS_W][OBS_W] (docs/kernels.md), neighbour (i, k) of sample n
//   has offset (dc, dr) = (k - OBS_B/2, i - OBS_B/2) around centre[n] = (row, col).
//   Launch: 1-D, one work-item per map, global >= N * OBS_B * OBS_B (guarded), local size from the device table (observation_map.local).
// obs_tile: out [tileH][tileW][OBS_W][OBS_W], map (ty, tx) = image pixel (y0 + ty, x0 + tx) of the
//   image rotated about (rowC, colC): offset (dc, dr) = (x0 + tx - colC, y0 + ty - rowC) from it.
//   Launch: 1-D, one work-item per map, global >= tileH * tileW (guarded), local size from the device table (observation_map.local).
//
// Macros: OBS_W (map side, default 48), OBS_B (patch side, default 5).
#ifndef OBS_W
#define OBS_W 48
#endif
#ifndef OBS_B
#define OBS_B 5
#endif
#define OBS_CELLS (OBS_W * OBS_W)

// Keys' cubic weights for taps at -1, 0, 1, 2 around fraction f.
inline float4 cubic_weights(const float f) {
  const float a = -0.5f;
  const float x0 = 1.0f + f, x1 = f, x2 = 1.0f - f, x3 = 2.0f - f;
  float4 w;
  w.x = ((a * x0 - 5.0f * a) * x0 + 8.0f * a) * x0 - 4.0f * a;
  w.y = ((a + 2.0f) * x1 - (a + 3.0f)) * x1 * x1 + 1.0f;
  w.z = ((a + 2.0f) * x2 - (a + 3.0f)) * x2 * x2 + 1.0f;
  w.w = ((a * x3 - 5.0f * a) * x3 + 8.0f * a) * x3 - 4.0f * a;
  return w;
}

inline void zero_map(__global float* map) {
  const float16 z = (float16)(0.0f);
  for (int i = 0; i < OBS_CELLS / 16; ++i) vstore16(z, i, map);
  for (int i = (OBS_CELLS / 16) * 16; i < OBS_CELLS; ++i) map[i] = 0.0f;
}

// Writes the map of image position (col, row) into `map`.
inline void write_map(__global float* map, const float col, const float row, __global const float* values,
                      __global const uchar* mask, const int H, const int W, const int L, __global const int* light,
                      __global const int* cells, const int A) {
  zero_map(map);
  const int nr = (int)round(row), nc = (int)round(col);
  if (nr < 0 || nr >= H || nc < 0 || nc >= W || mask[nr * W + nc] == 0) return;
  const float r0 = floor(row), c0 = floor(col);
  const float fr = row - r0, fc = col - c0;
  if (fr == 0.0f && fc == 0.0f) {
    __global const float* px = values + ((size_t)nr * W + nc) * L;
    for (int s = 0; s < A; ++s) map[cells[s]] = px[light[s]];
    return;
  }
  const float4 wr = cubic_weights(fr), wc = cubic_weights(fc);
  const float wrs[4] = {wr.x, wr.y, wr.z, wr.w};
  const float wcs[4] = {wc.x, wc.y, wc.z, wc.w};
  size_t tap[16];
  float weight[16];
  for (int a = 0; a < 4; ++a) {
    const int rr = clamp((int)r0 - 1 + a, 0, H - 1);
    for (int b = 0; b < 4; ++b) {
      const int cc = clamp((int)c0 - 1 + b, 0, W - 1);
      tap[4 * a + b] = ((size_t)rr * W + cc) * L;
      weight[4 * a + b] = wrs[a] * wcs[b];
    }
  }
  for (int s = 0; s < A; ++s) {
    const int j = light[s];
    float sum = 0.0f;
    for (int t = 0; t < 16; ++t) sum = fma(weight[t], values[tap[t] + j], sum);
    map[cells[s]] = sum;
  }
}

__kernel void obs_patches(__global float* out, __global const float* values, __global const uchar* mask, const int H,
                          const int W, const int L, __global const int* light, __global const int* cells, const int A,
                          __global const int2* centre, const int N, const float c, const float s) {
  const int m = (int)get_global_id(0);
  if (m >= N * OBS_B * OBS_B) return;
  const int n = m / (OBS_B * OBS_B), ik = m % (OBS_B * OBS_B);
  const float dr = (float)(ik / OBS_B - OBS_B / 2), dc = (float)(ik % OBS_B - OBS_B / 2);
  const int2 p = centre[n];  // (row, col)
  const float col = (float)p.y + (c * dc - s * dr);
  const float row = (float)p.x + (s * dc + c * dr);
  write_map(out + (size_t)m * OBS_CELLS, col, row, values, mask, H, W, L, light, cells, A);
}

__kernel void obs_tile(__global float* out, __global const float* values, __global const uchar* mask, const int H,
                       const int W, const int L, __global const int* light, __global const int* cells, const int A,
                       const int y0, const int x0, const int tileH, const int tileW, const float rowC,
                       const float colC, const float c, const float s) {
  const int m = (int)get_global_id(0);
  if (m >= tileH * tileW) return;
  const float dr = (float)(y0 + m / tileW) - rowC, dc = (float)(x0 + m % tileW) - colC;
  const float col = colC + (c * dc - s * dr);
  const float row = rowC + (s * dc + c * dr);
  write_map(out + (size_t)m * OBS_CELLS, col, row, values, mask, H, W, L, light, cells, A);
}
