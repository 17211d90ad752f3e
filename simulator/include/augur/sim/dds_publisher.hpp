// dds_publisher.hpp: publishes tracks, laser scans and ground truth over Cyclone DDS (augur::sim_dds).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "augur/sim/frame.hpp"

namespace augur::dds {
class Participant;
}

namespace augur::sim {

/// A FrameSink that writes each frame to DDS, in the ROS 2 naming of schemas/augur.idl:
///  - rt/augur/tracks        augur_msgs::msg::dds_::TrackArray_   (frame_id "map")
///  - rt/augur/scan          sensor_msgs::msg::dds_::LaserScan_   (frame_id "observer_laser")
///  - rt/augur/ground_truth  augur_msgs::msg::dds_::GroundTruth_  (frame_id "map"), one per agent
///  - rt/augur/truth         augur_msgs::msg::dds_::TruthSegment_ (continuous mode, as each ends;
///                           augur::dds::event_writer_qos, so a scorer loses none)
/// Topic names, QoS (augur::dds::sensor_writer_qos) and the participant come from the binding in
/// schemas/, as for every other program. Stamps are simulated time.
///
/// @throws SimError 141 when a DDS call fails, naming the call and dds_strretcode().
class DdsPublisher : public FrameSink {
 public:
  /// `config_file` is a Cyclone DDS config file for `domain`; empty means the built-in
  /// loopback-only config. If the domain already exists in this process, it is used as it is.
  /// `lossless` writes tracks as augurd's input QoS (keep-all, blocking) instead, so a
  /// simulation faster than real time never outruns the daemon (the experiment).
  DdsPublisher(std::uint32_t domain, const std::string& config_file, bool publish_scan = true,
               bool lossless = false);
  ~DdsPublisher() override;
  DdsPublisher(const DdsPublisher&) = delete;
  DdsPublisher& operator=(const DdsPublisher&) = delete;

  void frame(const Frame& frame) override;
  void publish_tracks(double t, const std::vector<TrackEstimate>& tracks);
  void publish_scan(const LaserScan& scan);
  void publish_truth(double t, std::uint32_t episode, const GroundTruthSample& truth);
  void segment(const TruthSegment& segment) override;
  void publish_segment(const TruthSegment& segment);

  /// Readers currently matched on rt/augur/tracks.
  std::uint32_t track_subscribers() const;

 private:
  std::unique_ptr<dds::Participant> participant_;
  std::int32_t tracks_writer_ = 0, scan_writer_ = 0, truth_writer_ = 0, segment_writer_ = 0;
  bool publish_scan_;
};

}  // namespace augur::sim
