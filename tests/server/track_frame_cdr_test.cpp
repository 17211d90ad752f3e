// track_frame_cdr_test.cpp: TrackFrameCdr reads back exactly what was written, from the bytes
// Cyclone DDS itself serialized (XCDR1 and XCDR2, through a real writer and reader on one
// participant), from big-endian bytes laid out by hand from the XTypes rules, and rejects every
// truncated or malformed frame.
#include "track_frame_cdr.hpp"

#include <dds/ddsi/ddsi_serdata.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "augur/dds/participant.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"

namespace augur::server {
namespace {

/// The serialized form of every sample written: one writer and one reader on one participant
/// (domain 188: the data goes writer to reader inside this process).
class CycloneSerializer {
 public:
  explicit CycloneSerializer(dds_data_representation_id_t representation) : participant_(188, "") {
    const dds_entity_t topic =
        participant_.topic(&augur_msgs_msg_dds__TrackArray__desc, "track_frame_cdr_test");
    dds::Qos qos = dds::lossless_reader_qos();
    dds_qset_data_representation(qos.get(), 1, &representation);
    writer_ = dds::check(dds_create_writer(participant_.handle(), topic, qos.get(), nullptr),
                         "dds_create_writer");
    reader_ = dds::check(dds_create_reader(participant_.handle(), topic, qos.get(), nullptr),
                         "dds_create_reader");
  }

  std::vector<unsigned char> serialize(const dds::TrackArray& frame) {
    dds::check_status(dds_write(writer_, &frame), "dds_write");
    ddsi_serdata* serdata = nullptr;
    dds_sample_info_t info;
    for (int attempt = 0; attempt < 1000; ++attempt) {
      if (dds_takecdr(reader_, &serdata, 1, &info, DDS_ANY_STATE) == 1) break;
      dds_sleepfor(DDS_MSECS(1));
    }
    if (serdata == nullptr) throw std::runtime_error("no sample");
    std::vector<unsigned char> bytes(ddsi_serdata_size(serdata));
    ddsi_serdata_to_ser(serdata, 0, bytes.size(), bytes.data());
    ddsi_serdata_unref(serdata);
    return bytes;
  }

