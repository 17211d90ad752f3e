// spotter_test.cpp: augurd's continuous spotting (server/src/spotter.*) on streams built by hand:
// where instances start and end, the thresholds, the instance life cycle and bounded memory.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "augur/core/algorithms.hpp"
#include "augur/core/density_algorithms.hpp"
#include "augur/core/model.hpp"
#include "augur/core/recognizer.hpp"
#include "augur/registry/registry.hpp"
#include "recognition_group.hpp"

namespace {

namespace fs = std::filesystem;
using augur::server::DetectionRecord;
using augur::server::RecognitionGroup;
using augur::server::RecognitionPolicy;
using augur::server::Stamp;

constexpr int kSymbols = 5;  // a b c x noise: 0 1 2 3 4

/// "abc": a, then b, then c (left to right, each state emits its symbol with 0.9).
nlohmann::json abc_model() {
  return {{"format", "augur.behavior/1"},
          {"name", "abc"},
          {"version", "1"},
          {"description", "test"},
          {"encoder", {{"name", "external"}, {"channel", "test"}, {"alphabet_size", kSymbols}}},
          {"expected_length", 3.0},
          {"threshold", 0.001},
          {"hmm",
           {{"pi", {1.0, 0.0, 0.0}},
            {"A", {{0.05, 0.95, 0.0}, {0.0, 0.05, 0.95}, {0.0, 0.0, 1.0}}},
            {"B",
             {{0.9, 0.025, 0.025, 0.025, 0.025},
              {0.025, 0.9, 0.025, 0.025, 0.025},
              {0.025, 0.025, 0.9, 0.025, 0.025}}}}}};
}

/// "xx": x twice (a second behavior on the same channel).
nlohmann::json xx_model() {
  return {{"format", "augur.behavior/1"},
          {"name", "xx"},
          {"version", "1"},
          {"description", "test"},
          {"encoder", {{"name", "external"}, {"channel", "test"}, {"alphabet_size", kSymbols}}},
          {"expected_length", 2.0},
          {"threshold", 0.001},
          {"hmm",
           {{"pi", {1.0, 0.0}},
            {"A", {{0.1, 0.9}, {0.0, 1.0}}},
            {"B", {{0.025, 0.025, 0.025, 0.9, 0.025}, {0.025, 0.025, 0.025, 0.9, 0.025}}}}}};
}

/// The two models, loaded by the registry the daemon uses.
augur::registry::Snapshot load_models() {
  const fs::path dir =
      fs::temp_directory_path() / ("augur-spotter-test-" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "abc.json") << abc_model().dump();
  std::ofstream(dir / "xx.json") << xx_model().dump();
  augur::registry::RegistryOptions options;
  options.watch = false;
  augur::registry::ModelRegistry registry(dir.string(), options);
  registry.start();
  auto snapshot = registry.snapshot();
  fs::remove_all(dir);
  return snapshot;
}

/// The filler's log f(o) for the test models, computed here from the model files: the mean of
/// the five emission rows, mixed with 1 % of the uniform distribution.
double filler_log(int symbol) {
  double sum = 0.0;
  int rows = 0;
  for (const auto& model : {abc_model(), xx_model()}) {
    for (const auto& row : model["hmm"]["B"]) {
      sum += row[static_cast<std::size_t>(symbol)].get<double>();
      ++rows;
    }
  }
  return std::log(0.99 * sum / rows + 0.01 / kSymbols);
}

/// Feeds `symbols` (one a second, from t = 1 s) to one agent's group and collects detections.
struct StreamRun {
  std::vector<DetectionRecord> detections;
  std::size_t most_hypotheses = 0;
};
StreamRun run(const std::vector<int>& symbols, const RecognitionPolicy& policy) {
  const auto catalog = load_models();
  const auto spec = catalog->models.front()->encoder();
  RecognitionGroup group(spec->key(), spec, *catalog, policy, 2.0);
  augur::server::EpisodePolicy episode;
  StreamRun result;
  std::uint64_t failures = 0;
  for (std::size_t i = 0; i < symbols.size(); ++i) {
    const Stamp stamp = Stamp::from_seconds(1.0 + static_cast<double>(i));
    group.observe_symbol(symbols[i], stamp, "map", 7, episode, *catalog, failures);
    for (auto& d : group.take_detections()) result.detections.push_back(d);
    result.most_hypotheses = std::max(result.most_hypotheses, group.live_hypotheses());
  }
  group.close();
  for (auto& d : group.take_detections()) result.detections.push_back(d);
  EXPECT_EQ(failures, 0u);
  return result;
}

std::vector<int> noise(std::size_t n) {
  const int pattern[] = {4, 0, 4, 2, 4, 1, 4, 4, 2, 4, 0};  // never a, b, c in order; no x
  std::vector<int> symbols;
  for (std::size_t i = 0; i < n; ++i) symbols.push_back(pattern[i % 11]);
  return symbols;
}

std::vector<const DetectionRecord*> in_state(const StreamRun& r, const std::string& state) {
  std::vector<const DetectionRecord*> found;
  for (const auto& d : r.detections)
    if (d.state == state) found.push_back(&d);
  return found;
}

RecognitionPolicy lenient() {
  RecognitionPolicy policy;
  policy.start_llr = 0.5;
  policy.confirm_llr = 3.0;
  return policy;
}

TEST(Spotter, FindsTheInstanceInNoiseWithItsStartAndEnd) {
  std::vector<int> symbols = noise(20);          // events 1..20 s
  for (int s : {0, 1, 2}) symbols.push_back(s);  // a b c at 21, 22, 23 s
  for (int s : noise(15)) symbols.push_back(s);
  const StreamRun r = run(symbols, lenient());

  const auto confirmed = in_state(r, "confirmed");
  ASSERT_EQ(confirmed.size(), 1u);
  EXPECT_EQ(confirmed[0]->behavior, "abc");
  EXPECT_EQ(confirmed[0]->agent_id, 7u);
  EXPECT_DOUBLE_EQ(confirmed[0]->start.seconds(), 21.0);
  EXPECT_DOUBLE_EQ(confirmed[0]->end.seconds(), 23.0);
  EXPECT_EQ(confirmed[0]->t, 3u);
  // The confidence is the logistic of the LLR of "abc" over the filler on a b c, computed here.
  const augur::Hmm abc = augur::hmm_from_json(abc_model()["hmm"], "abc");
  const double llr =
      augur::log_likelihood(abc, {0, 1, 2}) - filler_log(0) - filler_log(1) - filler_log(2);
  EXPECT_NEAR(confirmed[0]->confidence, 1.0 / (1.0 + std::exp(-llr)), 1e-12);

  const auto ended = in_state(r, "ended");
  ASSERT_EQ(ended.size(), 1u);
  EXPECT_EQ(ended[0]->hypothesis, confirmed[0]->hypothesis);
  EXPECT_DOUBLE_EQ(ended[0]->end.seconds(), 23.0);  // the noise after c is not part of it
  // Known once the noise has taken the LLR end_llr_drop below its value at c: a few events on.
  EXPECT_GT(ended[0]->stamp.seconds(), 23.0);
  EXPECT_LE(ended[0]->stamp.seconds(), 30.0);
}

TEST(Spotter, ConfirmsOnlyAboveTheConfirmThreshold) {
  std::vector<int> symbols = noise(5);
  for (int s : {0, 1, 2}) symbols.push_back(s);
  for (int s : noise(5)) symbols.push_back(s);
  const augur::Hmm abc = augur::hmm_from_json(abc_model()["hmm"], "abc");
  const double llr =
      augur::log_likelihood(abc, {0, 1, 2}) - filler_log(0) - filler_log(1) - filler_log(2);
  RecognitionPolicy policy = lenient();
  policy.confirm_llr = llr + 0.01;  // just out of reach
  EXPECT_TRUE(in_state(run(symbols, policy), "confirmed").empty());
  policy.confirm_llr = llr - 0.01;  // just within
  EXPECT_EQ(in_state(run(symbols, policy), "confirmed").size(), 1u);
}

TEST(Spotter, NoiseAloneConfirmsNothing) {
  const StreamRun r = run(noise(2000), lenient());
  EXPECT_TRUE(in_state(r, "confirmed").empty());
}

TEST(Spotter, EveryStartedInstanceEndsOnceAndBehaviorsFollowEachOther) {
  std::vector<int> symbols;
  for (int round = 0; round < 5; ++round) {
    for (int k = 0; k < 7; ++k) symbols.push_back(4);  // a symbol no model favours
    for (int s : {0, 1, 2}) symbols.push_back(s);
    for (int s : {3, 3}) symbols.push_back(s);  // xx right after abc, no pause
  }
  // "x x" has an LLR of log(0.81 / f(x)^2) = 1.75 over the filler (2 of its 5 rows favour x).
  RecognitionPolicy policy = lenient();
  policy.confirm_llr = 1.5;
  const StreamRun r = run(symbols, policy);
  std::map<std::pair<std::string, std::uint64_t>, std::vector<std::string>> life;
  for (const auto& d : r.detections) life[{d.behavior, d.hypothesis}].push_back(d.state);
  for (const auto& [key, states] : life) {
    ASSERT_FALSE(states.empty());
    EXPECT_EQ(states.front(), "started") << key.first;
    const std::string last = states.back();
    EXPECT_TRUE(last == "ended" || last == "abandoned") << key.first << " ends " << last;
    EXPECT_EQ(std::count(states.begin(), states.end(), "ended") +
                  std::count(states.begin(), states.end(), "abandoned"),
              1)
        << key.first;
    const auto confirmed = std::count(states.begin(), states.end(), "confirmed");
    EXPECT_LE(confirmed, 1);
    if (last == "ended") {
      EXPECT_EQ(confirmed, 1);
    }
  }
  std::map<std::string, int> confirmed;
  for (const auto* d : in_state(r, "confirmed")) ++confirmed[d->behavior];
  EXPECT_EQ(confirmed["abc"], 5);
  EXPECT_EQ(confirmed["xx"], 5);
}

// A day of one agent's events (one a second): the live hypotheses stay within the bound.
TEST(Spotter, ADayOfStreamKeepsTheHypothesesBounded) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> symbol(0, kSymbols - 1);
  std::vector<int> symbols(24 * 3600);
  for (auto& s : symbols) s = symbol(rng);
  RecognitionPolicy policy = lenient();
  policy.max_hypotheses = 6;
  const StreamRun r = run(symbols, policy);
  EXPECT_LE(r.most_hypotheses, 6u);
  EXPECT_GT(r.most_hypotheses, 0u);
  // Random symbols do contain "a b c" (about one in 125 positions) and "x x": found, and ended.
  EXPECT_GT(in_state(r, "confirmed").size(), 100u);
  EXPECT_EQ(in_state(r, "started").size(),
            in_state(r, "ended").size() + in_state(r, "abandoned").size());
}

}  // namespace

