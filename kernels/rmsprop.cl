// RMSprop update of a flat parameter buffer, exactly as tf.keras 2.x (optimizer_v2/rmsprop.py,
// RMSprop._resource_apply_dense, the branch taken with momentum = 0 and centered = False):
//
//   ms    <- rho * ms + (1 - rho) * g^2           (ms: the "rms" slot, starts at 0)
//   param <- param - lr * g / (sqrt(ms) + epsilon)  (epsilon OUTSIDE the square root)
//
// Defaults rho = 0.9, epsilon = 1e-7. (TensorFlow's ApplyRMSProp kernel, used by tf.keras only
// when momentum > 0, and Keras 3 put epsilon inside the root: lr * g / sqrt(ms + epsilon);
// torch.optim.RMSprop has the form above with other defaults, alpha 0.99, eps 1e-8.)
// params, grads and ms are [count] floats; ms is the optimiser state, kept on the device.
//
// Launch geometry: 1-D, one work-item per 16 consecutive elements (global ceil(count/16) rounded
// up to the local size, guarded); the last work-item handles a partial tail with scalar code
// (common.clh's clps_owned16).
// Macros: none.

__kernel void rmsprop_update(__global float* params, __global const float* grads, __global float* ms,
                             const float lr, const float rho, const float epsilon, const int count) {
  const int i = (int)get_global_id(0), owned = clps_owned16(i, count);
  const float oneMinusRho = 1.0f - rho;
  if (owned == 16) {
    const float16 g = vload16(i, grads);
    const float16 m = rho * vload16(i, ms) + oneMinusRho * (g * g);
    vstore16(m, i, ms);
    vstore16(vload16(i, params) - lr * g / (sqrt(m) + epsilon), i, params);
  } else {
    for (int j = 16 * i; j < 16 * i + owned; ++j) {
      const float g = grads[j];
      const float m = rho * ms[j] + oneMinusRho * (g * g);
      ms[j] = m;
      params[j] = params[j] - lr * g / (sqrt(m) + epsilon);
    }
  }
}
