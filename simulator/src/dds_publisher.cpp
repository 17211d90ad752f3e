// dds_publisher.cpp: Cyclone DDS writers for tracks, scans and ground truth, on the binding in schemas/.
#include "augur/sim/dds_publisher.hpp"

#include <cmath>

#include "augur/dds/participant.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "augur/sim/error.hpp"

namespace augur::sim {
namespace {

// SimError 141 names the DDS call; the binding's own errors become the same id.
dds_entity_t check(dds_entity_t rc, const char* call) {
  if (rc < 0) throw SimError(141, "dds", std::string(call) + " failed: " + dds_strretcode(rc));
  return rc;
}

builtin_interfaces_msg_dds__Time_ to_time(double t) {
  const double sec = std::floor(t);
  builtin_interfaces_msg_dds__Time_ stamp;
  stamp.sec = static_cast<int32_t>(sec);
  stamp.nanosec = static_cast<uint32_t>(std::min(999999999.0, std::round((t - sec) * 1e9)));
  return stamp;
}

// The generated types hold char*; dds_write only reads them.
char* text(const char* s) { return const_cast<char*>(s); }

std::unique_ptr<dds::Participant> make_participant(std::uint32_t domain, const std::string& config_file) {
  try {
    return std::make_unique<dds::Participant>(domain, config_file);
  } catch (const augur::Error& e) {
    throw SimError(141, "dds", e.what());
  }
}

}  // namespace

DdsPublisher::DdsPublisher(std::uint32_t domain, const std::string& config_file, bool publish_scan, bool lossless)
    : participant_(make_participant(domain, config_file)), publish_scan_(publish_scan) {
  const dds::Qos sensor_qos = dds::sensor_writer_qos();
  const dds::Qos lossless_qos = dds::input_stream_qos();
  const auto make_writer = [&](const dds_topic_descriptor_t* desc, const char* name, const dds::Qos& qos) {
    const dds_entity_t topic = check(dds_create_topic(participant_->handle(), desc, name, nullptr, nullptr), "dds_create_topic");
    return check(dds_create_writer(participant_->handle(), topic, qos.get(), nullptr), "dds_create_writer");
  };
  tracks_writer_ = make_writer(&augur_msgs_msg_dds__TrackArray__desc, dds::kTracksTopic, lossless ? lossless_qos : sensor_qos);
  scan_writer_ = make_writer(&sensor_msgs_msg_dds__LaserScan__desc, dds::kScanTopic, sensor_qos);
  truth_writer_ = make_writer(&augur_msgs_msg_dds__GroundTruth__desc, dds::kGroundTruthTopic, sensor_qos);
  segment_writer_ = make_writer(&augur_msgs_msg_dds__TruthSegment__desc, dds::kTruthTopic,
                                dds::event_writer_qos());
}

DdsPublisher::~DdsPublisher() = default;

void DdsPublisher::frame(const Frame& f) {
  publish_tracks(f.t, *f.tracks);
  if (publish_scan_) publish_scan(*f.scan);
  if (f.agents == nullptr) {
    publish_truth(f.t, f.episode, f.truth);
  } else {
    for (const auto& truth : *f.agents) publish_truth(f.t, truth.instance, truth);
  }
}

void DdsPublisher::segment(const TruthSegment& s) {
  publish_segment(s);
}

void DdsPublisher::publish_segment(const TruthSegment& s) {
  augur_msgs_msg_dds__TruthSegment_ msg{};
  msg.header.stamp = to_time(s.end);
  msg.header.frame_id = text("map");
  msg.agent = s.agent;
  msg.track_id = s.track_id;
  msg.behavior = text(s.behavior.c_str());
  msg.start = to_time(s.start);
  msg.end = to_time(s.end);
  check(dds_write(segment_writer_, &msg), "dds_write(rt/augur/truth)");
}

void DdsPublisher::publish_tracks(double t, const std::vector<TrackEstimate>& tracks) {
  std::vector<augur_msgs_msg_dds__Track_> buffer(tracks.size());
  for (size_t i = 0; i < tracks.size(); ++i) {
    buffer[i].agent_id = tracks[i].id;
    buffer[i].x = tracks[i].x;
    buffer[i].y = tracks[i].y;
    buffer[i].vx = tracks[i].vx;
    buffer[i].vy = tracks[i].vy;
    for (size_t k = 0; k < 16; ++k) buffer[i].covariance[k] = tracks[i].covariance[k];
  }
  augur_msgs_msg_dds__TrackArray_ msg{};
  msg.header.stamp = to_time(t);
  msg.header.frame_id = text("map");
  msg.tracks._length = msg.tracks._maximum = static_cast<uint32_t>(buffer.size());
  msg.tracks._buffer = buffer.data();
  msg.tracks._release = false;
  check(dds_write(tracks_writer_, &msg), "dds_write(rt/augur/tracks)");
}

void DdsPublisher::publish_scan(const LaserScan& scan) {
  sensor_msgs_msg_dds__LaserScan_ msg{};
  msg.header.stamp = to_time(scan.stamp);
  msg.header.frame_id = text("observer_laser");
  msg.angle_min = static_cast<float>(scan.angle_min);
  msg.angle_increment = static_cast<float>(scan.angle_increment);
  msg.angle_max = static_cast<float>(scan.angle_min + scan.angle_increment * (static_cast<double>(scan.ranges.size()) - 1));
  msg.time_increment = 0.0f;  // the simulated scan is taken at one instant
  msg.scan_time = static_cast<float>(scan.scan_time);
  msg.range_min = static_cast<float>(scan.range_min);
  msg.range_max = static_cast<float>(scan.range_max);
  msg.ranges._length = msg.ranges._maximum = static_cast<uint32_t>(scan.ranges.size());
  msg.ranges._buffer = const_cast<float*>(scan.ranges.data());
  msg.ranges._release = false;
  check(dds_write(scan_writer_, &msg), "dds_write(rt/augur/scan)");
}

void DdsPublisher::publish_truth(double t, std::uint32_t episode, const GroundTruthSample& truth) {
  augur_msgs_msg_dds__GroundTruth_ msg{};
  msg.header.stamp = to_time(t);
  msg.header.frame_id = text("map");
  msg.agent_id = truth.agent_id;
  msg.x = truth.pose.x;
  msg.y = truth.pose.y;
  msg.theta = truth.pose.theta;
  msg.vx = truth.velocity.x;
  msg.vy = truth.velocity.y;
  msg.behavior = text(truth.behavior.c_str());
  msg.episode = episode;
  msg.fraction = truth.fraction;
  check(dds_write(truth_writer_, &msg), "dds_write(rt/augur/ground_truth)");
}

std::uint32_t DdsPublisher::track_subscribers() const {
  dds_publication_matched_status_t status{};
  check(dds_get_publication_matched_status(tracks_writer_, &status), "dds_get_publication_matched_status");
  return status.current_count;
}

}  // namespace augur::sim
