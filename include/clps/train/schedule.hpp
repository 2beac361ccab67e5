// The paper's learning-rate schedule: lr = base x decay^floor(samples seen / every), i.e. 1e-3
// multiplied by 0.985 every 1,000,000 samples (a staircase; the position is the sample count, so
// a resumed run continues exactly where it stopped).
#pragma once

#include <cmath>
#include <cstdint>

namespace clps::train {

struct LearningRateSchedule {
  double base = 1e-3;
  double decay = 0.985;
  int64_t everySamples = 1'000'000;
  double at(int64_t samplesSeen) const {
    return base * std::pow(decay, static_cast<double>(samplesSeen / everySamples));
  }
};

}  // namespace clps::train
