// track_frame_cdr.hpp: reads the fields augurd uses of a TrackArray_ straight from its
// serialized form (what dds_takecdr hands out), without deserialising the whole sample.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>

namespace augur::server {

/// One serialized TrackArray_ (schemas/augur.idl), checked and ready to read: the header's
/// stamp and frame id, and per track the five fields augurd scores (agent_id, x, y, vx, vy;
/// the covariance is never read). Points into the serialized bytes, which must outlive it.
///
/// Encodings: XCDR1 (the default of Cyclone DDS and of ROS 2) and XCDR2, each little- or
/// big-endian. The differences that matter here: XCDR1 aligns 8-byte members to 8, XCDR2 to 4
/// (offsets counted from the end of the 4-byte encapsulation header), and XCDR2 puts a DHEADER
/// before the sequence of tracks.
class TrackFrameCdr {
 public:
  /// The frame in `bytes` (encapsulation header included), or nothing when the bytes are not a
  /// complete TrackArray_ in a supported encoding: too short for what they declare, an
  /// unknown encapsulation, a frame id without its terminating NUL. Every read is bounds-checked
  /// here, so the accessors need none.
  static std::optional<TrackFrameCdr> parse(const unsigned char* bytes, std::size_t size);

  std::int32_t stamp_sec() const { return stamp_sec_; }
  std::uint32_t stamp_nanosec() const { return stamp_nanosec_; }
  /// NUL-terminated, in the serialized bytes.
  const char* frame_id() const { return frame_id_; }
  std::uint32_t size() const { return count_; }

  std::uint64_t agent_id(std::uint32_t k) const { return read_u64(track(k)); }
  double x(std::uint32_t k) const { return read_double(track(k) + 8); }
  double y(std::uint32_t k) const { return read_double(track(k) + 16); }
  double vx(std::uint32_t k) const { return read_double(track(k) + 24); }
  double vy(std::uint32_t k) const { return read_double(track(k) + 32); }

  /// The serialized size of one Track_ (agent_id, x, y, vx, vy, covariance[16]).
  static constexpr std::size_t kTrackBytes = 8 + 4 * 8 + 16 * 8;

 private:
  TrackFrameCdr() = default;
  const unsigned char* track(std::uint32_t k) const { return tracks_ + k * kTrackBytes; }
  std::uint64_t read_u64(const unsigned char* at) const {
    std::uint64_t value;
    std::memcpy(&value, at, sizeof value);
    return swap_ ? __builtin_bswap64(value) : value;
  }
  double read_double(const unsigned char* at) const {
    const std::uint64_t bits = read_u64(at);
    double value;
    std::memcpy(&value, &bits, sizeof value);
    return value;
  }

  bool swap_ = false;  // the bytes' order is not this machine's
  std::int32_t stamp_sec_ = 0;
  std::uint32_t stamp_nanosec_ = 0;
  const char* frame_id_ = "";
  std::uint32_t count_ = 0;
  const unsigned char* tracks_ = nullptr;
};

}  // namespace augur::server
