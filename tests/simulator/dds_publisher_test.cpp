// dds_publisher_test.cpp: a real Cyclone DDS subscriber on loopback receives what the simulator publishes.
#include "augur/sim/dds_publisher.hpp"

#include <dds/dds.h>
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>

#include "augur/dds/participant.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "augur/sim/continuous.hpp"

namespace augur::sim {
namespace {

constexpr dds_domainid_t kDomain = 40;  // simulator tests use domains 40-49

// Waits until `pred` holds, for at most `seconds`.
template <typename Pred>
bool wait_for(Pred pred, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return pred();
}

class DdsPublisherTest : public ::testing::Test {
 protected:
  // The subscriber's participant owns the domain, on the project's loopback config file.
  dds_entity_t reader(const dds_topic_descriptor_t* desc, const char* name) {
    const dds::Qos qos = dds::lossless_reader_qos();
    return dds_create_reader(participant_.handle(), participant_.topic(desc, name), qos.get(), nullptr);
  }

  dds::Participant participant_{kDomain, AUGUR_DDS_CONFIG};
};

// TrackArray samples published on rt/augur/tracks arrive intact at a reliable subscriber, and
// LaserScan and GroundTruth on their topics.
TEST_F(DdsPublisherTest, SubscriberReceivesTracksScanAndTruth) {
  const dds_entity_t tracks_reader = reader(&augur_msgs_msg_dds__TrackArray__desc, dds::kTracksTopic);
  const dds_entity_t scan_reader = reader(&sensor_msgs_msg_dds__LaserScan__desc, dds::kScanTopic);
  const dds_entity_t truth_reader = reader(&augur_msgs_msg_dds__GroundTruth__desc, dds::kGroundTruthTopic);
  ASSERT_GT(tracks_reader, 0);
  DdsPublisher pub(kDomain, "");  // the built-in loopback config; the domain exists already
  ASSERT_TRUE(wait_for([&] { return pub.track_subscribers() >= 1; }, 10.0)) << "no reader matched";

  TrackEstimate tr;
  tr.id = 42;
  tr.x = 1.25;
  tr.y = -3.5;
  tr.vx = 0.2;
  tr.vy = -0.1;
  for (int k = 0; k < 16; ++k) tr.covariance[static_cast<size_t>(k)] = 0.01 * k;
  const std::vector<TrackEstimate> tracks{tr};
  LaserScan scan;
  scan.stamp = 12.5;
  scan.angle_min = -3.0;
  scan.angle_increment = 0.5;
  scan.range_min = 0.1;
  scan.range_max = 10.0;
  scan.scan_time = 0.1;
  scan.ranges = {1.0f, 2.0f, 3.0f};
  Frame f;
  f.t = 12.5;
  f.episode = 3;
  f.scan = &scan;
  f.tracks = &tracks;
  f.truth.pose = {1.2, -3.4, 0.5};
  f.truth.behavior = "triangle";
  f.truth.fraction = 0.25;
  pub.frame(f);

  void* samples[1] = {nullptr};
  dds_sample_info_t info[1];
  ASSERT_TRUE(wait_for([&] { return dds_take(tracks_reader, samples, info, 1, 1) == 1; }, 10.0));
  const auto* msg = static_cast<augur_msgs_msg_dds__TrackArray_*>(samples[0]);
  EXPECT_EQ(msg->header.stamp.sec, 12);
  EXPECT_EQ(msg->header.stamp.nanosec, 500000000u);
  EXPECT_STREQ(msg->header.frame_id, "map");
  ASSERT_EQ(msg->tracks._length, 1u);
  EXPECT_EQ(msg->tracks._buffer[0].agent_id, 42u);
  EXPECT_EQ(msg->tracks._buffer[0].x, 1.25);
  EXPECT_EQ(msg->tracks._buffer[0].vy, -0.1);
  EXPECT_EQ(msg->tracks._buffer[0].covariance[15], 0.15);
  dds_return_loan(tracks_reader, samples, 1);

  samples[0] = nullptr;
  ASSERT_TRUE(wait_for([&] { return dds_take(scan_reader, samples, info, 1, 1) == 1; }, 10.0));
  const auto* s = static_cast<sensor_msgs_msg_dds__LaserScan_*>(samples[0]);
  ASSERT_EQ(s->ranges._length, 3u);
  EXPECT_EQ(s->ranges._buffer[2], 3.0f);
  EXPECT_FLOAT_EQ(s->angle_max, -3.0f + 2 * 0.5f);
  dds_return_loan(scan_reader, samples, 1);

  samples[0] = nullptr;
  ASSERT_TRUE(wait_for([&] { return dds_take(truth_reader, samples, info, 1, 1) == 1; }, 10.0));
  const auto* g = static_cast<augur_msgs_msg_dds__GroundTruth_*>(samples[0]);
  EXPECT_STREQ(g->behavior, "triangle");
  EXPECT_EQ(g->episode, 3u);
  EXPECT_EQ(g->fraction, 0.25);
  dds_return_loan(truth_reader, samples, 1);
}

// Publishes every frame and segment, and keeps the segments to compare with what arrives.
struct TeeSink : FrameSink {
  explicit TeeSink(DdsPublisher& publisher) : publisher(publisher) {}
  void frame(const Frame& f) override { publisher.frame(f); }
  void segment(const TruthSegment& s) override {
    publisher.segment(s);
    sent.push_back(s);
  }
  DdsPublisher& publisher;
  std::vector<TruthSegment> sent;
};

// A continuous run with two agents: a lossless reader on rt/augur/truth (its own domain, 44)
// receives every truth segment the simulation ended, with the same fields and stamps.
TEST(DdsTruthSegments, ReaderReceivesEverySegmentOfAContinuousRun) {
  constexpr dds_domainid_t kTruthDomain = 44;
  dds::Participant participant(kTruthDomain, AUGUR_DDS_CONFIG);
  const dds::Qos qos = dds::lossless_reader_qos();
  const dds_entity_t reader = dds_create_reader(
      participant.handle(),
      participant.topic(&augur_msgs_msg_dds__TruthSegment__desc, dds::kTruthTopic), qos.get(),
      nullptr);
  ASSERT_GT(reader, 0);
  DdsPublisher publisher(kTruthDomain, "", false);
  // The truth reader must match the truth writer before the run publishes.
  ASSERT_TRUE(wait_for(
      [&] {
        dds_subscription_matched_status_t status{};
        return dds_get_subscription_matched_status(reader, &status) == 0 &&
               status.current_count > 0;
      },
      10.0));
  const World world = World::load(AUGUR_SIM_DIR "/worlds/office.json");
  const BehaviorLibrary library = BehaviorLibrary::load(AUGUR_SIM_DIR "/data/behaviors.json");
  ContinuousSimulation sim(world, library, SimConfig{}, 2, 8);
  TeeSink sink(publisher);
  sim.run(60.0, &sink);
  ASSERT_GE(sink.sent.size(), 4u);

  std::vector<TruthSegment> received;
  const auto seconds = [](const dds::Time& t) { return t.sec + 1e-9 * t.nanosec; };
  ASSERT_TRUE(wait_for(
      [&] {
        void* samples[16] = {nullptr};
        dds_sample_info_t info[16];
        const int n = dds_take(reader, samples, info, 16, 16);
        for (int i = 0; i < n; ++i) {
          if (!info[i].valid_data) continue;
          const auto* m = static_cast<const dds::TruthSegment*>(samples[i]);
          EXPECT_EQ(seconds(m->header.stamp), seconds(m->end));
          received.push_back(
              {m->agent, m->track_id, m->behavior, seconds(m->start), seconds(m->end)});
        }
        if (n > 0) dds_return_loan(reader, samples, n);
        return received.size() >= sink.sent.size();
      },
      10.0));
  ASSERT_EQ(received.size(), sink.sent.size());
  for (std::size_t i = 0; i < received.size(); ++i) {
    EXPECT_EQ(received[i].agent, sink.sent[i].agent) << i;
    EXPECT_EQ(received[i].track_id, sink.sent[i].track_id) << i;
    EXPECT_EQ(received[i].behavior, sink.sent[i].behavior) << i;
    EXPECT_NEAR(received[i].start, sink.sent[i].start, 1e-9) << i;
    EXPECT_NEAR(received[i].end, sink.sent[i].end, 1e-9) << i;
  }
}

}  // namespace
}  // namespace augur::sim
