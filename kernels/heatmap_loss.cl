// Heat-map target, MSE loss and decoding (docs/method.md "Heat-map target and decoding").
//
// Layouts: heat-maps [N][w][w] (row y = the v axis, column x = the u axis); normals [N][3] (x, y, z).
// Target of normal n: u = (n_x + 1)(w - 1)/2, v = (n_y + 1)(w - 1)/2 (unrounded),
//   T(y, x) = scale * exp(-((x - u)^2 + (y - v)^2) / (2 sigma^2)) / (2 pi sigma^2),
// scale = 100, sigma = 2 in the model.
// Loss = mean over the N*w*w cells of (pred - T)^2; its gradient 2 (pred - T) / (N w w).
// The loss is reduced on the device in two deterministic passes (no atomics): heatmap_mse_grad
// writes one partial sum per map row, heatmap_mse_reduce sums them in one work-group.
//
// Launch geometry:
//   heatmap_target, heatmap_mse_grad: 1-D, one work-item per map row (global N*w rounded up to the
//     local size, guarded), looping over the w cells of the row in float16 chunks.
//   heatmap_mse_reduce: exactly one work-group of LOSS_WG work-items (global = local = LOSS_WG).
//   heatmap_decode: 1-D, one work-item per map (global N rounded up, guarded).
// Macros: LOSS_WG (power of two, the reduction's work-group size).
#ifndef LOSS_WG
#define LOSS_WG 64
#endif

#define HEATMAP_PI 3.14159265358979323846f

// The Gaussian is separable: T(y, x) = peak * gx(x) * gy(y), gx(x) = exp(-(x - u)^2 / (2 sigma^2)).
// Rows are processed 16 cells at a time (explicit float16: PoCL then vectorises exp), the tail of
// a row (w not a multiple of 16) with scalar code.
inline float gauss1(const float d, const float inv2s2) { return exp(-d * d * inv2s2); }
inline float16 gauss16(const float16 d, const float inv2s2) { return exp(-d * d * inv2s2); }

#define HEATMAP_ROW_SETUP                                                                              \
  const int s = row / w, y = row % w;                                                                  \
  const float halfExtent = 0.5f * (float)(w - 1);                                                      \
  const float u = (normals[3 * s] + 1.0f) * halfExtent, v = (normals[3 * s + 1] + 1.0f) * halfExtent;  \
  const float inv2s2 = 1.0f / (2.0f * sigma * sigma);                                                  \
  const float rowPeak = scale / (2.0f * HEATMAP_PI * sigma * sigma) * gauss1((float)y - v, inv2s2);    \
  const float16 lane = (float16)(0.0f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f, 7.0f, 8.0f, 9.0f, 10.0f,     \
                                 11.0f, 12.0f, 13.0f, 14.0f, 15.0f)

__kernel void heatmap_target(__global const float* normals, __global float* target, const int n, const int w,
                             const float sigma, const float scale) {
  const int row = (int)get_global_id(0);
  if (row >= n * w) return;
  HEATMAP_ROW_SETUP;
  __global float* t = target + (size_t)row * w;
  int x = 0;
  for (; x + 16 <= w; x += 16) vstore16(rowPeak * gauss16(lane + ((float)x - u), inv2s2), 0, t + x);
  for (; x < w; ++x) t[x] = rowPeak * gauss1((float)x - u, inv2s2);
}

// grad = 2 (pred - T) / (N w w); partial[row] = sum over the row of (pred - T)^2.
__kernel void heatmap_mse_grad(__global const float* pred, __global const float* normals, __global float* grad,
                               __global float* partial, const int n, const int w, const float sigma,
                               const float scale) {
  const int row = (int)get_global_id(0);
  if (row >= n * w) return;
  HEATMAP_ROW_SETUP;
  const float gscale = 2.0f / ((float)n * (float)w * (float)w);
  __global const float* p = pred + (size_t)row * w;
  __global float* g = grad + (size_t)row * w;
  float16 sum16 = (float16)(0.0f);
  int x = 0;
  for (; x + 16 <= w; x += 16) {
    const float16 d = vload16(0, p + x) - rowPeak * gauss16(lane + ((float)x - u), inv2s2);
    vstore16(gscale * d, 0, g + x);
    sum16 += d * d;
  }
  float sum = 0.0f;
  for (; x < w; ++x) {
    const float d = p[x] - rowPeak * gauss1((float)x - u, inv2s2);
    g[x] = gscale * d;
    sum += d * d;
  }
  const float8 s8 = sum16.lo + sum16.hi;
  const float4 s4 = s8.lo + s8.hi;
  partial[row] = sum + ((s4.x + s4.y) + (s4.z + s4.w));
}

