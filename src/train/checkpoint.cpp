#include "clps/train/checkpoint.hpp"

#include <cmath>
#include <limits>

#include "clps/runtime/error.hpp"

namespace clps::train {
namespace {

constexpr uint64_t kInt64Max = static_cast<uint64_t>(std::numeric_limits<int64_t>::max());

// An integer >= 0 (JSON parsed from text holds it unsigned, one built in memory maybe signed).
bool isCount(const nlohmann::json& v) {
  return v.is_number_unsigned() || (v.is_number_integer() && v.get<int64_t>() >= 0);
}

// Reads the keys of one JSON object below training_state; `path` is the object's own ("" for
// training_state itself, "schedule." below it), so that each error names the key in full.
class Reader {
 public:
  Reader(const nlohmann::json& object, const std::string& file, std::string path)
      : in_(object), file_(file), path_(std::move(path)) {}

  bool has(const char* key) const { return in_.is_object() && in_.contains(key); }
  const nlohmann::json& at(const char* key) const {
    static const nlohmann::json missing;
    return has(key) ? in_[key] : missing;
  }
  [[noreturn]] void fail(const char* key, const std::string& what) const {
    throw clps::Error(file_ + ": training_state." + path_ + key + " is not " + what + " (" + at(key).dump() + ")");
  }

  uint64_t integer(const char* key, uint64_t lo, uint64_t hi) const {
    const auto& v = at(key);
    if (!isCount(v) || v.get<uint64_t>() < lo || v.get<uint64_t>() > hi)
      fail(key, "an integer from " + std::to_string(lo) + " to " + std::to_string(hi));
    return v.get<uint64_t>();
  }
  int64_t count(const char* key, uint64_t lo = 0) const { return static_cast<int64_t>(integer(key, lo, kInt64Max)); }

  // A finite number above 0; at most 1 (a rate's decay) or below 1 (the weight average's: 1
  // would never move).
  enum class Bound { None, UpToOne, BelowOne };
  double positive(const char* key, Bound bound = Bound::None) const {
    const auto& v = at(key);
    const double x = v.is_number() ? v.get<double>() : 0;
    if (!(x > 0) || !std::isfinite(x) || (bound == Bound::UpToOne && x > 1) || (bound == Bound::BelowOne && x >= 1))
      fail(key, bound == Bound::UpToOne    ? "a number in (0, 1]"
                : bound == Bound::BelowOne ? "a number in (0, 1)"
                                           : "a positive number");
    return x;
  }
  double nonNegative(const char* key) const {
    const auto& v = at(key);
    if (!v.is_number() || !(v.get<double>() >= 0) || !std::isfinite(v.get<double>())) fail(key, "a number >= 0");
    return v.get<double>();
  }
  bool boolean(const char* key) const {
    if (!at(key).is_boolean()) fail(key, "true or false");
    return at(key).get<bool>();
  }
  // An array whose every element is an array of `width` numbers, the first `integers` of them
  // counts (>= 0).
  const nlohmann::json& rows(const char* key, size_t width, size_t integers) const {
    const auto& v = at(key);
    const std::string shape = "an array of [" + std::to_string(width) + " numbers] rows";
    if (!v.is_array()) fail(key, shape);
    for (const auto& row : v) {
      if (!row.is_array() || row.size() != width) fail(key, shape);
      for (size_t i = 0; i < width; ++i)
        if (i < integers ? !isCount(row[i]) : !(row[i].is_number() && std::isfinite(row[i].get<double>())))
          fail(key, shape);
    }
    return v;
  }
  Reader object(const char* key) const {
    if (!at(key).is_object()) fail(key, "an object");
    return Reader(at(key), file_, path_ + key + ".");
  }

