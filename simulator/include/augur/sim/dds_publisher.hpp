// dds_publisher.hpp: publishes tracks, laser scans and ground truth over Cyclone DDS (augur::sim_dds).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "augur/sim/frame.hpp"

namespace augur::sim {

/// The Cyclone DDS configuration that keeps traffic on loopback (DESIGN.md): no multicast, the
/// "lo" interface, unicast discovery to 127.0.0.1, automatic participant indices up to 30.
/// Pass it to DdsPublisher (it is the default of augur-sim).
const char* loopback_dds_config();

/// A FrameSink that writes each frame to DDS, in the ROS 2 naming of schemas/augur.idl:
///  - rt/augur/tracks        augur_msgs::msg::dds_::TrackArray_   (frame_id "map")
///  - rt/augur/scan          sensor_msgs::msg::dds_::LaserScan_   (frame_id "observer_laser")
///  - rt/augur/ground_truth  augur_msgs::msg::dds_::GroundTruth_  (frame_id "map")
/// QoS, all three writers: RELIABLE, so that both reliable and best-effort readers match (ROS 2
/// and RViz default to reliable, sensor-data profiles to best effort); KEEP_LAST 10, so that a
/// slow reader loses old frames rather than stalling the simulation; VOLATILE, because a frame
/// is live data that a late joiner has no use for. Stamps are simulated time.
///
/// Entities are created in the constructor; one dds_delete(participant) in the destructor tears
/// them all down.
///
/// @throws SimError 141 when a DDS call fails, naming the call and dds_strretcode().
class DdsPublisher : public FrameSink {
 public:
  /// `config` is a Cyclone configuration (XML text or file:// URI) for `domain`; empty means
  /// whatever CYCLONEDDS_URI or Cyclone's defaults give. If the domain already exists in this
  /// process (created by someone else), that one is used as it is.
  DdsPublisher(std::uint32_t domain, const std::string& config, bool publish_scan = true);
  ~DdsPublisher() override;
  DdsPublisher(const DdsPublisher&) = delete;
  DdsPublisher& operator=(const DdsPublisher&) = delete;

  void frame(const Frame& frame) override;
  void publish_tracks(double t, const std::vector<TrackEstimate>& tracks);
  void publish_scan(const LaserScan& scan);
  void publish_truth(double t, std::uint32_t episode, const GroundTruthSample& truth);

  /// Readers currently matched on rt/augur/tracks.
  std::uint32_t track_subscribers() const;

 private:
  std::int32_t domain_ = 0;       // dds_entity_t; 0 when this publisher did not create the domain
  std::int32_t participant_ = 0;  // dds_entity_t
  std::int32_t tracks_writer_ = 0, scan_writer_ = 0, truth_writer_ = 0;
  bool publish_scan_;
};

}  // namespace augur::sim