// loss[0] = (sum of partial[0 .. rows)) * invCount.
__kernel void heatmap_mse_reduce(__global const float* partial, __global float* loss, const int rows,
                                 const float invCount) {
  __local float scratch[LOSS_WG];
  const int l = (int)get_local_id(0);
  float sum = 0.0f;
  for (int i = l; i < rows; i += LOSS_WG) sum += partial[i];
  scratch[l] = sum;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (int stride = LOSS_WG / 2; stride > 0; stride /= 2) {
    if (l < stride) scratch[l] += scratch[l + stride];
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  if (l == 0) loss[0] = scratch[0] * invCount;
}

// Heat-map -> unit normal: the argmax cell (first in row-major order on ties) and the 5x5 window
// around it, values reflected at the map border (cell -k reads cell k, cell w-1+k reads cell
// w-1-k) and negative values counted as 0, give the sub-cell (u, v); n_x = 2u/(w-1) - 1,
// n_y = 2v/(w-1) - 1, n_z = sqrt(max(0, 1 - n_x^2 - n_y^2)), normalised. Needs w >= 3.
//   method 0 (the paper's): the window's centre of mass (the argmax cell itself when it holds no
//     positive mass). Biased towards the argmax cell: it truncates the Gaussian.
//   method 1: per axis, the vertex of the parabola through the logarithms of the window's three
//     central column (row) sums, m[-1], m[0], m[1]: exact for a sampled Gaussian (its column sums
//     are Gaussian in x), offset clamped to [-1, 1]; that axis falls back to the centre of mass
//     at the map border or where a sum is not positive or the parabola does not open downwards.
// abs() rather than `p < 0 ? -p : p`: LLVM turns that select into the intrinsic llvm.abs.i32,
// which Oclgrind cannot run; the built-in is the same single instruction on PoCL.
inline int reflect_index(int p, const int w) {
  p = (int)abs(p);
  if (p > w - 1) p = 2 * (w - 1) - p;
  return p;
}

// The log-parabola vertex offset of three positive samples (left, centre, right), or `fallback`.
inline float log_parabola_offset(const float l, const float c, const float r, const float fallback) {
  if (!(l > 0.0f && c > 0.0f && r > 0.0f)) return fallback;
  const float ll = log(l), lc = log(c), lr = log(r), den = ll - 2.0f * lc + lr;
  if (!(den < 0.0f)) return fallback;
  return clamp(0.5f * (ll - lr) / den, -1.0f, 1.0f);
}

__kernel void heatmap_decode(__global const float* maps, __global float* normals, const int n, const int w,
                             const int method) {
  const int s = (int)get_global_id(0);
  if (s >= n) return;
  __global const float* m = maps + (size_t)s * w * w;
  int best = 0;
  float bestValue = m[0], lowest = m[0];
  int finite = isfinite(m[0]);
  for (int i = 1; i < w * w; ++i) {
    const float v = m[i];
    finite &= isfinite(v);
    lowest = fmin(lowest, v);
    if (v > bestValue) bestValue = v, best = i;
  }
  // A non-finite map decodes to NaN, a flat one (no peak) to zero, "no answer"; either would
  // otherwise give the corner cell's normal (-0.707, -0.707, 0) as if it were a result.
  if (!finite || !(bestValue > lowest)) {
    const float v = finite ? 0.0f : NAN;
    normals[3 * s] = normals[3 * s + 1] = normals[3 * s + 2] = v;
    return;
  }
  const int by = best / w, bx = best % w;
  float mass = 0.0f, mu = 0.0f, mv = 0.0f;
  float colSum[3] = {0.0f, 0.0f, 0.0f}, rowSum[3] = {0.0f, 0.0f, 0.0f};  // offsets -1, 0, 1
  for (int dy = -2; dy <= 2; ++dy) {
    const int ry = reflect_index(by + dy, w);
    for (int dx = -2; dx <= 2; ++dx) {
      const float value = fmax(m[ry * w + reflect_index(bx + dx, w)], 0.0f);
      mass += value;
      mu += value * (float)(bx + dx);
      mv += value * (float)(by + dy);
      if (dx >= -1 && dx <= 1) colSum[dx + 1] += value;
      if (dy >= -1 && dy <= 1) rowSum[dy + 1] += value;
    }
  }
  float u = mass > 0.0f ? mu / mass : (float)bx;
  float v = mass > 0.0f ? mv / mass : (float)by;
  if (method == 1) {
    if (bx > 0 && bx < w - 1) u = (float)bx + log_parabola_offset(colSum[0], colSum[1], colSum[2], u - (float)bx);
    if (by > 0 && by < w - 1) v = (float)by + log_parabola_offset(rowSum[0], rowSum[1], rowSum[2], v - (float)by);
  }
  const float nx = 2.0f * u / (float)(w - 1) - 1.0f, ny = 2.0f * v / (float)(w - 1) - 1.0f;
  const float nz = sqrt(fmax(0.0f, 1.0f - nx * nx - ny * ny));
  const float inv = 1.0f / sqrt(nx * nx + ny * ny + nz * nz);
  normals[3 * s] = nx * inv;
  normals[3 * s + 1] = ny * inv;
  normals[3 * s + 2] = nz * inv;
}
