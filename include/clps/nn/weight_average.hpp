// An exponential moving average of the weights, kept on the device beside them (Polyak
// averaging): the weights that RMSprop leaves after any one step wander by as much as a degree
// of validation error from one checkpoint to the next, and their average over the last ~1/(1 -
// decay) steps is steadier, and usually better, than any of them. Training never reads it; the
// trainer validates and ships it.
//
// With warm-up, the n-th update (n = 0, 1, ...) uses the rate of TensorFlow's
// ExponentialMovingAverage with num_updates, min(decay, (1 + n) / (10 + n)), so that an average
// started at freshly initialised weights forgets them within the first steps instead of over the
// whole horizon; without (an average started at a trained model's weights, worth keeping), every
// update uses the decay.
// One kernel over the flat buffer (kernels/weight_average.cl).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "clps/runtime/context.hpp"

namespace clps::nn {

class WeightAverage {
 public:
  // decay in (0, 1). The average holds count floats, zeroed until startFrom or a saved one is written.
  WeightAverage(cl::Context& ctx, size_t count, double decay, bool warmUp);
  double decay() const { return decay_; }
  bool warmsUp() const { return warmUp_; }
  int64_t updates() const { return updates_; }
  // The rate used by the n-th update (n = 0 for the first).
  static double decayAt(double decay, int64_t n, bool warmUp);

  // The average is set to these weights, with no updates done yet.
  void startFrom(const cl::Buffer& params);
  // A saved average (device layout) and the number of updates it has had.
  void restore(const std::vector<float>& average, int64_t updates);
  cl::Buffer& average() { return average_; }

  // average <- d * average + (1 - d) * params with d = decayAt(decay, updates(), warmsUp()). Enqueued.
  void update(const cl::Buffer& params);

 private:
  cl::Context& ctx_;
  size_t count_;
  double decay_;
  bool warmUp_;
  int64_t updates_ = 0;
  cl::Buffer average_;
  cl::Kernel kernel_;
};

namespace ref {
// The same update in double (average updated in place), with the rate d.
void weightAverageStep(std::vector<double>& average, const std::vector<double>& params, double d);
}  // namespace ref

}  // namespace clps::nn
