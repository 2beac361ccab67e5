#include "support/harness.hpp"

#include "clps/runtime/kernel_sources.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <sstream>

namespace clps::testing {

double normalisedMse(const float* actual, const double* ref, size_t n) {
  double err = 0, norm = 0;
  for (size_t i = 0; i < n; ++i) {
    const double d = actual[i] - ref[i];
    err += d * d;
    norm += ref[i] * ref[i];
  }
  return err / std::max(norm, 1e-300);
}

::testing::AssertionResult compareNear(const std::string& what, const std::vector<float>& actual,
                                       const std::vector<double>& ref, Tolerance tol, size_t maxShown) {
  if (actual.size() != ref.size())
    return ::testing::AssertionFailure() << what << ": size " << actual.size() << " != reference size " << ref.size();
  size_t bad = 0;
  std::ostringstream first;
  for (size_t i = 0; i < ref.size(); ++i) {
    const double d = std::abs(static_cast<double>(actual[i]) - ref[i]);
    if (!(d <= tol.atol + tol.rtol * std::abs(ref[i]))) {  // also catches NaN
      if (bad < maxShown)
        first << "\n  [" << i << "] got " << actual[i] << ", expected " << ref[i] << " (|d| = " << d << ")";
      ++bad;
    }
  }
  const double nmse = normalisedMse(actual.data(), ref.data(), ref.size());
  if (bad == 0) return ::testing::AssertionSuccess() << what << ": NMSE " << nmse;
  return ::testing::AssertionFailure() << what << ": " << bad << " of " << ref.size()
                                       << " elements outside |d| <= " << tol.atol << " + " << tol.rtol
                                       << "|ref|; NMSE " << nmse << first.str();
}

::testing::AssertionResult compareNear(const std::string& what, const std::vector<float>& actual,
                                       const std::vector<float>& ref, Tolerance tol, size_t maxShown) {
  return compareNear(what, actual, std::vector<double>(ref.begin(), ref.end()), tol, maxShown);
}

namespace {

std::unique_ptr<cl::Context>& contextSlot() {
  static std::unique_ptr<cl::Context> ctx;
  return ctx;
}

// Releases the shared context when the tests are done, before main returns: OpenCL objects
// released from a static destructor (an exit handler) run after the implementation's own static
// state is gone, and Oclgrind (LLVM) and vendors' drivers then crash at exit. Before that, every
// program this test process built must have compiled with an empty log: a compiler warning fails
// the test, with the log (its lines name the kernel file and line).
class ReleaseTestContext : public ::testing::Environment {
 public:
  void TearDown() override {
    const auto families = cl::kernelFamilies();  // the project's own kernels, not a test's probe
    for (const auto& b : cl::programBuilds())
      if (!b.log.empty() && std::find(families.begin(), families.end(), b.family) != families.end())
        ADD_FAILURE() << b.file << " compiled with a non-empty log (options: " << b.extraOptions << "):\n" << b.log;
    contextSlot().reset();
  }
};
[[maybe_unused]] ::testing::Environment* const kReleaseTestContext =
    ::testing::AddGlobalTestEnvironment(new ReleaseTestContext);

}  // namespace

cl::Context& testContext() {
  auto& ctx = contextSlot();
  if (!ctx) {
    auto choice = cl::selectDevice();
    std::cerr << "[clps test] device [" << choice.device.index << "] " << choice.device.label() << " ("
              << choice.reason << ")\n";
    ctx = std::make_unique<cl::Context>(choice.device);
  }
  return *ctx;
}

bool onSimulator() {
  return testContext().device().platformName.find("Oclgrind") != std::string::npos;
}

CanaryBuffer::CanaryBuffer(cl::Context& ctx, size_t count)
    : buf_(ctx, (count + kCanary) * sizeof(float)), count_(count) {
  std::vector<float> init(count + kCanary, kSentinel);
  buf_.write(init);
}

void CanaryBuffer::write(const std::vector<float>& v) {
  if (v.size() != count_) throw std::invalid_argument("CanaryBuffer::write: wrong size");
  buf_.write(v);
}

std::vector<float> CanaryBuffer::read() const { return buf_.read<float>(count_); }

::testing::AssertionResult CanaryBuffer::canaryIntact(const std::string& what) const {
  const auto tail = buf_.read<float>(kCanary, count_);
  for (size_t i = 0; i < kCanary; ++i)
    if (tail[i] != kSentinel)
      return ::testing::AssertionFailure() << what << ": canary overwritten at element " << count_ + i << " (value "
                                           << tail[i] << "): the kernel wrote past its output";
  return ::testing::AssertionSuccess();
}

namespace {
uint64_t seedForCurrentTest() {
  if (const char* s = std::getenv("CLPS_TEST_SEED"); s && *s) return std::strtoull(s, nullptr, 10);
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "clps";
  uint64_t h = 1469598103934665603ull;  // FNV-1a: stable across runs and platforms
  for (unsigned char c : name) h = (h ^ c) * 1099511628211ull;
  return h % 1000000007ull;
}
}  // namespace

TestRng::TestRng() : TestRng(seedForCurrentTest()) {}

TestRng::TestRng(uint64_t seed) : seed_(seed), engine_(seed) {
  std::cerr << "[clps test] random seed " << seed << " (replay with CLPS_TEST_SEED=" << seed << ")\n";
}

float TestRng::uniform(float lo, float hi) { return std::uniform_real_distribution<float>(lo, hi)(engine_); }

std::vector<float> TestRng::uniformVector(size_t n, float lo, float hi) {
  std::vector<float> v(n);
  for (auto& x : v) x = uniform(lo, hi);
  return v;
}

}  // namespace clps::testing
