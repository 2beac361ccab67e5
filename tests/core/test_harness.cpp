// The comparison helper itself: it must fail on what it is meant to catch.
#include "support/harness.hpp"

#include <cmath>

using namespace clps::testing;

TEST(Harness, CompareNearAcceptsWithinAndRejectsOutsideTolerance) {
  std::vector<double> ref = {1.0, -2.0, 1000.0};
  EXPECT_TRUE(compareNear("ok", {1.00005f, -2.0001f, 1000.09f}, ref, kForwardTol));
  auto r = compareNear("bad", {1.001f, -2.0f, 1000.0f}, ref, kForwardTol);
  EXPECT_FALSE(r);
  EXPECT_NE(std::string(r.message()).find("[0]"), std::string::npos) << r.message();
  EXPECT_FALSE(compareNear("nan", {NAN, -2.0f, 1000.0f}, ref, kForwardTol));
  EXPECT_FALSE(compareNear("size", {1.0f}, ref, kForwardTol));
}

TEST(Harness, NormalisedMse) {
  std::vector<float> a = {1, 2};
  std::vector<double> ref = {1, 1};
  EXPECT_NEAR(normalisedMse(a.data(), ref.data(), 2), 0.5, 1e-12);
}

TEST(Harness, RngIsReproducibleForASeed) {
  TestRng a(42), b(42);
  EXPECT_EQ(a.uniformVector(5), b.uniformVector(5));
}