namespace {

// A day of one agent wandering (10 Hz track samples: straight legs of 2-12 s at 0.5 m/s, turns
// of any size taken in 1 s, now and then a stop of up to 6 s) through a shipped model set: the
// hypotheses stay bounded however long the agent is watched, and the wandering, which is none of
// the behaviors, is rarely taken for one.
void expect_a_quiet_bounded_day(const std::string& model_set) {
  augur::registry::RegistryOptions options;
  options.watch = false;
  augur::registry::ModelRegistry registry(
      std::string(AUGUR_SOURCE_DIR) + "/plugins/models/" + model_set, options);
  registry.start();
  const auto catalog = registry.snapshot();
  ASSERT_EQ(catalog->models.size(), 6u);
  const auto spec = catalog->models.front()->encoder();
  const RecognitionPolicy policy;  // the defaults augurd runs with
  RecognitionGroup group(spec->key(), spec, *catalog, policy, 2.0);
  ASSERT_TRUE(group.spotting());
  const augur::server::EpisodePolicy episode;

  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.02);
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kDt = 0.1;
  double t = 0.0, x = 0.0, y = 0.0, heading = 0.0;
  double leg_left = 5.0, turn_left = 0.0, turn_rate = 0.0, stop_left = 0.0;
  std::size_t events = 0, most_hypotheses = 0, confirmed = 0;
  std::uint64_t failures = 0;
  for (long step = 0; step < 24L * 3600 * 10; ++step) {
    double speed = 0.5;
    if (stop_left > 0.0) {
      speed = 0.0;
      stop_left -= kDt;
    } else if (turn_left > 0.0) {
      heading += turn_rate * kDt;
      turn_left -= kDt;
      speed = 0.3;
    } else if ((leg_left -= kDt) <= 0.0) {
      leg_left = 2.0 + 10.0 * unit(rng);
      turn_left = 1.0;
      turn_rate = (2.0 * unit(rng) - 1.0) * kPi;  // any turn up to 180 degrees, in 1 s
      if (unit(rng) < 0.1) stop_left = 6.0 * unit(rng);
    }
    x += speed * std::cos(heading) * kDt;
    y += speed * std::sin(heading) * kDt;
    t += kDt;
    const augur::TrackSample sample{t, x + noise(rng), y + noise(rng),
                                    speed * std::cos(heading) + noise(rng),
                                    speed * std::sin(heading) + noise(rng)};
    events +=
        group.observe_sample(sample, Stamp::from_seconds(t), "map", 1, episode, *catalog, failures)
            .size();
    for (const auto& d : group.take_detections()) confirmed += d.state == "confirmed" ? 1 : 0;
    most_hypotheses = std::max(most_hypotheses, group.live_hypotheses());
  }
  EXPECT_EQ(failures, 0u);
  EXPECT_GT(events, 5000u);  // a real day of events went through (about 8,400 turns)
  EXPECT_LE(most_hypotheses, static_cast<std::size_t>(policy.max_hypotheses));
  // The false-detection target: at most 0.5 per agent per 10 minutes, 72 in a day (15 when this
  // test was written).
  EXPECT_LE(confirmed, 72u) << confirmed << " detections in a day of wandering";
  std::cout << model_set << ": " << confirmed << " detections in a day of wandering, " << events
            << " events, at most " << most_hypotheses << " hypotheses\n";
}

