// input_limits.hpp: augurd's input bounded in bytes: Cyclone's sample limit, the readers' depths
// and the config fragment that sets them (docs/operations.md, "Limits and memory").
#pragma once

#include <cstdint>
#include <string>

#include "augur/dds/qos.hpp"

namespace augur::dds {

/// The largest serialized sample Cyclone DDS accepts in augurd's process, in either direction
/// (Internal/MaxSampleSize). A larger sample is dropped by Cyclone on receipt, fragment by
/// fragment, before it is reassembled or stored, with a warning in augurd's log; augurd never
/// sees it. 1 MiB holds a frame of 6,000 tracks (168 bytes each); augurd itself rejects frames
/// of more than 4,096 entries (sample_too_large).
inline constexpr std::uint32_t kMaxSampleBytes = std::uint32_t{1} << 20;
/// The samples each reliable input reader (tracks, observations) holds before its writers are
/// held back: 128 samples of at most kMaxSampleBytes.
inline constexpr std::int32_t kInputReaderMaxSamples = 128;
/// The depth of each best-effort input reader (keep-last; best_effort_input_qos).
inline constexpr std::int32_t kBestEffortInputDepth = 64;
/// Samples Cyclone's delivery queue holds for augurd (Internal/DeliveryQueueMaxSamples). Only
/// writers whose samples are not delivered on Cyclone's receive thread itself use it: transport
/// priority below 0, or a SynchronousDeliveryPriorityThreshold raised by the user's config.
inline constexpr std::int32_t kDeliveryQueueMaxSamples = 64;

/// augurd's reliable readers of tracks and observations: input_stream_qos with at most
/// kInputReaderMaxSamples samples held, so that a reader holds at most kInputReaderMaxSamples x
/// kMaxSampleBytes (128 MiB). Resource limits are not matched between writer and reader, so
/// every writer of input_stream_qos (keep-all within 4096) matches.
Qos input_reader_qos();

/// The Cyclone DDS config fragment of augurd's limits: Internal/MaxSampleSize = kMaxSampleBytes
/// and Internal/DeliveryQueueMaxSamples = kDeliveryQueueMaxSamples, for every domain id, and
/// nothing else (network, discovery and security settings stay the user's).
std::string input_limits_config_xml();

/// Lays `overlay_xml` over the config of every domain this process creates through Participant
/// from now on: the domain is created from "CONFIG,OVERLAY" (Cyclone reads a comma-separated
/// list of XML documents in order, as in CYCLONEDDS_URI, and a later document setting an element
/// again overrides the earlier value), so the overlay changes only the elements it names.
/// Process-wide, like Cyclone's config itself (one per domain and process); "" removes it.
/// augurd calls it with input_limits_config_xml() before it creates its participant.
void set_config_overlay(const std::string& overlay_xml);

}  // namespace augur::dds
