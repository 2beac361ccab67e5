// One update of an exponential moving average of a flat parameter buffer:
//
//   average <- decay * average + (1 - decay) * params,  computed as average + (1 - decay) * (params - average)
//
// so that a parameter that stays put leaves its average exactly unchanged. average and params
// are [count] floats; the average is the trainer's, kept on the device beside the weights.
// Launch geometry: 1-D, one work-item per 16 consecutive elements (global ceil(count/16) rounded
// up to the local size, guarded); the last work-item handles a partial tail with scalar code
// (common.clh's clps_owned16).
// Macros: none.

__kernel void weight_average_update(__global float* average, __global const float* params, const float decay,
                                    const int count) {
  const int i = (int)get_global_id(0), owned = clps_owned16(i, count);
  const float rate = 1.0f - decay;
  if (owned == 16) {
    const float16 a = vload16(i, average);
    vstore16(fma((float16)(rate), vload16(i, params) - a, a), i, average);
  } else {
    for (int j = 16 * i; j < 16 * i + owned; ++j) average[j] = fma(rate, params[j] - average[j], average[j]);
  }
}
