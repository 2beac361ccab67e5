// The one checker of the op tests and clps-bench (nn::checkOpCase) against passes that are wrong
// in each way it must catch: a value off, an element skipped, accumulating where it must
// overwrite, writing past the output, writing to an input; and a correct pass, which passes. The
// passes are host writes into the device buffers, so each fault is exact.
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>

#include <functional>
#include <vector>

#include "clps/nn/op_case.hpp"
#include "support/harness.hpp"

using namespace clps;
using clps::testing::testContext;

namespace {

constexpr size_t kCount = 37;

// "copy": y = 2 x (its reference), at batch 1, run as `fault` says.
enum class Fault { None, ValueOff, Skipped, Accumulates, PastTheEnd, WritesInput };

nn::OpCase doubling(Fault fault) {
  nn::OpCase c;
  c.family = "doubling";
  c.describe = std::to_string(kCount) + " floats";
  c.inputs = {{"x", kCount, true, 1, {}}};
  c.passes = {{"forward", {"x"}, {{"y", kCount, true, 1, {}}}, {}, nn::kForwardTol, 0, 0,
               [](const std::vector<const nn::HostTensor*>& in, int) {
                 nn::HostTensor y(*in[0]);
                 for (double& v : y) v *= 2;
                 return std::vector<nn::HostTensor>{y};
               }}};
  c.build = [fault](cl::Context&) {
    return std::vector<nn::PassRunner>{{[fault](const std::vector<const cl::Buffer*>& in,
                                                 const std::vector<cl::Buffer*>& out, int) {
                                          std::vector<float> x = in[0]->read<float>(kCount), y(x);
                                          for (float& v : y) v *= 2;
                                          if (fault == Fault::ValueOff) y[5] += 0.01f;
                                          if (fault == Fault::Skipped) y.pop_back();
                                          if (fault == Fault::Accumulates) {
                                            const auto before = out[0]->read<float>(kCount);
                                            for (size_t i = 0; i < kCount; ++i) y[i] += before[i];
                                          }
                                          if (fault == Fault::PastTheEnd) y.push_back(1.0f);
                                          out[0]->write(y);
                                          if (fault == Fault::WritesInput) const_cast<cl::Buffer*>(in[0])->write(y);
                                        },
                                        ""}};
  };
  return c;
}

}  // namespace

TEST(OpCheck, ACorrectPassPasses) {
  const auto check = nn::checkOpCase(testContext(), doubling(Fault::None), 1, 5);
  EXPECT_TRUE(check.passed()) << check.failures();
  EXPECT_EQ(check.output("forward").elements, kCount);
  EXPECT_EQ(check.toJson()["forward"]["passed"], true);
}

TEST(OpCheck, EveryFaultIsFoundAndNamed) {
  const std::vector<std::pair<Fault, std::string>> faults = {
      {Fault::ValueOff, "1 of 37 elements outside"},  {Fault::Skipped, "1 of 37 elements outside"},
      {Fault::Accumulates, "37 of 37 elements outside"}, {Fault::PastTheEnd, "written past its end"},
      {Fault::WritesInput, "input x changed"},
  };
  for (const auto& [fault, message] : faults) {
    SCOPED_TRACE(message);
    const auto check = nn::checkOpCase(testContext(), doubling(fault), 1, 5);
    EXPECT_FALSE(check.passed());
    EXPECT_NE(check.failures().find("doubling 37 floats"), std::string::npos) << check.failures();
    EXPECT_NE(check.failures().find(message), std::string::npos) << check.failures();
  }
}

TEST(OpCheck, ABatchTheOpCannotTakeIsRefused) {
  nn::OpCase c = doubling(Fault::None);
  EXPECT_THROW(nn::checkOpCase(testContext(), c, 2, 5), clps::Error);
  c.n = 2;
  c.callBatch = false;
  EXPECT_THROW(nn::checkOpCase(testContext(), c, 1, 5), clps::Error);
}
