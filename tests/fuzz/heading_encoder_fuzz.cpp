// heading_encoder_fuzz.cpp: libFuzzer target: the heading-change encoder on arbitrary track
// streams (finite samples, time never decreasing, as augurd's ingest guarantees). Every symbol
// must lie in [0, M).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "augur/core/encoder.hpp"
#include "fuzz_support.hpp"

namespace {

/// Reads the next 16-bit value of the input (0 once it is used up).
struct Bytes {
  const std::uint8_t* data;
  std::size_t size;
  std::size_t at = 0;
  int next16() {
    if (at + 2 > size) {
      at = size;
      return 0;
    }
    const int value = static_cast<std::int16_t>(data[at] | (data[at + 1] << 8));
    at += 2;
    return value;
  }
  bool empty() const { return at >= size; }
};

constexpr double kBinWidths[] = {1,  2,  3,  4,  5,  6,  8,  9,  10, 12,  15,  18,
                                 20, 24, 30, 36, 40, 45, 60, 72, 90, 120, 180};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in{data, size};
  augur::TrackEncoderParams params;
  params.bin_width_deg =
      kBinWidths[static_cast<unsigned>(in.next16()) % (sizeof kBinWidths / sizeof kBinWidths[0])];
  params.min_speed = std::abs(in.next16()) / 1000.0;
  params.min_turn_deg = std::abs(in.next16()) % 180;
  params.settle_time = std::abs(in.next16()) / 1000.0;
  params.settle_tolerance_deg = std::abs(in.next16()) % 90 + 0.5;
  augur::TrackEncoder encoder(params);
  const int alphabet = encoder.alphabet_size();
  augur::fuzz::require(alphabet == static_cast<int>(std::lround(360.0 / params.bin_width_deg)),
                       "M = 360 / bin width");
  double t = 0;
  while (!in.empty()) {
    const int step = in.next16();
    if (step == -32768) {  // a track restarts (augurd resets the encoder on a lost track)
      encoder.reset();
      continue;
    }
    t += std::abs(step) / 1000.0;
    const augur::TrackSample sample{t, in.next16() / 100.0, in.next16() / 100.0,
                                    in.next16() / 1000.0, in.next16() / 1000.0};
    const auto symbol = encoder.observe(sample);
    if (symbol.has_value()) {
      augur::fuzz::require(*symbol >= 0 && *symbol < alphabet, "symbol in [0, M)",
                           std::to_string(*symbol));
    }
  }
  return 0;
}
