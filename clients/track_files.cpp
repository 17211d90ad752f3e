// track_files.cpp: reads obsmat, trajnet and csv track files and resamples them into frames.
#include "track_files.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

namespace augur::cli {
namespace {

/// Relative slack for comparing times computed from frame numbers (frame / fps) with each other.
constexpr double kTimeSlack = 1e-9;

std::string trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r\n");
  return std::string(text.substr(first, last - first + 1));
}

std::vector<std::string> split_whitespace(const std::string& line) {
  std::vector<std::string> fields;
  std::istringstream stream(line);
  std::string field;
  while (stream >> field) fields.push_back(field);
  return fields;
}

std::vector<std::string> split_commas(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = line.find(',', begin);
    fields.push_back(trim(std::string_view(line).substr(begin, comma - begin)));
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return fields;
}

std::string format_number(double value) {
  std::ostringstream out;
  out.precision(10);
  out << value;
  return out.str();
}

/// Reads lines and names the current one in errors.
class LineReader {
 public:
  LineReader(std::istream& in, std::string file_name) : in_(in), file_name_(std::move(file_name)) {}

  /// The next line that is neither blank nor a '#' comment, trimmed; false at the end.
  bool next(std::string& line) {
    std::string raw;
    while (std::getline(in_, raw)) {
      ++line_number_;
      line = trim(raw);
      if (!line.empty() && line[0] != '#') return true;
    }
    return false;
  }

  std::size_t line_number() const { return line_number_; }
  const std::string& file_name() const { return file_name_; }

  [[noreturn]] void fail(const std::string& message) const { fail_at(line_number_, message); }
  [[noreturn]] void fail_at(std::size_t line, const std::string& message) const {
    throw TrackFileError(file_name_ + ":" + std::to_string(line) + ": " + message);
  }

  /// Column `index` (0-based) of the current line, called `name` in messages, as a number.
  /// Finite unless `allow_non_finite`.
  double number(const std::string& field, std::size_t index, const std::string& name,
                bool allow_non_finite = false) const {
    std::string_view text(field);
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    double value = 0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (text.empty() || error != std::errc() || end != text.data() + text.size()) {
      fail("column " + std::to_string(index + 1) + " (" + name + "): '" + field +
           "' is not a number");
    }
    if (!allow_non_finite && std::isnan(value)) {
      fail("column " + std::to_string(index + 1) + " (" + name + ") is NaN");
    }
    if (!allow_non_finite && !std::isfinite(value)) {
      fail("column " + std::to_string(index + 1) + " (" + name + ") is not finite (" + field + ")");
    }
    return value;
  }

  std::uint64_t agent_id(const std::string& field, std::size_t index) const {
    const double value = number(field, index, "id");
    if (value < 0 || value != std::floor(value) || value > 9.007199254740992e15) {
      fail("column " + std::to_string(index + 1) + " (id): " + field +
           " is not a non-negative integer");
    }
    return static_cast<std::uint64_t>(value);
  }

  /// Seconds of a frame number (frame / fps), which must not be negative.
  double frame_time(const std::string& field, std::size_t index, double fps) const {
    const double frame = number(field, index, "frame");
    if (frame < 0)
      fail("column " + std::to_string(index + 1) + " (frame): " + field + " is negative");
    return checked_time(frame / fps, field, index, "frame");
  }

  /// A time in seconds, which must fit a DDS stamp (kMaxTrackTimeS).
  double checked_time(double seconds, const std::string& field, std::size_t index,
                      const std::string& name) const {
    if (!(seconds <= kMaxTrackTimeS)) {
      fail("column " + std::to_string(index + 1) + " (" + name + "): " + field + " is " +
           format_number(seconds) + " s, later than a DDS stamp holds (" +
           format_number(kMaxTrackTimeS) + " s)");
    }
    return seconds;
  }