TEST(Spotter, ADayOfWanderingTracksStaysBoundedAndMostlyQuiet) {
  expect_a_quiet_bounded_day("turn_leg_ratio");
}

// The same for the density models, spotted over feature vectors.
TEST(DensitySpotter, ADayOfWanderingTracksStaysBoundedAndMostlyQuiet) {
  expect_a_quiet_bounded_day("track_features");
}

/// log P(O | λ) and P(O_{t+1} = k | O) by the scaled forward recursion written out in long
/// double (Rabiner 1989, eqs. 19-21), independent of core's filter; -inf and zeros once
/// impossible.
struct ReferenceScore {
  long double log_p = 0;
  std::vector<long double> next;
};
ReferenceScore reference_forward(const augur::Hmm& hmm, const std::vector<int>& symbols) {
  const int n = hmm.num_states(), m = hmm.num_symbols();
  ReferenceScore score;
  score.next.assign(static_cast<std::size_t>(m), 0.0L);
  std::vector<long double> alpha(static_cast<std::size_t>(n)), next(alpha.size());
  for (int j = 0; j < n; ++j) alpha[static_cast<std::size_t>(j)] = hmm.pi()(j);
  for (std::size_t t = 0; t < symbols.size(); ++t) {
    long double total = 0;
    for (int j = 0; j < n; ++j) {
      long double into = 0;
      for (int i = 0; i < n; ++i) {
        into += t == 0 ? (i == j ? alpha[static_cast<std::size_t>(i)] : 0.0L)
                       : alpha[static_cast<std::size_t>(i)] * hmm.A()(i, j);
      }
      next[static_cast<std::size_t>(j)] = into * hmm.B()(j, symbols[t]);
      total += next[static_cast<std::size_t>(j)];
    }
    if (!(total > 0)) {
      score.log_p = -std::numeric_limits<long double>::infinity();
      return score;
    }
    for (int j = 0; j < n; ++j)
      alpha[static_cast<std::size_t>(j)] = next[static_cast<std::size_t>(j)] / total;
    score.log_p += std::log(total);
  }
  for (int k = 0; k < m; ++k) {
    for (int j = 0; j < n; ++j) {
      long double state = 0;
      for (int i = 0; i < n; ++i) state += alpha[static_cast<std::size_t>(i)] * hmm.A()(i, j);
      score.next[static_cast<std::size_t>(k)] += state * hmm.B()(j, k);
    }
  }
  return score;
}

