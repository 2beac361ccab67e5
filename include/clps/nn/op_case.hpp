// One op at one shape as its consumers see it, and the one checker of its passes. An OpCase
// declares, per op (src/nn/op_cases.cpp, one function each), its shape descriptor (describe(),
// the shape's fields, each pass's FLOP and compulsory bytes), its tensors, its double references
// and how to run each pass on the device. checkOpCase runs every pass on random inputs against
// its reference with canaries: the op tests (tests/support/ops.hpp) turn its findings into test
// failures, clps-bench (bench/harness.hpp) into a record's "reference_check" or an exit before
// timing. A variant of an op (another algorithm or kernel form) is another OpCase function.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clps/nn/op.hpp"
#include "clps/runtime/context.hpp"

namespace clps::nn {

struct OpTensor {
  std::string name;
  size_t count = 0;     // elements at the batch the op was built for
  bool batched = true;  // scales with the call's batch (weights do not)
  float scale = 1;      // random inputs are uniform in [-scale, scale]
  // Turns a random draw into a valid input (e.g. unit normals); none: the uniform draw.
  std::function<void(std::vector<float>&)> shape;
  size_t countAt(int n, int built) const { return batched ? count / built * n : count; }
};

using HostTensor = std::vector<double>;

struct OpPass {
  std::string name;                // "forward", "backward_data", ... (the record's suffix)
  std::vector<std::string> reads;  // the OpCase's inputs it reads, in its run's order
  std::vector<OpTensor> writes;    // its outputs
  // Per output: the input whose values it holds before the pass ("" for none: the pass must
  // overwrite every element), for a pass that accumulates into (or updates) its output.
  std::vector<std::string> startsFrom;
  Tolerance tol = kForwardTol;
  double flop = 0, bytes = 0;  // one call at the built batch
  // The outputs at batch n from the inputs (reads, then the startsFrom values of the outputs
  // that have one). An output's reference may be a prefix of it (a tile's first rows).
  std::function<std::vector<HostTensor>(const std::vector<const HostTensor*>& in, int n)> reference;
};

// One pass of a built op: `run` enqueues it on buffers ordered as the pass lists its reads and
// writes, at batch n; `options`, its kernels' build options (benchmarks record them).
struct PassRunner {
  std::function<void(const std::vector<const cl::Buffer*>& in, const std::vector<cl::Buffer*>& out, int n)> run;
  std::string options;
};

struct OpCase {
  std::string family;    // the records' name: "conv2d_3x3", "photometric_conv", ...
  std::string describe;  // the shape in words
  nlohmann::json shape;  // the shape's fields
  int n = 1;             // the batch it is built for
  bool callBatch = true;  // its passes take a batch below n (else they run at n only)
  std::vector<OpTensor> inputs;
  std::vector<OpPass> passes;
  // Builds the op on ctx; one runner per pass, in order (they keep the op alive).
  std::function<std::vector<PassRunner>(cl::Context&)> build;

  const OpTensor& input(const std::string& name) const;
  double flops() const;  // of all passes
};

// `c` with its first `count` passes only (e.g. the forward: a tile, or a benchmark's forward-only run).
OpCase firstPasses(OpCase c, size_t count);

// What checkOpCase found for one output of one pass.
struct OutputCheck {
  std::string pass, output;
  int n = 1;
  Tolerance tol;
  size_t elements = 0, mismatches = 0;  // mismatches: outside tolerance or not finite
  size_t outputElements = 0;            // more than `elements` where the reference is a prefix
  double maxAbsError = 0;
  std::string firstMismatches;  // "[i] got against want; ..." for the first few
  bool canaryIntact = true;     // nothing written past its end
  HostTensor reference;
  bool passed() const { return mismatches == 0 && canaryIntact; }
  nlohmann::json toJson() const;  // passed, elements, max_abs_error, atol, rtol, n (output_elements: a prefix)
};

struct OpCheck {
  std::string what;  // family and shape
  std::vector<OutputCheck> outputs;
  std::vector<std::string> inputsChanged;  // inputs a pass wrote to (or past)
  bool passed() const;
  std::string failures() const;  // one line per failure; "" when passed
  // {"<pass>": check}, or {"<pass>": {"<output>": check, ..., "passed", "n"}} for passes of
  // several outputs.
  nlohmann::json toJson() const;
  const OutputCheck& output(const std::string& pass, const std::string& output = "") const;
};

// Every pass of `c` (built on ctx, or the runners given) at batch n <= c.n on random inputs
// drawn from `seed`: outputs start as a sentinel (a pass that skips an element or accumulates
// where it should overwrite fails), canaries after every buffer, inputs compared after.
OpCheck checkOpCase(cl::Context& ctx, const OpCase& c, int n, uint64_t seed);
OpCheck checkOpCase(cl::Context& ctx, const OpCase& c, const std::vector<PassRunner>& runners, int n, uint64_t seed);

}  // namespace clps::nn
