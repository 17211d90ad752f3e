// counters.cpp: the status names of the rejection reasons.
#include "counters.hpp"

namespace augur::server {

const char* to_string(Rejection reason) {
  switch (reason) {
    case Rejection::track_not_finite: return "track_not_finite";
    case Rejection::symbol_out_of_range: return "symbol_out_of_range";
    case Rejection::unknown_encoder: return "unknown_encoder";
    case Rejection::timestamp_backwards: return "timestamp_backwards";
    case Rejection::sequence_gap: return "sequence_gap";
    case Rejection::sequence_repeated: return "sequence_repeated";
    case Rejection::bad_stamp: return "bad_stamp";
    case Rejection::scoring_failed: return "scoring_failed";
    case Rejection::count_: break;
  }
  return "unknown";
}

}  // namespace augur::server
