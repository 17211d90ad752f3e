// worker_pool_test.cpp: the worker queues' bound in bytes of queued input, the per-worker
// sinks, and workers that read an input of their own beside their queue.
#include "worker_pool.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace augur::server {
namespace {

using namespace std::chrono_literals;

/// Counts flushes; publishes nothing (the tests post no catalogue, so no estimate is made).
class CountingSink : public EstimateSink {
 public:
  void publish(const EstimateRecord&) override {}
  void publish(const DetectionRecord&) override {}
  void flush() override { flushes.fetch_add(1); }
  std::atomic<int> flushes{0};
};

/// A latch a ShardTask waits on, so that a worker stays busy until the test opens it.
class Gate {
 public:
  void wait() {
    std::unique_lock<std::mutex> lock(mutex_);
    opened_.wait(lock, [this] { return open_; });
  }
  void open() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      open_ = true;
    }
    opened_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable opened_;
  bool open_ = false;
};

TrackBatch batch_of(std::size_t tracks) {
  TrackBatch batch;
  batch.tracks.resize(tracks);
  for (std::size_t i = 0; i < tracks; ++i) batch.tracks[i].agent_id = i + 1;
  return batch;
}

DaemonConfig one_worker() {
  DaemonConfig config;
  config.models_dir = "unused";
  config.workers = 1;
  return config;
}

TEST(WorkerPool, QueuedTracksAreBoundedInBytesNotMessages) {
  CountingSink sink;
  const std::size_t budget = 1000 * sizeof(TrackInput);  // room for 1000 queued tracks
  WorkerPool pool(one_worker(), std::vector<EstimateSink*>{&sink}, budget);
  Gate gate;
  std::atomic<bool> busy{false};
  pool.post(0, ShardTask{[&](Shard&) {
              busy = true;
              gate.wait();
            }});
  while (!busy) std::this_thread::sleep_for(1ms);

  // Two messages of 400 tracks fit (800 tracks queued); the third would make 1200.
  pool.post(0, batch_of(400));
  pool.post(0, batch_of(400));
  EXPECT_EQ(pool.queued_bytes(0), 800 * sizeof(TrackInput));
  std::atomic<bool> third_posted{false};
  std::thread producer([&] {
    pool.post(0, batch_of(400));
    third_posted = true;
  });
  std::this_thread::sleep_for(300ms);
  EXPECT_FALSE(third_posted) << "post() must wait while the queue holds its budget of tracks";
  EXPECT_EQ(pool.queued_bytes(0), 800 * sizeof(TrackInput));

  gate.open();  // the worker drains: room again
  producer.join();
  EXPECT_TRUE(third_posted);
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (pool.queued_bytes(0) != 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(1ms);
  EXPECT_EQ(pool.queued_bytes(0), 0u);
}

TEST(WorkerPool, AMessageLargerThanTheBudgetStillPassesAlone) {
  CountingSink sink;
  WorkerPool pool(one_worker(), std::vector<EstimateSink*>{&sink}, 10 * sizeof(TrackInput));
  pool.post(0, batch_of(5000));  // an empty queue takes any one message: no deadlock
  pool.post(0, batch_of(5000));  // waits for the first to be handled, then goes in
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (pool.queued_bytes(0) != 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(1ms);
  EXPECT_EQ(pool.queued_bytes(0), 0u);
}

TEST(WorkerPool, EachWorkerFlushesItsOwnSinkAfterEveryMessage) {
  DaemonConfig config = one_worker();
  config.workers = 2;
  CountingSink first, second;
  WorkerPool pool(config, std::vector<EstimateSink*>{&first, &second});
  for (int i = 0; i < 3; ++i) pool.post(0, batch_of(1));
  pool.post(1, batch_of(1));
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while ((first.flushes < 3 || second.flushes < 1) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(1ms);
  pool.stop();
  EXPECT_GE(first.flushes.load(), 3);
  EXPECT_GE(second.flushes.load(), 1);
}

/// A WorkerInput that hands out the batches the test gives it, and whose wait() ends only on
/// wake() (never on its timeout), so that a post() that failed to wake the worker shows.
class ScriptedInput : public WorkerInput {
 public:
  void give(TrackBatch batch) {
    std::lock_guard<std::mutex> lock(mutex_);
    batches_.push_back(std::move(batch));
  }
  bool take(TrackBatch& batch) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (batches_.empty()) return false;
    for (const TrackInput& track : batches_.front().tracks) batch.tracks.push_back(track);
    batches_.erase(batches_.begin());
    return !batches_.empty();
  }
  void wait(std::chrono::nanoseconds) override {
    std::unique_lock<std::mutex> lock(mutex_);
    waits.fetch_add(1);
    woken_.wait(lock, [this] { return wake_ || !batches_.empty(); });
    wake_ = false;
  }
  void wake() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      wake_ = true;
    }
    woken_.notify_all();
  }
  std::atomic<int> waits{0};

 private:
  std::mutex mutex_;
  std::condition_variable woken_;
  bool wake_ = false;
  std::vector<TrackBatch> batches_;
};

template <class Condition>
bool within_5s(const Condition& condition) {
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

TEST(WorkerPool, AWorkerWithAnInputHandlesItsTracksAndIsWokenByPost) {
  DaemonConfig config = one_worker();
  config.workers = 2;
  CountingSink first, second;
  ScriptedInput first_input, second_input;
  WorkerPool pool(config, std::vector<EstimateSink*>{&first, &second},
                  WorkerPool::kQueueBudgetBytes,
                  std::vector<WorkerInput*>{&first_input, &second_input});
  first_input.give(batch_of(3));
  first_input.give(batch_of(4));
  first_input.wake();
  ASSERT_TRUE(within_5s([&] { return pool.counters(0).tracks.load() == 7; }));
  EXPECT_EQ(pool.counters(1).tracks.load(), 0u);  // the other worker's input had nothing

  // Both workers now sleep in their input's wait(), which only wake() ends: a posted task runs.
  ASSERT_TRUE(within_5s([&] { return first_input.waits > 0 && second_input.waits > 0; }));
  std::atomic<int> ran{0};
  pool.post(1, ShardTask{[&](Shard&) { ran.fetch_add(1); }});
  pool.post(0, batch_of(2));  // queued tracks still go through the queue
  EXPECT_TRUE(within_5s([&] { return ran.load() == 1; }));
  EXPECT_TRUE(within_5s([&] { return pool.counters(0).tracks.load() == 9; }));
  pool.stop();  // wakes both waits: returns
}

TEST(WorkerPool, InputsMustBeOnePerWorkerThread) {
  CountingSink sink;
  ScriptedInput input;
  DaemonConfig inline_config = one_worker();
  inline_config.workers = 0;
  EXPECT_THROW(WorkerPool(inline_config, std::vector<EstimateSink*>{&sink},
                          WorkerPool::kQueueBudgetBytes, std::vector<WorkerInput*>{&input}),
               std::invalid_argument);
  DaemonConfig two = one_worker();
  two.workers = 2;
  CountingSink other;
  EXPECT_THROW(WorkerPool(two, std::vector<EstimateSink*>{&sink, &other},
                          WorkerPool::kQueueBudgetBytes, std::vector<WorkerInput*>{&input}),
               std::invalid_argument);
}

}  // namespace
}  // namespace augur::server
