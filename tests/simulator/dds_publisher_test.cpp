// dds_publisher_test.cpp: a real Cyclone DDS subscriber on loopback receives what the simulator publishes.
#include "augur/sim/dds_publisher.hpp"

#include <chrono>
#include <thread>

#include <dds/dds.h>
#include <gtest/gtest.h>

#include "augur/dds/participant.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"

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

}  // namespace
}  // namespace augur::sim
