#include "clps/nn/weight_average.hpp"

#include <algorithm>
#include <cmath>

#include "clps/runtime/error.hpp"
#include "nn/ops_common.hpp"

namespace clps::nn {

WeightAverage::WeightAverage(cl::Context& ctx, size_t count, double decay, bool warmUp)
    : ctx_(ctx), count_(count), decay_(decay), warmUp_(warmUp), average_(ctx, count * sizeof(float)),
      kernel_(ctx.kernel("weight_average", "weight_average_update")) {
  detail::checkedInt(count, "weight_average");
  if (!(decay > 0 && decay < 1)) throw clps::Error("weight average: the decay must be in (0, 1), got " + std::to_string(decay));
  average_.fillZero();
}

double WeightAverage::decayAt(double decay, int64_t n, bool warmUp) {
  if (!warmUp) return decay;
  return std::min(decay, (1.0 + static_cast<double>(n)) / (10.0 + static_cast<double>(n)));
}

void WeightAverage::startFrom(const cl::Buffer& params) {
  detail::requireBytes(params, count_ * 4, "weight_average", "params");
  average_.copyFrom(params, count_ * sizeof(float));
  updates_ = 0;
}

void WeightAverage::restore(const std::vector<float>& average, int64_t updates) {
  if (average.size() != count_ || updates < 0)
    throw clps::Error("weight average: a saved average of " + std::to_string(average.size()) + " values and " +
                      std::to_string(updates) + " updates does not fit " + std::to_string(count_) + " parameters");
  average_.write(average);
  updates_ = updates;
}

void WeightAverage::update(const cl::Buffer& params) {
  detail::requireBytes(params, count_ * 4, "weight_average", "params");
  kernel_.setArgs(average_, params, static_cast<float>(decayAt(decay_, updates_, warmUp_)), static_cast<int>(count_));
  cl::launch(ctx_, kernel_, (count_ + 15) / 16, detail::elementwiseLocal(ctx_));
  ++updates_;
}

namespace ref {

void weightAverageStep(std::vector<double>& average, const std::vector<double>& params, double d) {
  for (size_t i = 0; i < average.size(); ++i) average[i] = d * average[i] + (1 - d) * params[i];
}

}  // namespace ref

}  // namespace clps::nn
