// spotter_fuzz.cpp: libFuzzer target: augurd's detections path, the continuous Spotter, fed an
// arbitrary stream of events (symbols in and out of range, behaviors starting anywhere, stops,
// times that jump back and forth) under a policy drawn from the input (within what the config
// accepts), with closes in between. Properties: hypotheses stay bounded by max_hypotheses, no
// figure is NaN, every detection is one of started, confirmed, ended, abandoned in an order the
// life cycle allows (started, then confirmed and ended, or abandoned), with its hypothesis id
// and an end no earlier than its start, and a close leaves nothing under way.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "augur/dds/topics.hpp"
#include "augur/registry/registry.hpp"
#include "fuzz_models.hpp"
#include "fuzz_support.hpp"
#include "spotter.hpp"

namespace {

namespace server = augur::server;
namespace dds = augur::dds;
using augur::fuzz::Bytes;
constexpr int kSymbols = 5;  // a b c x stop: 0 1 2 3 4
constexpr int kStopSymbol = 4;

/// Three models on one channel: "abc" (left to right), "xx", and "never_b" (b is impossible
/// under it, so its log P falls to -inf).
augur::registry::Snapshot load_models() {
  const std::string encoder =
      R"("encoder": {"name": "external", "channel": "s", "alphabet_size": 5})";
  return augur::fuzz::load_models(
      "spotter",
      {{"abc.json", R"({"format": "augur.behavior/1", "name": "abc", "version": "1",
    "description": "fuzz", )" + encoder + R"(, "expected_length": 3,
    "threshold": 0.001, "hmm": {"pi": [1, 0, 0], "A": [[0.05, 0.95, 0], [0, 0.05, 0.95], [0, 0, 1]],
    "B": [[0.9, 0.025, 0.025, 0.025, 0.025], [0.025, 0.9, 0.025, 0.025, 0.025],
          [0.025, 0.025, 0.5, 0.025, 0.425]]}})"},
       {"xx.json", R"({"format": "augur.behavior/1", "name": "xx", "version": "1",
    "description": "fuzz", )" + encoder + R"(, "expected_length": 2,
    "threshold": 0.001, "hmm": {"pi": [1, 0], "A": [[0.1, 0.9], [0, 1]],
    "B": [[0.025, 0.025, 0.025, 0.9, 0.025], [0.025, 0.025, 0.025, 0.5, 0.425]]}})"},
       {"never_b.json", R"({"format": "augur.behavior/1", "name": "never_b", "version": "1",
    "description": "fuzz", )" + encoder + R"(, "expected_length": 4,
    "threshold": 0.5, "hmm": {"pi": [1], "A": [[1]], "B": [[0.3, 0, 0.3, 0.3, 0.1]]}})"}});
}


/// Each model's instance as its detections tell it: nothing under way, started or confirmed.
enum class Phase { idle, started, confirmed };

class LifeCycles {
 public:
  explicit LifeCycles(const std::vector<std::shared_ptr<const augur::registry::Model>>& models) {
    for (const auto& model : models) names_.push_back(model->name());
    phases_.assign(models.size(), Phase::idle);
    hypotheses_.assign(models.size(), 0);
  }

  void check(const server::DetectionRecord& d) {
    for (double figure : {d.likelihood, d.posterior, d.confidence}) {
      augur::fuzz::require(!std::isnan(figure), "no detection figure is NaN", d.behavior);
    }
    augur::fuzz::require(d.confidence >= 0.0 && d.confidence <= 1.0, "confidence in [0, 1]",
                         std::to_string(d.confidence));
    augur::fuzz::require(d.posterior >= 0.0 && d.posterior <= 1.0 + 1e-9, "posterior in [0, 1]",
                         std::to_string(d.posterior));
    augur::fuzz::require(d.likelihood >= 0.0, "likelihood >= 0", std::to_string(d.likelihood));
    augur::fuzz::require(d.end.seconds() >= d.start.seconds(), "a detection ends after it starts",
                         d.behavior);
    augur::fuzz::require(d.t >= 1, "a detection spans at least one event", d.behavior);
    const auto it = std::find(names_.begin(), names_.end(), d.behavior);
    augur::fuzz::require(it != names_.end(), "a detection names a model", d.behavior);
    const auto model = static_cast<std::size_t>(it - names_.begin());
    Phase& phase = phases_[model];
    const std::string where = d.behavior + " " + d.state;
    if (d.state == dds::kDetectionStarted) {
      augur::fuzz::require(phase == Phase::idle, "started only when nothing is under way", where);
      phase = Phase::started;
      hypotheses_[model] = d.hypothesis;
      return;
    }
    augur::fuzz::require(hypotheses_[model] == d.hypothesis, "an instance keeps its hypothesis id",
                         where);
    if (d.state == dds::kDetectionConfirmed) {
      augur::fuzz::require(phase == Phase::started, "confirmed only after started", where);
      phase = Phase::confirmed;
    } else if (d.state == dds::kDetectionEnded) {
      augur::fuzz::require(phase == Phase::confirmed, "ended only after confirmed", where);
      phase = Phase::idle;
    } else if (d.state == dds::kDetectionAbandoned) {
      augur::fuzz::require(phase == Phase::started, "abandoned only before confirmed", where);
      phase = Phase::idle;
    } else {
      augur::fuzz::require(false, "a detection state is started, confirmed, ended or abandoned",
                           where);
    }
  }