 private:
  std::istream& in_;
  std::string file_name_;
  std::size_t line_number_ = 0;
};

void read_frame_columns(LineReader& reader, TrackFileFormat format, double fps,
                        std::vector<TrackPoint>& points) {
  const bool obsmat = format == TrackFileFormat::kObsmat;
  const std::size_t expected = obsmat ? 8 : 4;
  const char* layout = obsmat ? "frame id x z y vx vz vy" : "frame id x y";
  std::string line;
  while (reader.next(line)) {
    const std::vector<std::string> fields = (!obsmat && line.find(',') != std::string::npos)
                                                ? split_commas(line)
                                                : split_whitespace(line);
    if (fields.size() != expected) {
      reader.fail("expected " + std::to_string(expected) + " columns (" + layout + "), found " +
                  std::to_string(fields.size()));
    }
    TrackPoint point;
    point.line = reader.line_number();
    point.t = reader.frame_time(fields[0], 0, fps);
    point.agent_id = reader.agent_id(fields[1], 1);
    point.x = reader.number(fields[2], 2, "x");
    if (obsmat) {
      reader.number(fields[3], 3, "z", true);  // height: checked to be a number, not used
      point.y = reader.number(fields[4], 4, "y");
      point.vx = reader.number(fields[5], 5, "vx");
      reader.number(fields[6], 6, "vz", true);
      point.vy = reader.number(fields[7], 7, "vy");
      point.has_velocity = true;
    } else {
      point.y = reader.number(fields[3], 3, "y");
    }
    points.push_back(point);
  }
}

void read_csv(LineReader& reader, std::vector<TrackPoint>& points) {
  std::string line;
  if (!reader.next(line)) return;
  const std::size_t header_line = reader.line_number();
  const std::vector<std::string> names = split_commas(line);
  std::map<std::string, std::size_t> column;
  for (std::size_t i = 0; i < names.size(); ++i) {
    std::string name = names[i];
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (name.empty()) continue;
    if (!column.emplace(name, i).second) reader.fail("the header names '" + name + "' twice");
  }
  for (const char* required : {"t", "id", "x", "y"}) {
    if (column.count(required) == 0) {
      reader.fail(std::string("the header names no '") + required +
                  "' column (expected t, id, x, y and optionally vx, vy)");
    }
  }
  const bool has_vx = column.count("vx") != 0;
  const bool has_vy = column.count("vy") != 0;
  if (has_vx != has_vy) {
    reader.fail(std::string("the header names '") + (has_vx ? "vx" : "vy") + "' but not '" +
                (has_vx ? "vy" : "vx") + "'");
  }
  while (reader.next(line)) {
    const std::vector<std::string> fields = split_commas(line);
    if (fields.size() != names.size()) {
      reader.fail("expected " + std::to_string(names.size()) + " columns as the header on line " +
                  std::to_string(header_line) + " names, found " + std::to_string(fields.size()));
    }
    TrackPoint point;
    point.line = reader.line_number();
    const std::size_t t_column = column.at("t");
    point.t = reader.number(fields[t_column], t_column, "t");
    if (point.t < 0) {
      reader.fail("column " + std::to_string(t_column + 1) + " (t): " + fields[t_column] +
                  " is negative");
    }
    reader.checked_time(point.t, fields[t_column], t_column, "t");
    point.agent_id = reader.agent_id(fields[column.at("id")], column.at("id"));
    point.x = reader.number(fields[column.at("x")], column.at("x"), "x");
    point.y = reader.number(fields[column.at("y")], column.at("y"), "y");
    if (has_vx) {
      point.vx = reader.number(fields[column.at("vx")], column.at("vx"), "vx");
      point.vy = reader.number(fields[column.at("vy")], column.at("vy"), "vy");
      point.has_velocity = true;
    }
    points.push_back(point);
  }
}

/// Each agent's points in file order.
std::map<std::uint64_t, std::vector<TrackPoint>> by_agent(const std::vector<TrackPoint>& points) {
  std::map<std::uint64_t, std::vector<TrackPoint>> tracks;
  for (const TrackPoint& point : points) tracks[point.agent_id].push_back(point);
  return tracks;
}

/// Finite-difference velocities of positions (x, y) at `times`: central inside, one-sided at
/// the ends, 0 for a single sample.
void difference_velocities(const std::vector<double>& times, std::vector<TrackSample>& samples) {
  const std::size_t n = samples.size();
  if (n < 2) return;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t before = i == 0 ? 0 : i - 1;
    const std::size_t after = i + 1 == n ? n - 1 : i + 1;
    const double dt = times[after] - times[before];
    samples[i].vx = (samples[after].x - samples[before].x) / dt;
    samples[i].vy = (samples[after].y - samples[before].y) / dt;
  }
}

/// Where a piece of track lies on the grid k / hz: the first and last k, as doubles (they are
/// whole numbers, checked to be exact before they are used as integers).
struct GridSpan {
  double first = 0;
  double last = -1;
  double count() const { return last >= first ? last - first + 1 : 0; }
};