 private:
  dds::Participant participant_;
  dds_entity_t writer_ = 0;
  dds_entity_t reader_ = 0;
};

std::uint64_t bits_of(double value) {
  std::uint64_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}
double from_bits(std::uint64_t bits) {
  double value;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

/// Random tracks: any 64-bit agent id, and doubles from random bit patterns (NaNs with payloads,
/// infinities, subnormals and -0 among them), so a field read from the wrong place shows.
std::vector<dds::Track> random_tracks(std::mt19937_64& random, std::size_t count) {
  std::vector<dds::Track> tracks(count);
  for (auto& track : tracks) {
    track.agent_id = random();
    for (double* field : {&track.x, &track.y, &track.vx, &track.vy}) {
      *field = from_bits(random());
    }
    for (double& c : track.covariance) c = from_bits(random());
  }
  return tracks;
}

void expect_reads_back(const std::vector<unsigned char>& bytes, const dds::TrackArray& frame) {
  const auto parsed = TrackFrameCdr::parse(bytes.data(), bytes.size());
  ASSERT_TRUE(parsed.has_value());
  EXPECT_EQ(parsed->stamp_sec(), frame.header.stamp.sec);
  EXPECT_EQ(parsed->stamp_nanosec(), frame.header.stamp.nanosec);
  EXPECT_STREQ(parsed->frame_id(), frame.header.frame_id);
  ASSERT_EQ(parsed->size(), frame.tracks._length);
  for (std::uint32_t k = 0; k < frame.tracks._length; ++k) {
    const dds::Track& track = frame.tracks._buffer[k];
    ASSERT_EQ(parsed->agent_id(k), track.agent_id) << k;
    ASSERT_EQ(bits_of(parsed->x(k)), bits_of(track.x)) << k;
    ASSERT_EQ(bits_of(parsed->y(k)), bits_of(track.y)) << k;
    ASSERT_EQ(bits_of(parsed->vx(k)), bits_of(track.vx)) << k;
    ASSERT_EQ(bits_of(parsed->vy(k)), bits_of(track.vy)) << k;
  }
}

void check_cyclone_frames(dds_data_representation_id_t representation) {
  CycloneSerializer cyclone(representation);
  std::mt19937_64 random(20261221);
  // Frame ids of every length modulo 8, so the tracks start at every alignment.
  const std::vector<std::string> frame_ids = {
      "", "m", "ma", "map", "odom", "base_", "lidar0", "world01", std::string(255, 'f')};
  for (const std::size_t count : {0u, 1u, 2u, 3u, 17u, 1000u, 5000u}) {
    for (const std::string& frame_id : frame_ids) {
      std::vector<dds::Track> tracks = random_tracks(random, count);
      dds::TrackArray frame{};
      frame.header.stamp.sec = static_cast<std::int32_t>(random());
      frame.header.stamp.nanosec = static_cast<std::uint32_t>(random());
      frame.header.frame_id = const_cast<char*>(frame_id.c_str());
      frame.tracks._buffer = tracks.data();
      frame.tracks._length = frame.tracks._maximum = static_cast<std::uint32_t>(count);
      SCOPED_TRACE("count " + std::to_string(count) + ", frame id of " +
                   std::to_string(frame_id.size()) + " bytes");
      const std::vector<unsigned char> bytes = cyclone.serialize(frame);
      // The encapsulation says which representation Cyclone used: XCDR1 or XCDR2, little-endian.
      ASSERT_EQ(bytes.at(1), representation == DDS_DATA_REPRESENTATION_XCDR2 ? 0x07 : 0x01);
      expect_reads_back(bytes, frame);
    }
  }
}

TEST(TrackFrameCdr, ReadsWhatCycloneSerializedInXcdr1) {
  check_cyclone_frames(DDS_DATA_REPRESENTATION_XCDR1);
}

TEST(TrackFrameCdr, ReadsWhatCycloneSerializedInXcdr2) {
  check_cyclone_frames(DDS_DATA_REPRESENTATION_XCDR2);
}

/// Big-endian bytes of a frame, laid out by hand: `xcdr2` picks 4-byte alignment of the tracks
/// and the DHEADER before their sequence.
std::vector<unsigned char> big_endian_frame(bool xcdr2, const std::string& frame_id,
                                            const std::vector<dds::Track>& tracks) {
  std::vector<unsigned char> bytes = {0x00, static_cast<unsigned char>(xcdr2 ? 0x06 : 0x00), 0, 0};
  const auto put = [&](std::uint64_t value, int size) {
    for (int i = size - 1; i >= 0; --i) bytes.push_back(static_cast<unsigned char>(value >> 8 * i));
  };
  const auto pad_to = [&](std::size_t alignment) {
    while ((bytes.size() - 4) % alignment != 0) bytes.push_back(0xEE);
  };
  put(1700000000, 4);  // sec
  put(123456789, 4);   // nanosec
  put(frame_id.size() + 1, 4);
  for (const char c : frame_id) bytes.push_back(static_cast<unsigned char>(c));
  bytes.push_back(0);
  pad_to(4);
  if (xcdr2) put(4 + tracks.size() * TrackFrameCdr::kTrackBytes, 4);  // DHEADER
  put(tracks.size(), 4);
  pad_to(xcdr2 ? 4 : 8);
  for (const dds::Track& track : tracks) {
    put(track.agent_id, 8);
    for (const double value : {track.x, track.y, track.vx, track.vy}) put(bits_of(value), 8);
    for (const double c : track.covariance) put(bits_of(c), 8);
  }
  return bytes;
}

TEST(TrackFrameCdr, ReadsBigEndianFramesLaidOutByHand) {
  std::mt19937_64 random(7);
  for (const bool xcdr2 : {false, true}) {
    for (const std::string frame_id : {"", "map", "lidar"}) {
      std::vector<dds::Track> tracks = random_tracks(random, 3);
      const auto bytes = big_endian_frame(xcdr2, frame_id, tracks);
      dds::TrackArray frame{};
      frame.header.stamp.sec = 1700000000;
      frame.header.stamp.nanosec = 123456789;
      frame.header.frame_id = const_cast<char*>(frame_id.c_str());
      frame.tracks._buffer = tracks.data();
      frame.tracks._length = 3;
      SCOPED_TRACE(std::string(xcdr2 ? "XCDR2" : "XCDR1") + " frame id \"" + frame_id + "\"");
      expect_reads_back(bytes, frame);
    }
  }
}

TEST(TrackFrameCdr, RejectsEveryTruncationAndMalformedFrame) {
  std::mt19937_64 random(11);
  const std::vector<dds::Track> tracks = random_tracks(random, 4);
  for (const bool xcdr2 : {false, true}) {
    const auto bytes = big_endian_frame(xcdr2, "map", tracks);
    ASSERT_TRUE(TrackFrameCdr::parse(bytes.data(), bytes.size()).has_value());
    for (std::size_t size = 0; size < bytes.size(); ++size) {
      EXPECT_FALSE(TrackFrameCdr::parse(bytes.data(), size).has_value()) << size;
    }
    auto unknown = bytes;
    unknown[1] = 0x02;  // PL_CDR_BE: a mutable type's encoding, not this one's
    EXPECT_FALSE(TrackFrameCdr::parse(unknown.data(), unknown.size()).has_value());
    auto no_nul = bytes;
    no_nul[4 + 12 + 3] = 'x';  // the frame id's terminating NUL
    EXPECT_FALSE(TrackFrameCdr::parse(no_nul.data(), no_nul.size()).has_value());
    auto too_many = bytes;
    const std::size_t count_at = 4 + 16 + (xcdr2 ? 4 : 0);
    too_many[count_at + 3] = 5;  // 5 tracks declared, 4 there
    EXPECT_FALSE(TrackFrameCdr::parse(too_many.data(), too_many.size()).has_value());
    too_many[count_at] = 0xFF;  // near 2^32: must not overflow the size check
    EXPECT_FALSE(TrackFrameCdr::parse(too_many.data(), too_many.size()).has_value());
  }
  EXPECT_FALSE(TrackFrameCdr::parse(nullptr, 0).has_value());
}

}  // namespace
}  // namespace augur::server
