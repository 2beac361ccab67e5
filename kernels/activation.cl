// ReLU's backward over a flat float buffer of `count` elements (any layout: the op is
// element-wise; the forward ReLU is fused into the convolutions).
//   backward: dx = dy * (y > 0), from the forward OUTPUT y (dx may be dy: in place). At the kink
//             (y == 0) the gradient is 0, as in TensorFlow and PyTorch.
// Launch geometry: 1-D, one work-item per 16 consecutive elements (global ceil(count/16) rounded
// up to the local size, guarded); the last work-item handles a partial tail with scalar code
// (common.clh's clps_owned16).
// Macros: none.

__kernel void relu_backward(__global const float* y, __global const float* dy, __global float* dx, const int count) {
  const int i = (int)get_global_id(0), owned = clps_owned16(i, count);
  if (owned == 16) {
    vstore16(select((float16)(0.0f), vload16(i, dy), isgreater(vload16(i, y), (float16)(0.0f))), i, dx);
  } else {
    for (int j = 16 * i; j < 16 * i + owned; ++j) dx[j] = y[j] > 0.0f ? dy[j] : 0.0f;
  }
}
