#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <sstream>

#include "clps/nn/op_case.hpp"
#include "clps/runtime/error.hpp"

namespace clps::nn {
namespace {

constexpr size_t kCanary = 256;           // floats after every buffer
constexpr float kSentinel = -7.77e33f;    // what the canaries and unwritten outputs hold

// A device buffer of `count` floats followed by the canary.
struct Guarded {
  cl::Buffer buffer;
  size_t count = 0;
  Guarded(cl::Context& ctx, const std::vector<float>& payload) : buffer(ctx, (payload.size() + kCanary) * sizeof(float)) {
    count = payload.size();
    std::vector<float> all(payload);
    all.resize(count + kCanary, kSentinel);
    buffer.write(all);
  }
  std::vector<float> payload() const { return buffer.read<float>(count); }
  bool canaryIntact() const {
    const auto tail = buffer.read<float>(kCanary, count);
    return std::all_of(tail.begin(), tail.end(), [](float v) { return v == kSentinel; });
  }
};

HostTensor toHost(const std::vector<float>& v) { return {v.begin(), v.end()}; }

OutputCheck compare(const std::string& pass, const std::string& output, const std::vector<float>& got,
                    HostTensor ref, Tolerance tol, int n) {
  OutputCheck c;
  c.pass = pass, c.output = output, c.n = n, c.tol = tol;
  c.elements = ref.size();
  c.outputElements = got.size();
  std::ostringstream first;
  if (ref.size() > got.size()) {
    c.mismatches = ref.size();
    first << "reference of " << ref.size() << " elements for an output of " << got.size();
  }
  for (size_t i = 0; i < ref.size() && i < got.size(); ++i) {
    const double d = std::abs(static_cast<double>(got[i]) - ref[i]);
    if (!(d <= tol.atol + tol.rtol * std::abs(ref[i]))) {  // also catches NaN
      if (c.mismatches < 5) first << (c.mismatches ? "; " : "") << "[" << i << "] " << got[i] << " against " << ref[i];
      ++c.mismatches;
    }
    if (!(d <= c.maxAbsError)) c.maxAbsError = d;
  }
  c.firstMismatches = first.str();
  c.reference = std::move(ref);
  return c;
}

}  // namespace

const OpTensor& OpCase::input(const std::string& name) const {
  for (const auto& t : inputs)
    if (t.name == name) return t;
  throw clps::Error(family + ": no input named " + name);
}

OpCase firstPasses(OpCase c, size_t count) {
  if (count >= c.passes.size()) return c;
  c.passes.resize(count);
  auto build = std::move(c.build);
  c.build = [build, count](cl::Context& ctx) {
    auto runners = build(ctx);
    runners.resize(count);
    return runners;
  };
  return c;
}

double OpCase::flops() const {
  double f = 0;
  for (const auto& p : passes) f += p.flop;
  return f;
}

nlohmann::json OutputCheck::toJson() const {
  nlohmann::json j = {{"passed", passed()}, {"elements", elements}, {"max_abs_error", maxAbsError},
                      {"atol", tol.atol},   {"rtol", tol.rtol},     {"n", n}};
  if (outputElements > elements) j["output_elements"] = outputElements;
  return j;
}

bool OpCheck::passed() const {
  return inputsChanged.empty() && std::all_of(outputs.begin(), outputs.end(), [](const auto& o) { return o.passed(); });
}

std::string OpCheck::failures() const {
  std::ostringstream out;
  for (const auto& o : outputs) {
    if (o.mismatches)
      out << what << " " << o.pass << " " << o.output << ": " << o.mismatches << " of " << o.elements
          << " elements outside |d| <= " << o.tol.atol << " + " << o.tol.rtol << " |ref|: " << o.firstMismatches << "\n";
    if (!o.canaryIntact) out << what << " " << o.pass << " " << o.output << ": written past its end\n";
  }
  for (const auto& name : inputsChanged) out << what << ": input " << name << " changed (inputs are read-only)\n";
  return out.str();
}

nlohmann::json OpCheck::toJson() const {
  std::map<std::string, int> outputsOfPass;
  for (const auto& o : outputs) ++outputsOfPass[o.pass];
  nlohmann::json j = nlohmann::json::object();
  for (const auto& o : outputs) {
    if (outputsOfPass[o.pass] == 1) {
      j[o.pass] = o.toJson();
      continue;
    }
    auto& pass = j[o.pass];
    pass[o.output] = o.toJson();
    pass["passed"] = (pass.contains("passed") ? pass["passed"].get<bool>() : true) && o.passed();
    pass["n"] = o.n;
  }
  return j;
}

const OutputCheck& OpCheck::output(const std::string& pass, const std::string& name) const {
  for (const auto& o : outputs)
    if (o.pass == pass && (name.empty() || o.output == name)) return o;
  throw clps::Error(what + ": no check of " + pass + " " + name);
}

OpCheck checkOpCase(cl::Context& ctx, const OpCase& c, int n, uint64_t seed) {
  return checkOpCase(ctx, c, c.build(ctx), n, seed);
}

OpCheck checkOpCase(cl::Context& ctx, const OpCase& c, const std::vector<PassRunner>& runners, int n, uint64_t seed) {
  if (n < 1 || n > c.n || (!c.callBatch && n != c.n)) throw clps::Error(c.family + ": check at batch " + std::to_string(n) + " of an op built for " + std::to_string(c.n));
  if (runners.size() != c.passes.size()) throw clps::Error(c.family + ": one runner per pass");
  OpCheck check;
  check.what = c.family + " " + c.describe;
  std::mt19937_64 rng(seed);
  std::map<std::string, std::vector<float>> host;
  std::map<std::string, HostTensor> hostDouble;
  std::map<std::string, std::unique_ptr<Guarded>> device;
  for (const auto& t : c.inputs) {
    std::uniform_real_distribution<float> u(-t.scale, t.scale);
    std::vector<float> v(t.countAt(n, c.n));
    for (auto& x : v) x = u(rng);
    if (t.shape) t.shape(v);
    hostDouble[t.name] = toHost(v);
    device[t.name] = std::make_unique<Guarded>(ctx, v);
    host[t.name] = std::move(v);
  }
  for (size_t k = 0; k < c.passes.size(); ++k) {
    const OpPass& p = c.passes[k];
    std::vector<const cl::Buffer*> in;
    std::vector<const HostTensor*> refIn;
    for (const auto& name : p.reads) {
      in.push_back(&device.at(name)->buffer);
      refIn.push_back(&hostDouble.at(name));
    }
    std::vector<std::unique_ptr<Guarded>> outs;
    std::vector<cl::Buffer*> out;
    for (size_t i = 0; i < p.writes.size(); ++i) {
      const std::string from = i < p.startsFrom.size() ? p.startsFrom[i] : "";
      const size_t count = p.writes[i].countAt(n, c.n);
      if (!from.empty() && host.at(from).size() != count)
        throw clps::Error(c.family + " " + p.name + ": " + p.writes[i].name + " starts from " + from + " of another size");
      outs.push_back(std::make_unique<Guarded>(ctx, from.empty() ? std::vector<float>(count, kSentinel) : host.at(from)));
      out.push_back(&outs.back()->buffer);
      if (!from.empty()) refIn.push_back(&hostDouble.at(from));
    }
    runners[k].run(in, out, n);
    ctx.finish();
    const std::vector<HostTensor> refs = p.reference(refIn, n);
    if (refs.size() != p.writes.size()) throw clps::Error(c.family + " " + p.name + ": one reference per output");
    for (size_t i = 0; i < p.writes.size(); ++i) {
      check.outputs.push_back(compare(p.name, p.writes[i].name, outs[i]->payload(), refs[i], p.tol, n));
      check.outputs.back().canaryIntact = outs[i]->canaryIntact();
    }
  }
  for (const auto& t : c.inputs)
    if (!device.at(t.name)->canaryIntact() || device.at(t.name)->payload() != host.at(t.name))
      check.inputsChanged.push_back(t.name);
  return check;
}

}  // namespace clps::nn