/// The exclusive posterior P(λ_i | O) of equally likely models, in long double.
std::vector<long double> reference_posterior(const std::vector<long double>& log_p) {
  long double top = -std::numeric_limits<long double>::infinity();
  for (long double value : log_p) top = std::max(top, value);
  std::vector<long double> posterior(log_p.size(), 0.0L);
  if (std::isinf(top)) return posterior;
  long double sum = 0;
  for (long double value : log_p) sum += std::exp(value - top);
  for (std::size_t i = 0; i < log_p.size(); ++i) posterior[i] = std::exp(log_p[i] - top) / sum;
  return posterior;
}

// Two hours of an agent that wanders and drives boxes, spotted under the shipped heading-change
// models: every estimate's log P, posterior and next-symbol prediction, and every detection's
// posterior and L, equal a long-double forward recursion over the events of their hypothesis
// (the last t events for an estimate; t events from the k-th turn for hypothesis k).
TEST(Spotter, EstimatesAndDetectionsMatchABruteForceForwardOfTheirHypothesis) {
  augur::registry::RegistryOptions options;
  options.watch = false;
  augur::registry::ModelRegistry registry(
      std::string(AUGUR_SOURCE_DIR) + "/plugins/models/turn_leg_ratio", options);
  registry.start();
  const auto catalog = registry.snapshot();
  const auto spec = catalog->models.front()->encoder();
  const augur::TrackEncoderParams& params = spec->track;
  const RecognitionPolicy policy;
  RecognitionGroup group(spec->key(), spec, *catalog, policy, 2.0);
  ASSERT_TRUE(group.spotting());
  const augur::server::EpisodePolicy episode;

  std::vector<int> symbols;        // every event, as it came
  std::vector<std::size_t> turns;  // the event at which hypothesis k + 1 opened
  std::vector<DetectionRecord> detections;
  // The reference scores of events [first, first + t) under every model, in catalogue order.
  const auto reference = [&](std::size_t first, std::size_t t) {
    std::vector<int> events(symbols.begin() + static_cast<long>(first),
                            symbols.begin() + static_cast<long>(first + t));
    events.front() = params.as_first_turn(events.front());
    std::vector<ReferenceScore> scores;
    for (const auto& model : catalog->models)
      scores.push_back(reference_forward(model->behavior_model()->hmm, events));
    return scores;
  };
  const auto log_ps = [](const std::vector<ReferenceScore>& scores) {
    std::vector<long double> log_p;
    for (const auto& score : scores) log_p.push_back(score.log_p);
    return log_p;
  };
  const auto expect_log_p = [](double actual, long double expected, const std::string& where) {
    if (std::isinf(expected)) {
      EXPECT_EQ(actual, -std::numeric_limits<double>::infinity()) << where;
    } else {
      EXPECT_NEAR(actual, static_cast<double>(expected), 1e-9 * (1.0 + std::fabs(actual))) << where;
    }
  };

  std::mt19937 rng(77);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  constexpr double kPi = 3.14159265358979323846;
  constexpr double kDt = 0.1;
  // What the agent does next: legs (s) each followed by a turn (rad) taken in 1 s, then a stop
  // (s, maybe 0). Half the time a 6 x 3 m rectangle that ends standing still; else a random
  // leg and turn.
  struct Plan {
    std::vector<std::pair<double, double>> legs;
    double stop = 0.0;
  };
  Plan plan;
  std::size_t leg = 0;
  double t = 0.0, heading = 0.0, leg_left = 0.0, turn_left = 0.0, turn_rate = 0.0;
  double stop_left = 0.0, x = 0.0, y = 0.0;
  std::uint64_t failures = 0;
  std::size_t checked = 0;
  for (long step = 0; step < 2L * 3600 * 10; ++step) {
    double speed = 0.5;
    if (stop_left > 0.0) {
      speed = 0.0;
      stop_left -= kDt;
    } else if (turn_left > 0.0) {
      heading += turn_rate * kDt;
      turn_left -= kDt;
      speed = 0.3;
    } else if ((leg_left -= kDt) <= 0.0) {
      if (leg < plan.legs.size()) {  // the turn that ends this leg
        turn_rate = plan.legs[leg].second;
        turn_left = turn_rate != 0.0 ? 1.0 : 0.0;
        if (++leg == plan.legs.size()) stop_left = plan.stop;
      }
      if (leg == plan.legs.size()) {
        leg = 0;
        if (unit(rng) < 0.5) {
          plan = {{{12.0, kPi / 2}, {6.0, kPi / 2}, {12.0, kPi / 2}, {6.0, 0.0}}, 4.0};
        } else {
          plan = {{{2.0 + 10.0 * unit(rng), (2.0 * unit(rng) - 1.0) * kPi}},
                  unit(rng) < 0.1 ? 6.0 * unit(rng) : 0.0};
        }
      }
      leg_left = plan.legs[leg].first;
    }
    t += kDt;
    x += speed * std::cos(heading) * kDt;
    y += speed * std::sin(heading) * kDt;
    const augur::TrackSample sample{t, x, y, speed * std::cos(heading), speed * std::sin(heading)};
    for (const auto& estimate : group.observe_sample(sample, Stamp::from_seconds(t), "map", 1,
                                                     episode, *catalog, failures)) {
      const int symbol = static_cast<int>(estimate.symbol);
      if (params.is_turn_symbol(symbol)) turns.push_back(symbols.size());
      symbols.push_back(symbol);
      if (estimate.scores.empty()) continue;
      const std::string where = "event " + std::to_string(symbols.size());
      ASSERT_EQ(estimate.scores.size(), catalog->models.size()) << where;
      ASSERT_LE(estimate.t, symbols.size()) << where;
      const auto scores = reference(symbols.size() - estimate.t, estimate.t);
      const auto posterior = reference_posterior(log_ps(scores));
      for (std::size_t i = 0; i < scores.size(); ++i) {
        ASSERT_EQ(estimate.scores[i].model, catalog->models[i]->name());
        expect_log_p(estimate.scores[i].log_p, scores[i].log_p, where);
        EXPECT_NEAR(estimate.scores[i].posterior, static_cast<double>(posterior[i]), 1e-9) << where;
        if (estimate.scores[i].model != estimate.most_likely) continue;
        ASSERT_EQ(estimate.next_symbol_probabilities.size(), scores[i].next.size()) << where;
        for (std::size_t k = 0; k < scores[i].next.size(); ++k) {
          EXPECT_NEAR(estimate.next_symbol_probabilities[k], static_cast<double>(scores[i].next[k]),
                      1e-12)
              << where << " k " << k;
        }
        ++checked;
      }
    }
    for (auto& d : group.take_detections()) detections.push_back(std::move(d));
  }
  group.close();
  for (auto& d : group.take_detections()) detections.push_back(std::move(d));
  EXPECT_EQ(failures, 0u);
  EXPECT_GT(checked, 500u);

  std::map<std::string, std::size_t> states;
  for (const auto& d : detections) {
    ++states[d.state];
    ASSERT_GE(d.hypothesis, 1u);
    ASSERT_LE(d.hypothesis, turns.size());
    const std::size_t first = turns[d.hypothesis - 1];
    ASSERT_LE(first + d.t, symbols.size());
    const auto scores = reference(first, d.t);
    const auto posterior = reference_posterior(log_ps(scores));
    std::size_t i = 0;
    while (catalog->models[i]->name() != d.behavior) ++i;
    const auto& behavior = *catalog->models[i]->behavior_model();
    const double likelihood =
        augur::nonexclusive_likelihood(static_cast<double>(scores[i].log_p), d.t,
                                       behavior.expected_length, behavior.normalizer)
            .value;
    const std::string where = d.behavior + " " + d.state + " hypothesis " +
                              std::to_string(d.hypothesis) + " t " + std::to_string(d.t);
    EXPECT_NEAR(d.posterior, static_cast<double>(posterior[i]), 1e-9) << where;
    EXPECT_NEAR(d.likelihood, likelihood, 1e-9) << where;
  }
  // Enough of the life cycle to mean something: instances confirmed, and each started one ended.
  EXPECT_GT(states["confirmed"], 5u);
  EXPECT_EQ(states["started"], states["ended"] + states["abandoned"]);
  std::cout << "checked " << checked << " estimates and " << detections.size() << " detections ("
            << states["confirmed"] << " confirmed)\n";
}

}  // namespace