GridSpan grid_span(const std::vector<TrackPoint>& piece, double hz) {
  return {std::ceil(piece.front().t * hz - kTimeSlack),
          std::floor(piece.back().t * hz + kTimeSlack)};
}

/// One piece of one agent's track (no gap inside) as samples at `times`: the file's own samples,
/// or resampled on the grid k / hz (`grid`, at most 2^53 from 0, so k is exact).
void emit_piece(const std::vector<TrackPoint>& piece, double hz, const GridSpan& grid,
                std::map<double, TrackFrame>& frames) {
  std::vector<double> times;
  std::vector<TrackSample> samples;
  const std::uint64_t agent_id = piece.front().agent_id;
  if (hz <= 0) {
    for (const TrackPoint& point : piece) {
      times.push_back(point.t);
      samples.push_back({agent_id, point.x, point.y, point.vx, point.vy});
    }
  } else {
    const auto first = static_cast<long long>(grid.first);
    const auto last = static_cast<long long>(grid.last);
    std::size_t i = 0;  // piece[i].t <= t < piece[i + 1].t
    for (long long k = first; k <= last; ++k) {
      const double t = static_cast<double>(k) / hz;
      while (i + 2 < piece.size() && piece[i + 1].t <= t) ++i;
      const TrackPoint& a = piece[i];
      const TrackPoint& b = piece.size() > 1 ? piece[i + 1] : piece[i];
      const double span = b.t - a.t;
      const double w = span > 0 ? std::clamp((t - a.t) / span, 0.0, 1.0) : 0.0;
      times.push_back(t);
      samples.push_back({agent_id, a.x + w * (b.x - a.x), a.y + w * (b.y - a.y),
                         a.vx + w * (b.vx - a.vx), a.vy + w * (b.vy - a.vy)});
    }
  }
  if (!piece.front().has_velocity) difference_velocities(times, samples);
  for (const TrackSample& sample : samples) {
    // Finite inputs can still overflow: a velocity over samples 1e-300 s apart, a position
    // interpolated between -1e308 and 1e308.
    if (!(std::isfinite(sample.x) && std::isfinite(sample.y) && std::isfinite(sample.vx) &&
          std::isfinite(sample.vy))) {
      throw TrackFileError(std::to_string(piece.front().line) + ": agent " +
                           std::to_string(agent_id) +
                           ": a position or velocity of this track is not finite once "
                           "resampled or differenced (samples too close in time, or too large)");
    }
  }
  for (std::size_t k = 0; k < samples.size(); ++k) {
    TrackFrame& frame = frames[times[k]];
    frame.t = times[k];
    // Two pieces of one track can round to the same grid point (the slack is in units of the
    // grid, so at a very low --hz it spans the gap between them): the earlier piece keeps it.
    // Pieces are emitted one agent after another, so the agent's own sample would be last.
    if (!frame.tracks.empty() && frame.tracks.back().agent_id == agent_id) continue;
    frame.tracks.push_back(samples[k]);
  }
}

}  // namespace

std::optional<TrackFileFormat> track_file_format(std::string_view name) {
  if (name == "obsmat") return TrackFileFormat::kObsmat;
  if (name == "trajnet") return TrackFileFormat::kTrajnet;
  if (name == "csv") return TrackFileFormat::kCsv;
  return std::nullopt;
}

std::vector<TrackPoint> read_track_points(std::istream& in, const std::string& file_name,
                                          TrackFileFormat format, const TrackFileOptions& options) {
  if (format != TrackFileFormat::kCsv && !(options.fps > 0)) {
    throw std::invalid_argument("read_track_points: obsmat and trajnet need fps > 0");
  }
  LineReader reader(in, file_name);
  std::vector<TrackPoint> points;
  if (format == TrackFileFormat::kCsv) {
    read_csv(reader, points);
  } else {
    read_frame_columns(reader, format, options.fps, points);
  }
  std::map<std::uint64_t, const TrackPoint*> previous;
  for (const TrackPoint& point : points) {
    const auto [it, first] = previous.emplace(point.agent_id, &point);
    if (first) continue;
    if (!(point.t > it->second->t)) {
      reader.fail_at(point.line, "time " + format_number(point.t) + " s of agent " +
                                     std::to_string(point.agent_id) + " is not after " +
                                     format_number(it->second->t) + " s on line " +
                                     std::to_string(it->second->line) +
                                     " (an agent's samples must come in increasing time)");
    }
    it->second = &point;
  }
  return points;
}