 private:
  const nlohmann::json& in_;
  const std::string& file_;
  std::string path_;
};

}  // namespace

TrainingState TrainingState::parse(const nlohmann::json& st, const std::string& file, const ResumeOverrides& replaced) {
  if (!st.is_object()) throw clps::Error(file + ": training_state is not a JSON object (" + st.dump() + ")");
  const Reader r(st, file, "");
  TrainingState s;
  s.step = r.count("step");
  s.samples = r.count("samples_seen");
  s.nextBatch = r.count("next_batch");
  s.elapsedSeconds = r.nonNegative("elapsed_seconds");
  s.batch = static_cast<int>(r.integer("batch", 1, 1 << 20));
  s.seed = r.integer("seed", 0, std::numeric_limits<uint64_t>::max());
  if (r.has("ranks")) s.ranks = static_cast<int>(r.integer("ranks", 1, 1 << 20));
  for (const auto& v : r.rows("validation", 4, 2))
    s.validation.push_back({v[0].get<int64_t>(), v[1].get<int64_t>(), v[2].get<double>(), v[3].get<double>()});
  for (const auto& p : r.rows("loss_curve", 2, 1)) s.lossCurve.emplace_back(p[0].get<int64_t>(), p[1].get<double>());
  if (r.has("initialised_from")) {
    r.object("initialised_from");
    s.initialisedFrom = st["initialised_from"];
  }
  if (r.has("schedule")) {
    const Reader sch = r.object("schedule");
    s.hasSchedule = true;
    if (!replaced.lrBase) s.schedule.base = sch.positive("base");
    if (!replaced.lrDecay) s.schedule.decay = sch.positive("decay", Reader::Bound::UpToOne);
    if (!replaced.lrEvery) s.schedule.everySamples = sch.count("every_samples", 1);
    s.hasDecayFrom = sch.has("decay_from_samples");
    if (s.hasDecayFrom && !replaced.lrDecayFrom) s.schedule.decayFromSamples = sch.count("decay_from_samples");
  }
  if (r.has("validation_samples")) s.validationSamples = static_cast<int>(r.integer("validation_samples", 1, 1 << 24));
  if (r.has("validate_every_steps") && !replaced.validateEvery) s.validateEverySteps = r.count("validate_every_steps");
  if (r.has("snapshot_every_steps") && !replaced.snapshotEvery) s.snapshotEverySteps = r.count("snapshot_every_steps");
  if (r.has("log_every_steps") && !replaced.logEvery) s.logEverySteps = r.count("log_every_steps", 1);
  if (r.has("plot")) s.plot = r.boolean("plot");
  if (r.has("weight_average")) {  // also when replaced: the two must agree
    const Reader avg = r.object("weight_average");
    s.weightAverage = WeightAverageState{avg.positive("decay", Reader::Bound::BelowOne), avg.count("updates"),
                                         avg.boolean("warm_up")};
  }
  return s;
}

nlohmann::json TrainingState::toJson() const {
  nlohmann::json val = nlohmann::json::array(), curve = nlohmann::json::array();
  for (const auto& v : validation) val.push_back({v.step, v.samples, v.seconds, v.meanAngularError});
  for (const auto& p : lossCurve) curve.push_back({p.first, p.second});
  nlohmann::json j = {{"step", step},
                      {"samples_seen", samples},
                      {"next_batch", nextBatch},
                      {"batch", batch},
                      {"ranks", ranks},
                      {"seed", seed},
                      {"learning_rate", schedule.at(samples)},
                      {"schedule",
                       {{"base", schedule.base},
                        {"decay", schedule.decay},
                        {"every_samples", schedule.everySamples},
                        {"decay_from_samples", schedule.decayFromSamples}}},
                      {"plot", plot},
                      {"elapsed_seconds", elapsedSeconds},
                      {"validation", val},
                      {"loss_curve", curve}};
  if (validationSamples) j["validation_samples"] = *validationSamples;
  if (validateEverySteps) j["validate_every_steps"] = *validateEverySteps;
  if (snapshotEverySteps) j["snapshot_every_steps"] = *snapshotEverySteps;
  if (logEverySteps) j["log_every_steps"] = *logEverySteps;
  if (!initialisedFrom.is_null()) j["initialised_from"] = initialisedFrom;
  if (weightAverage)
    j["weight_average"] = {
        {"decay", weightAverage->decay}, {"updates", weightAverage->updates}, {"warm_up", weightAverage->warmsUp}};
  return j;
}

}  // namespace clps::train