namespace {

// Density models (feature vectors) are spotted the same way, with a density filler: the mean of
// every state's density.
using augur::server::SpotEvent;
using augur::server::Spotter;

const nlohmann::json kTurnEncoder = {{"name", "track_features"}, {"features", {"turn_deg"}}};

/// A left-to-right density model of `turns` (each N(turn, 4²) in degrees).
nlohmann::json turns_model(const std::string& name, const std::vector<double>& turns) {
  const std::size_t n = turns.size();
  nlohmann::json pi = nlohmann::json::array(), A = nlohmann::json::array(),
                 emissions = nlohmann::json::array();
  for (std::size_t i = 0; i < n; ++i) {
    pi.push_back(i == 0 ? 1.0 : 0.0);
    nlohmann::json row = nlohmann::json::array();
    for (std::size_t j = 0; j < n; ++j) {
      row.push_back(i + 1 == n ? (j == i ? 1.0 : 0.0)
                               : (j == i ? 0.05 : (j == i + 1 ? 0.95 : 0.0)));
    }
    A.push_back(row);
    emissions.push_back({{"weights", {1.0}}, {"means", {{turns[i]}}}, {"variances", {{16.0}}}});
  }
  return {{"format", "augur.behavior/1"},
          {"name", name},
          {"version", "1"},
          {"description", "test"},
          {"encoder", kTurnEncoder},
          {"expected_length", static_cast<double>(n)},
          {"threshold", 1e-12},
          {"hmm", {{"pi", pi}, {"A", A}, {"emissions", emissions}}}};
}

const std::vector<double> kSquare = {90.0, 90.0, 90.0};
// Three more behaviors, so that the filler is not mostly the square's own states.
const std::map<std::string, std::vector<double>> kDensityModels = {{"square", kSquare},
                                                                   {"sharp", {150.0, 150.0}},
                                                                   {"uturn", {180.0, 180.0}},
                                                                   {"gentle", {10.0, 10.0}}};

augur::registry::Snapshot load_density_models() {
  const fs::path dir =
      fs::temp_directory_path() / ("augur-density-spotter-test-" + std::to_string(getpid()));
  fs::create_directories(dir);
  for (const auto& [name, turns] : kDensityModels) {
    std::ofstream(dir / (name + ".json")) << turns_model(name, turns).dump();
  }
  augur::registry::RegistryOptions options;
  options.watch = false;
  augur::registry::ModelRegistry registry(dir.string(), options);
  registry.start();
  auto snapshot = registry.snapshot();
  fs::remove_all(dir);
  EXPECT_EQ(snapshot->models.size(), kDensityModels.size());
  return snapshot;
}

/// log f(o) computed here: the mean of the nine states' N(μ, 16) densities.
double density_filler_log(double turn) {
  double sum = 0.0;
  int states = 0;
  for (const auto& [name, turns] : kDensityModels) {
    for (double mean : turns) {
      sum += std::exp(-(turn - mean) * (turn - mean) / 32.0) / std::sqrt(2.0 * M_PI * 16.0);
      ++states;
    }
  }
  return std::log(sum / states);
}

/// Feeds one turn a second (from t = 1 s) to a Spotter over the two density models.
std::vector<DetectionRecord> spot_turns(const std::vector<double>& turns,
                                        const RecognitionPolicy& policy) {
  const auto catalog = load_density_models();
  Spotter spotter(policy, catalog->models, 0, -1, 8);
  std::vector<DetectionRecord> detections;
  std::uint64_t failures = 0;
  for (std::size_t i = 0; i < turns.size(); ++i) {
    SpotEvent event;
    event.symbol = -1;
    event.features = Eigen::VectorXd::Constant(1, turns[i]);
    event.first_features = event.features;  // no log_leg_ratio to clear
    event.leg_start = static_cast<double>(i) + 0.5;
    event.leg_end = event.ended_before = static_cast<double>(i) + 1.0;
    event.stamp = Stamp::from_seconds(1.0 + static_cast<double>(i));
    spotter.observe(event, detections, failures);
    EXPECT_LE(spotter.num_hypotheses(), policy.max_hypotheses);
  }
  spotter.close(detections);
  EXPECT_EQ(failures, 0u);
  return detections;
}

// Three corners of 4° noise against nine filler states are about 3 log 3 = 3.3 nats. The symbol
// models' confirm_llr does not apply to density models.
RecognitionPolicy density_policy() {
  RecognitionPolicy policy;
  policy.start_llr = 0.5;
  policy.confirm_llr = 1000.0;
  policy.density_confirm_llr = 2.0;
  return policy;
}

std::vector<double> turn_noise(std::size_t n) {
  const double pattern[] = {35.0, -60.0, 40.0, -120.0, 45.0, -30.0, -90.0};  // no two 90s in a row
  std::vector<double> turns;
  for (std::size_t i = 0; i < n; ++i) turns.push_back(pattern[i % 7]);
  return turns;
}

TEST(DensitySpotter, FindsTheInstanceWithItsStartEndAndConfidence) {
  std::vector<double> turns = turn_noise(10);                    // 1..10 s
  for (double turn : {91.0, 87.0, 93.0}) turns.push_back(turn);  // 11, 12, 13 s
  for (double turn : turn_noise(10)) turns.push_back(turn);
  const auto detections = spot_turns(turns, density_policy());

  // The LLR of the square over the filler on its first k corners, computed here.
  const auto hmm = augur::density_hmm_from_json(turns_model("square", kSquare)["hmm"], "square");
  const std::vector<double> corners = {91.0, 87.0, 93.0};
  const auto llr = [&](int k) {
    augur::FeatureSequence first(k, 1);
    double filler = 0.0;
    for (int i = 0; i < k; ++i) {
      first(i, 0) = corners[static_cast<std::size_t>(i)];
      filler += density_filler_log(first(i, 0));
    }
    return augur::log_likelihood(hmm, first) - filler;
  };
  const auto logistic = [](double x) { return 1.0 / (1.0 + std::exp(-x)); };

  std::vector<const DetectionRecord*> confirmed, ended;
  for (const auto& d : detections) {
    if (d.state == "confirmed") confirmed.push_back(&d);
    if (d.state == "ended") ended.push_back(&d);
  }
  ASSERT_EQ(confirmed.size(), 1u);
  EXPECT_EQ(confirmed[0]->behavior, "square");
  EXPECT_DOUBLE_EQ(confirmed[0]->start.seconds(), 10.5);  // the leg before the first corner
  // Confirmed as soon as it is complete (2 of T_i = 3 corners, min_fraction 0.5) and strong.
  EXPECT_EQ(confirmed[0]->t, 2u);
  EXPECT_NEAR(confirmed[0]->confidence, logistic(llr(2)), 1e-12);
  ASSERT_EQ(ended.size(), 1u);
  EXPECT_EQ(ended[0]->hypothesis, confirmed[0]->hypothesis);
  // It ends after the third corner (where the next leg ends), with all three corners' LLR.
  EXPECT_EQ(ended[0]->t, 3u);
  EXPECT_DOUBLE_EQ(ended[0]->end.seconds(), 14.0);
  EXPECT_NEAR(ended[0]->confidence, logistic(llr(3)), 1e-12);
}

TEST(DensitySpotter, ConfirmsOnlyAboveItsConfirmThreshold) {
  std::vector<double> turns = turn_noise(5);
  for (double turn : {91.0, 87.0, 93.0}) turns.push_back(turn);
  for (double turn : turn_noise(5)) turns.push_back(turn);
  const auto hmm = augur::density_hmm_from_json(turns_model("square", kSquare)["hmm"], "square");
  augur::FeatureSequence corners(3, 1);
  corners << 91.0, 87.0, 93.0;
  const double llr = augur::log_likelihood(hmm, corners) - density_filler_log(91.0) -
                     density_filler_log(87.0) - density_filler_log(93.0);
  const auto confirmations = [&](double threshold) {
    RecognitionPolicy policy = density_policy();
    policy.density_confirm_llr = threshold;
    int count = 0;
    for (const auto& d : spot_turns(turns, policy)) count += d.state == "confirmed" ? 1 : 0;
    return count;
  };
  EXPECT_EQ(confirmations(llr + 0.01), 0);  // just out of reach, even with all three corners
  EXPECT_EQ(confirmations(llr - 0.01), 1);  // just within
}

TEST(DensitySpotter, NoiseAloneConfirmsNothing) {
  for (const auto& d : spot_turns(turn_noise(2000), density_policy())) {
    EXPECT_NE(d.state, "confirmed");
  }
}

// A turn astronomically far from every mean makes every density and the filler -inf: the
// hypotheses become impossible, nothing is NaN, and spotting goes on after it.
TEST(DensitySpotter, AnImpossibleTurnGivesNoNaN) {
  std::vector<double> turns = {90.0, 1e200, 90.0, 90.0, 90.0};
  for (double turn : turn_noise(5)) turns.push_back(turn);
  const auto detections = spot_turns(turns, density_policy());
  int confirmed = 0;
  for (const auto& d : detections) {
    EXPECT_FALSE(std::isnan(d.confidence)) << d.state;
    EXPECT_FALSE(std::isnan(d.likelihood)) << d.state;
    confirmed += d.state == "confirmed" ? 1 : 0;
  }
  EXPECT_EQ(confirmed, 1);  // the three corners after the impossible one
}

}  // namespace
