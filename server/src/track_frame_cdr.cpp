// track_frame_cdr.cpp: the checks and offsets of a serialized TrackArray_ (OMG DDS-XTypes 1.3,
// 7.4.3: XCDR1 and XCDR2 of a @final struct).
#include "track_frame_cdr.hpp"

namespace augur::server {
namespace {

/// Encapsulation identifiers (the first two bytes, big-endian), XTypes 1.3 table 60.
constexpr std::uint16_t kCdrBigEndian = 0x0000;
constexpr std::uint16_t kCdrLittleEndian = 0x0001;
constexpr std::uint16_t kCdr2BigEndian = 0x0006;
constexpr std::uint16_t kCdr2LittleEndian = 0x0007;
constexpr std::size_t kEncapsulationBytes = 4;
constexpr bool kLittleEndianHost = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;

/// Reads the body after the encapsulation header; offsets are the body's own.
class BodyReader {
 public:
  BodyReader(const unsigned char* body, std::size_t size, bool swap)
      : body_(body), size_(size), swap_(swap) {}

  bool align(std::size_t alignment) {
    const std::size_t aligned = (offset_ + alignment - 1) / alignment * alignment;
    if (aligned > size_) return false;
    offset_ = aligned;
    return true;
  }
  bool read_u32(std::uint32_t& value) {
    if (!align(4) || size_ - offset_ < 4) return false;
    std::memcpy(&value, body_ + offset_, 4);
    if (swap_) value = __builtin_bswap32(value);
    offset_ += 4;
    return true;
  }
  /// `bytes` bytes from here (after aligning): their start, or nullptr when they are not there.
  const unsigned char* take(std::size_t bytes, std::size_t alignment) {
    if (!align(alignment) || size_ - offset_ < bytes) return nullptr;
    const unsigned char* at = body_ + offset_;
    offset_ += bytes;
    return at;
  }

 private:
  const unsigned char* body_;
  std::size_t size_;
  bool swap_;
  std::size_t offset_ = 0;
};

}  // namespace

std::optional<TrackFrameCdr> TrackFrameCdr::parse(const unsigned char* bytes, std::size_t size) {
  if (bytes == nullptr || size < kEncapsulationBytes) return std::nullopt;
  const auto encapsulation = static_cast<std::uint16_t>(bytes[0] << 8 | bytes[1]);
  bool little_endian = false;
  std::size_t eight_byte_alignment = 8;
  switch (encapsulation) {
    case kCdrBigEndian:
      break;
    case kCdrLittleEndian:
      little_endian = true;
      break;
    case kCdr2BigEndian:
      eight_byte_alignment = 4;
      break;
    case kCdr2LittleEndian:
      little_endian = true;
      eight_byte_alignment = 4;
      break;
    default:
      return std::nullopt;
  }
  TrackFrameCdr frame;
  frame.swap_ = little_endian != kLittleEndianHost;
  BodyReader body(bytes + kEncapsulationBytes, size - kEncapsulationBytes, frame.swap_);
  std::uint32_t sec = 0, frame_id_length = 0;
  if (!body.read_u32(sec) || !body.read_u32(frame.stamp_nanosec_)) return std::nullopt;
  frame.stamp_sec_ = static_cast<std::int32_t>(sec);
  // A CDR string: its length counts the terminating NUL, which must be there.
  if (!body.read_u32(frame_id_length) || frame_id_length == 0) return std::nullopt;
  const unsigned char* frame_id = body.take(frame_id_length, 1);
  if (frame_id == nullptr || frame_id[frame_id_length - 1] != '\0') return std::nullopt;
  frame.frame_id_ = reinterpret_cast<const char*>(frame_id);
  // XCDR2 puts a DHEADER (the byte size that follows) before a sequence of structs.
  std::uint32_t dheader = 0;
  if (eight_byte_alignment == 4 && !body.read_u32(dheader)) return std::nullopt;
  if (!body.read_u32(frame.count_)) return std::nullopt;
  if (frame.count_ == 0) return frame;
  // The count is checked against what is there before it is multiplied (no overflow: a count
  // near 2^32 cannot fit in any buffer).
  if (frame.count_ > (size - kEncapsulationBytes) / kTrackBytes) return std::nullopt;
  frame.tracks_ = body.take(frame.count_ * kTrackBytes, eight_byte_alignment);
  if (frame.tracks_ == nullptr) return std::nullopt;
  if (eight_byte_alignment == 4 && dheader != 4 + frame.count_ * kTrackBytes) return std::nullopt;
  return frame;
}

}  // namespace augur::server
