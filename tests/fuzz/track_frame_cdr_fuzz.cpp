// track_frame_cdr_fuzz.cpp: libFuzzer target: augurd's in-place reader of serialized TrackArray_
// samples (server/src/track_frame_cdr.hpp) on arbitrary bytes. A frame it accepts must be
// readable in full: every track's fields lie inside the input (ASan checks every read), and the
// frame id ends inside it.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "track_frame_cdr.hpp"

std::uint64_t track_checksum = 0;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // A copy of exactly `size` bytes, so that a read one past the end is caught.
  const std::vector<unsigned char> bytes(data, data + size);
  const auto frame = augur::server::TrackFrameCdr::parse(bytes.data(), bytes.size());
  if (!frame.has_value()) return 0;
  const char* frame_id = frame->frame_id();
  const auto* end = reinterpret_cast<const char*>(bytes.data() + bytes.size());
  if (frame_id < reinterpret_cast<const char*>(bytes.data()) ||
      frame_id + std::strlen(frame_id) >= end) {
    std::abort();
  }
  if (frame->size() * augur::server::TrackFrameCdr::kTrackBytes > bytes.size()) std::abort();
  // Every field of every track is read (under ASan, a read outside the input stops the run);
  // the checksum has external linkage so the reads are not optimised away.
  for (std::uint32_t k = 0; k < frame->size(); ++k) {
    track_checksum +=
        frame->agent_id(k) +
        static_cast<std::uint64_t>(frame->x(k) + frame->y(k) + frame->vx(k) + frame->vy(k) == 0);
  }
  return 0;
}