  bool all_idle() const {
    return std::all_of(phases_.begin(), phases_.end(), [](Phase p) { return p == Phase::idle; });
  }

 private:
  std::vector<std::string> names_;
  std::vector<Phase> phases_;
  std::vector<std::uint64_t> hypotheses_;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const augur::registry::Snapshot catalog = load_models();
  Bytes in{data, size};
  server::RecognitionPolicy policy;
  policy.start_llr = static_cast<double>(in.byte()) / 16.0 - 4.0;
  policy.confirm_llr = static_cast<double>(in.byte()) / 8.0 - 8.0;
  policy.density_confirm_llr = policy.confirm_llr;
  policy.min_fraction = static_cast<double>(in.byte() % 101) / 100.0;
  policy.end_llr_drop = static_cast<double>(in.byte()) / 16.0;
  policy.max_hypotheses = 1 + in.byte() % 8;
  policy.exclusive = in.byte() % 2 == 0;
  const int stop_symbol = in.byte() % 2 == 0 ? kStopSymbol : -1;
  const std::size_t max_length = in.byte() % 16;
  server::Spotter spotter(policy, catalog->models, kSymbols, stop_symbol, max_length);
  const std::size_t bound = std::max<std::size_t>(policy.max_hypotheses, spotter.models().size());

  LifeCycles cycles(spotter.models());
  std::vector<server::DetectionRecord> detections;
  std::uint64_t failures = 0;
  double time = 0.0;
  // The hypotheses of a stop are kept (for its estimate) until the next event that is scored.
  bool after_stop = false;
  while (!in.empty()) {
    const std::uint8_t op = in.byte();
    if (op == 255) {
      spotter.close(detections);
      for (const auto& d : detections) cycles.check(d);
      detections.clear();
      augur::fuzz::require(cycles.all_idle(), "a close ends every instance under way");
      augur::fuzz::require(spotter.num_hypotheses() == 0, "a close forgets every hypothesis");
      after_stop = false;
      continue;
    }
    server::SpotEvent event;
    event.symbol = static_cast<int>(op % (kSymbols + 2)) - 1;  // -1 and 5 are out of range
    const std::uint8_t first = in.byte();
    event.first_symbol = first < 128 ? static_cast<int>(first % (kSymbols + 1)) - 1 : -1;
    event.is_stop = stop_symbol >= 0 && event.symbol == stop_symbol;
    // Time mostly goes forward, now and then back (a reordered input), or jumps far ahead.
    const std::uint8_t step = in.byte();
    time = step < 200   ? time + step / 40.0
           : step < 240 ? std::max(0.0, time - step / 8.0)
                        : time + 1e5;
    event.leg_start = time;
    event.leg_end = time + in.byte() / 64.0;
    event.ended_before = std::max(0.0, time - in.byte() / 64.0);
    event.stamp = server::Stamp::from_seconds(event.leg_end);
    spotter.observe(event, detections, failures);
    if (event.symbol >= 0 && event.symbol < kSymbols) after_stop = event.is_stop;
    for (const auto& d : detections) cycles.check(d);
    detections.clear();
    augur::fuzz::require(failures == 0, "JSON models never fail to score");
    augur::fuzz::require(spotter.num_hypotheses() <= bound + (after_stop ? 1 : 0),
                         "hypotheses are bounded by max_hypotheses",
                         std::to_string(spotter.num_hypotheses()));
    if (const auto lead = spotter.leading()) {
      augur::fuzz::require(lead->scores.size() == spotter.models().size() && lead->length >= 1,
                           "the leading hypothesis has a score per model");
      for (const auto* score : lead->scores) {
        if (score == nullptr) continue;
        augur::fuzz::require(!std::isnan(score->log_p) && !std::isnan(score->likelihood),
                             "leading scores are never NaN");
      }
    }
  }
  spotter.close(detections);
  for (const auto& d : detections) cycles.check(d);
  augur::fuzz::require(cycles.all_idle(), "a close ends every instance under way");
  return 0;
}
