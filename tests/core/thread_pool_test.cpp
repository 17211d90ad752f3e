// thread_pool_test.cpp: the caller-owned pool runs each task on the threads asked for, rethrows
// a task's exception, and serves core's batch functions with their results unchanged.
#include "augur/core/thread_pool.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <random>
#include <set>
#include <stdexcept>
#include <thread>

#include "augur/core/algorithms.hpp"
#include "augur/core/baum_welch.hpp"
#include "batch_work.hpp"
#include "test_support.hpp"

namespace augur {
namespace {

// run(count, task) calls task once on each of min(count, size()) distinct threads, the caller's
// among them, run after run on the same workers.
TEST(ThreadPool, RunsTheTaskOnceOnEachThreadAskedFor) {
  ThreadPool pool(3);
  EXPECT_EQ(pool.size(), 3);
  std::set<std::thread::id> first_ids;
  for (int count : {1, 2, 3, 5, 3, 2}) {
    std::mutex mutex;
    std::set<std::thread::id> ids;
    std::atomic<int> calls{0};
    // Every task waits until all of them started, so one thread cannot serve two of them.
    const int expected = std::min(count, 3);
    pool.run(count, [&] {
      ++calls;
      while (calls.load() < expected) std::this_thread::yield();
      std::lock_guard<std::mutex> lock(mutex);
      ids.insert(std::this_thread::get_id());
    });
    EXPECT_EQ(calls.load(), expected) << "count " << count;
    EXPECT_EQ(ids.size(), static_cast<std::size_t>(expected)) << "count " << count;
    EXPECT_EQ(ids.count(std::this_thread::get_id()), 1u);
    if (count == 3) {
      if (first_ids.empty()) first_ids = ids;
      EXPECT_EQ(ids, first_ids);  // the same threads, not new ones
    }
  }
}

// A task's exception reaches the caller after every task returned; the pool stays usable.
TEST(ThreadPool, RethrowsATaskExceptionAndStaysUsable) {
  ThreadPool pool(2);
  std::atomic<int> finished{0};
  try {
    pool.run(2, [&] {
      ++finished;
      if (finished.load() == 1) throw std::runtime_error("task failed");
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "task failed");
  }
  EXPECT_EQ(finished.load(), 2);
  std::atomic<int> calls{0};
  pool.run(2, [&] { ++calls; });
  EXPECT_EQ(calls.load(), 2);
  EXPECT_THROW(ThreadPool(0), std::invalid_argument);
}

// longest_first gives std::stable_sort's order (longest first, ties by index) on every path:
// equal lengths, a narrow range (counting sort) and a wide one.
TEST(BatchWork, LongestFirstIsTheStableSortOrder) {
  std::mt19937_64 rng(5);
  for (std::size_t spread : {std::size_t{1}, std::size_t{7}, std::size_t{100000}}) {
    for (std::size_t count : {std::size_t{0}, std::size_t{1}, std::size_t{50}, std::size_t{3000}}) {
      std::vector<std::size_t> lengths(count);
      for (std::size_t& length : lengths) length = 3 + rng() % spread;
      std::vector<std::size_t> expected(count);
      for (std::size_t s = 0; s < count; ++s) expected[s] = s;
      std::stable_sort(expected.begin(), expected.end(),
                       [&](std::size_t x, std::size_t y) { return lengths[x] > lengths[y]; });
      EXPECT_EQ(detail::longest_first(count, [&](std::size_t s) { return lengths[s]; }), expected)
          << "spread " << spread << ", count " << count;
    }
  }
}

// Batch scoring and Baum-Welch on a caller's pool give the bits of one thread.
TEST(ThreadPool, BatchFunctionsOnAPoolGiveTheSingleThreadBits) {
  std::mt19937_64 rng(8);
  const Hmm hmm = test::random_sparse_hmm(5, 6, rng, 0.2);
  const std::vector<Sequence> sequences = test::lane_test_sequences(hmm, rng, 300, 60);
  ThreadPool pool(2);
  const std::vector<double> alone = log_likelihoods(hmm, sequences, 1);
  const std::vector<double> pooled = log_likelihoods(hmm, sequences, pool);
  ASSERT_EQ(alone.size(), pooled.size());
  for (std::size_t s = 0; s < alone.size(); ++s) {
    EXPECT_TRUE(test::same_bits(alone[s], pooled[s])) << "sequence " << s;
  }
  BaumWelchOptions options;
  options.max_iterations = 3;
  const BaumWelchResult one = baum_welch(hmm, sequences, options);
  options.pool = &pool;
  options.threads = 1;  // ignored: the pool decides
  const BaumWelchResult on_pool = baum_welch(hmm, sequences, options);
  ASSERT_EQ(one.loglik_history.size(), on_pool.loglik_history.size());
  for (std::size_t k = 0; k < one.loglik_history.size(); ++k) {
    EXPECT_TRUE(test::same_bits(one.loglik_history[k], on_pool.loglik_history[k]));
  }
  EXPECT_EQ(one.model.A(), on_pool.model.A());
  EXPECT_EQ(one.model.B(), on_pool.model.B());
  EXPECT_EQ(one.model.pi(), on_pool.model.pi());
}

}  // namespace
}  // namespace augur
