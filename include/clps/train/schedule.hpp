// The learning-rate schedule: lr = base x decay^floor(max(0, samples seen - decayFrom) / every).
// The paper's is 1e-3 multiplied by 0.985 every 1,000,000 samples from the start (a staircase);
// decayFrom > 0 holds the rate at base until then, which makes a final anneal one resume away.
// The position is the sample count, so a resumed run continues exactly where it stopped.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace clps::train {

struct LearningRateSchedule {
  double base = 1e-3;
  double decay = 0.985;
  int64_t everySamples = 1'000'000;
  int64_t decayFromSamples = 0;
  double at(int64_t samplesSeen) const {
    const int64_t past = std::max<int64_t>(0, samplesSeen - decayFromSamples);
    return base * std::pow(decay, static_cast<double>(past / everySamples));
  }
};

}  // namespace clps::train
