// The shared test harness:
//  - compareNear(): device results against a reference, element-wise |d| <= atol + rtol*|ref|,
//    with the normalised MSE and the first mismatches in the failure message;
//  - CanaryBuffer: a device buffer with a canary region after the payload, to catch overruns;
//  - TestRng: a seeded generator that prints its seed (set CLPS_TEST_SEED to replay a failure);
//  - testContext(): one OpenCL context per test process (device chosen as everywhere else).
// Tests that run OpenCL contain the marker CLPS_TEST_LABEL_DEVICE (tests/CMakeLists.txt labels
// them "device"; the sanitizer build runs the others).
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "clps/nn/op.hpp"
#include "clps/runtime/context.hpp"

namespace clps::testing {

// The op convention's tolerances (clps/nn/op.hpp), shared with clps-bench's checks.
using nn::kBackwardTol;
using nn::kForwardTol;
using nn::Tolerance;

// Normalised MSE: sum (a - ref)^2 / max(sum ref^2, tiny).
double normalisedMse(const float* actual, const double* ref, size_t n);

// Fails (as a gtest assertion result) when any element is outside tolerance or not finite,
// naming `what`, the number of mismatches, the NMSE and the first few mismatches.
::testing::AssertionResult compareNear(const std::string& what, const std::vector<float>& actual,
                                       const std::vector<double>& ref, Tolerance tol, size_t maxShown = 8);
::testing::AssertionResult compareNear(const std::string& what, const std::vector<float>& actual,
                                       const std::vector<float>& ref, Tolerance tol, size_t maxShown = 8);

// The OpenCL context all tests of this process share (created on first use; released by a
// global test environment's TearDown, before main returns).
cl::Context& testContext();

// True when testContext() runs on Oclgrind, the OpenCL simulator (scripts/oclgrind-tests.sh):
// every work-item is interpreted, thousands of times slower than PoCL, so tests pick their
// smaller shapes there (still not multiples of any tile or vector width).
bool onSimulator();

// A device buffer of `count` floats followed by kCanary floats holding a sentinel value.
class CanaryBuffer {
 public:
  static constexpr size_t kCanary = 256;
  static constexpr float kSentinel = -7.77e33f;
  CanaryBuffer(cl::Context& ctx, size_t count);
  cl::Buffer& buffer() { return buf_; }
  operator const cl::Buffer&() const { return buf_; }  // pass straight to Kernel::setArgs
  size_t count() const { return count_; }
  void write(const std::vector<float>& v);  // payload only; the canary stays
  std::vector<float> read() const;          // payload only
  // Fails when any canary value changed (the kernel wrote past its output).
  ::testing::AssertionResult canaryIntact(const std::string& what) const;

 private:
  cl::Buffer buf_;
  size_t count_;
};

class TestRng {
 public:
  // Seed from CLPS_TEST_SEED when set, else from the test's name (stable across runs); printed.
  TestRng();
  explicit TestRng(uint64_t seed);
  uint64_t seed() const { return seed_; }
  float uniform(float lo = -1.f, float hi = 1.f);
  std::vector<float> uniformVector(size_t n, float lo = -1.f, float hi = 1.f);
  std::mt19937_64& engine() { return engine_; }

 private:
  uint64_t seed_;
  std::mt19937_64 engine_;
};

}  // namespace clps::testing