double gap_threshold(const std::vector<TrackPoint>& points, const TrackFileOptions& options) {
  if (options.max_gap_s > 0) return options.max_gap_s;
  std::vector<double> intervals;
  for (const auto& [agent_id, track] : by_agent(points)) {
    for (std::size_t i = 1; i < track.size(); ++i) intervals.push_back(track[i].t - track[i - 1].t);
  }
  if (intervals.empty()) return std::numeric_limits<double>::infinity();
  std::sort(intervals.begin(), intervals.end());
  const std::size_t middle = intervals.size() / 2;
  const double median = intervals.size() % 2 == 1
                            ? intervals[middle]
                            : 0.5 * (intervals[middle - 1] + intervals[middle]);
  return 3.0 * median;
}

std::vector<TrackFrame> track_frames(std::vector<TrackPoint> points,
                                     const TrackFileOptions& options) {
  const double max_gap = gap_threshold(points, options) * (1 + kTimeSlack);
  // The pieces of every agent's track, split at the gaps.
  std::vector<std::vector<TrackPoint>> pieces;
  for (const auto& [agent_id, track] : by_agent(points)) {
    std::vector<TrackPoint> piece;
    for (const TrackPoint& point : track) {
      if (!piece.empty() && point.t - piece.back().t > max_gap) {
        pieces.push_back(std::move(piece));
        piece.clear();
      }
      piece.push_back(point);
    }
    if (!piece.empty()) pieces.push_back(std::move(piece));
  }
  // Resampling makes as many samples as the grid has points inside the pieces: counted first,
  // so that no time and rate can make more than max_samples (or a grid index past 2^53).
  std::vector<GridSpan> grids(pieces.size());
  if (options.hz > 0) {
    constexpr double kLargestExactIndex = 9007199254740992.0;  // 2^53
    double total = 0;
    for (std::size_t p = 0; p < pieces.size(); ++p) {
      grids[p] = grid_span(pieces[p], options.hz);
      const std::vector<TrackPoint>& piece = pieces[p];
      if (!(std::fabs(grids[p].first) <= kLargestExactIndex &&
            std::fabs(grids[p].last) <= kLargestExactIndex)) {
        throw TrackFileError(std::to_string(piece.back().line) + ": time " +
                             format_number(piece.back().t) + " s at " + format_number(options.hz) +
                             " Hz is beyond the resampling grid");
      }
      total += grids[p].count();
      if (options.max_samples > 0 && total > static_cast<double>(options.max_samples)) {
        throw TrackFileError(std::to_string(piece.back().line) + ": resampling at " +
                             format_number(options.hz) + " Hz makes more than " +
                             std::to_string(options.max_samples) +
                             " samples (the limit); check --hz, --fps and the time column");
      }
    }
  }
  std::map<double, TrackFrame> frames;
  for (std::size_t p = 0; p < pieces.size(); ++p) {
    emit_piece(pieces[p], options.hz, grids[p], frames);
  }
  std::vector<TrackFrame> ordered;
  ordered.reserve(frames.size());
  for (auto& [t, frame] : frames) {
    std::sort(frame.tracks.begin(), frame.tracks.end(),
              [](const TrackSample& a, const TrackSample& b) { return a.agent_id < b.agent_id; });
    ordered.push_back(std::move(frame));
  }
  return ordered;
}

std::vector<TrackFrame> read_track_file(std::istream& in, const std::string& file_name,
                                        TrackFileFormat format, const TrackFileOptions& options) {
  std::vector<TrackPoint> points = read_track_points(in, file_name, format, options);
  if (points.empty()) throw TrackFileError(file_name + ": no track samples");
  std::vector<TrackFrame> frames;
  try {
    frames = track_frames(std::move(points), options);
  } catch (const TrackFileError& e) {
    throw TrackFileError(file_name + ":" + e.what());  // "FILE:LINE: message"
  }
  if (frames.empty()) {
    // Every piece of every track fell between two points of the grid k / hz.
    throw TrackFileError(file_name + ": resampling at " + format_number(options.hz) +
                         " Hz leaves no samples: every track is shorter than one interval " +
                         format_number(1.0 / options.hz) + " s of the grid (a lower --hz?)");
  }
  return frames;
}

}  // namespace augur::cli
