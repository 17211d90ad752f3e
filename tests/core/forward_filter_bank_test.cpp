// forward_filter_bank_test.cpp: every slot of a ForwardFilterBank equals, bit for bit, a
// ForwardFilter fed the same symbols, however slots open, close and come back.
#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <random>

#include "augur/core/forward_filter.hpp"
#include "test_support.hpp"

namespace augur {
namespace {

std::uint64_t slot_bits(double value) {
  std::uint64_t out = 0;
  std::memcpy(&out, &value, sizeof out);
  return out;
}

/// Everything a slot shows against the filter it stands for, to the bit.
void expect_slot_equals_filter(const ForwardFilterBank& bank, std::size_t slot,
                               const ForwardFilter& filter, const Hmm& hmm,
                               const std::string& where) {
  ASSERT_EQ(bank.length(slot), filter.length()) << where;
  ASSERT_EQ(bank.impossible(slot), filter.impossible()) << where;
  ASSERT_EQ(bank.log_space_steps(slot), filter.log_space_steps()) << where;
  ASSERT_EQ(slot_bits(bank.log_likelihood(slot)), slot_bits(filter.log_likelihood())) << where;
  for (int i = 0; i < hmm.num_states(); ++i) {
    ASSERT_EQ(slot_bits(bank.state_probabilities(slot)[i]),
              slot_bits(filter.state_probabilities()(i)))
        << where << ", state " << i;
  }
  std::vector<double> next(static_cast<std::size_t>(hmm.num_symbols()));
  bank.predict_next_symbol(slot, next.data());
  const Eigen::VectorXd expected = filter.predict_next_symbol();
  for (int o = 0; o < hmm.num_symbols(); ++o) {
    ASSERT_EQ(slot_bits(next[static_cast<std::size_t>(o)]), slot_bits(expected(o)))
        << where << ", symbol " << o;
    ASSERT_EQ(slot_bits(bank.predict_symbol(slot, o)), slot_bits(filter.predict_symbol(o)))
        << where << ", symbol " << o;
  }
}

// Slots open at random events and close at random (some ten open at a time), under models of 1 to
// 20 states (the fixed steps up to 16 and the general one beyond), sparse enough that uniformly
// drawn symbols make some slots impossible.
TEST(ForwardFilterBank, EverySlotEqualsItsOwnFilterBitForBit) {
  std::mt19937_64 rng(41);
  for (int trial = 0; trial < 24; ++trial) {
    const int n = 1 + trial % 20;
    const int m = 2 + trial % 7;
    const Hmm hmm = test::random_sparse_hmm(n, m, rng, 0.25);
    ForwardFilterBank bank(hmm);
    std::map<std::size_t, std::unique_ptr<ForwardFilter>> filters;  // by slot
    std::uniform_int_distribution<int> symbol_of(0, m - 1);
    std::bernoulli_distribution opens(0.5), closes(0.05);
    std::size_t impossible_seen = 0;
    for (int t = 0; t < 150; ++t) {
      const int symbol = symbol_of(rng);
      bank.add_to_all(symbol);
      for (auto& [slot, filter] : filters) filter->add(symbol);
      if (opens(rng)) {
        const std::size_t slot = bank.open();
        ASSERT_EQ(filters.count(slot), 0u);
        filters[slot] = std::make_unique<ForwardFilter>(hmm);
        expect_slot_equals_filter(bank, slot, *filters[slot], hmm, "a new slot");
        const int first = symbol_of(rng);  // a hypothesis's first event has its own symbol
        bank.add(slot, first);
        filters[slot]->add(first);
      }
      for (auto it = filters.begin(); it != filters.end();) {
        if (closes(rng)) {
          bank.close(it->first);
          it = filters.erase(it);
        } else {
          ++it;
        }
      }
      ASSERT_EQ(bank.num_open(), filters.size());
      for (const auto& [slot, filter] : filters) {
        expect_slot_equals_filter(bank, slot, *filter, hmm,
                                  "trial " + std::to_string(trial) + ", t " + std::to_string(t) +
                                      ", slot " + std::to_string(slot));
        if (filter->impossible()) ++impossible_seen;
      }
    }
    if (trial == 0) {
      EXPECT_GT(impossible_seen, 0u) << "the sparse models should rule some out";
    }
  }
}

// Under test::log_space_hmm() a slot steps in log space exactly where the filter does, with the
// same bits.
TEST(ForwardFilterBank, LogSpaceStepsAsTheFilterTakesThem) {
  const Hmm hmm = test::log_space_hmm();
  ForwardFilterBank bank(hmm);
  const std::size_t first = bank.open();
  const std::size_t second = bank.open();
  ForwardFilter filter(hmm);
  for (int symbol : {0, 1, 1, 2}) {
    bank.add(first, symbol);
    filter.add(symbol);
  }
  EXPECT_EQ(bank.log_space_steps(first), 3u);
  expect_slot_equals_filter(bank, first, filter, hmm, "the log-space slot");
  // The other slot saw nothing and is untouched; reopened, a slot is as new.
  expect_slot_equals_filter(bank, second, ForwardFilter(hmm), hmm, "the idle slot");
  bank.close(first);
  const std::size_t again = bank.open();
  EXPECT_EQ(again, first);
  expect_slot_equals_filter(bank, again, ForwardFilter(hmm), hmm, "the reopened slot");
}

// Five slots stepped together where every step after the first must leave the linear range: each
// takes the filter's log-space step, with the filter's bits.
TEST(ForwardFilterBank, SlotsSteppedTogetherTakeLogSpaceSteps) {
  const Hmm hmm = test::log_space_hmm();
  ForwardFilterBank bank(hmm);
  std::vector<std::size_t> slots;
  std::vector<ForwardFilter> filters;
  for (int k = 0; k < 5; ++k) {
    slots.push_back(bank.open());
    filters.emplace_back(hmm);
  }
  for (int symbol : {0, 1, 1, 2}) {
    bank.add_to_all(symbol);
    for (ForwardFilter& filter : filters) filter.add(symbol);
    for (std::size_t k = 0; k < slots.size(); ++k)
      expect_slot_equals_filter(bank, slots[k], filters[k], hmm, "slot " + std::to_string(k));
  }
  EXPECT_EQ(bank.log_space_steps(slots[4]), 3u);
}

// A symbol out of range throws with the range and changes no slot.
TEST(ForwardFilterBank, OutOfRangeSymbolThrowsAndChangesNothing) {
  std::mt19937_64 rng(3);
  const Hmm hmm = test::random_sparse_hmm(4, 3, rng);
  ForwardFilterBank bank(hmm);
  const std::size_t slot = bank.open();
  bank.add_to_all(1);
  ForwardFilter filter(hmm);
  filter.add(1);
  for (int bad : {3, -1}) {
    EXPECT_THROW(bank.add_to_all(bad), std::out_of_range);
    EXPECT_THROW(bank.add(slot, bad), std::out_of_range);
  }
  try {
    bank.add_to_all(3);
  } catch (const std::out_of_range& e) {
    EXPECT_STREQ(e.what(), "symbol 3 is out of range, expected 0..2 (M = 3)");
  }
  expect_slot_equals_filter(bank, slot, filter, hmm, "after the bad symbols");
}

}  // namespace
}  // namespace augur
