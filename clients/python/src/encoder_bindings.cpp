// encoder_bindings.cpp: augur.Encoder, the core's track encoders (heading_change,
// turn_leg_ratio) over NumPy arrays of track samples (t, x, y, vx, vy), and augur.read_track_file,
// the CLI's reader of pedestrian-annotation files (obsmat, trajnet, csv).
#include <pybind11/stl.h>

#include <array>
#include <fstream>
#include <optional>

#include "augur/core/encoder.hpp"
#include "augur/core/model.hpp"
#include "bindings.hpp"
#include "track_files.hpp"

namespace augur::python {
namespace {

/// One agent's online track encoder, made from an encoder spec.
class Encoder {
 public:
  explicit Encoder(EncoderSpec spec) : spec_(std::move(spec)), encoder_(checked(spec_)) {}

  const EncoderSpec& spec() const { return spec_; }
  TrackEncoder& encoder() { return encoder_; }

  /// Feeds every row (t, x, y, vx, vy) of `samples`; the symbols emitted, and for each the
  /// index of the row that emitted it and its event's leg times.
  std::pair<std::vector<int>, std::vector<std::array<double, 3>>> encode(
      const py::array_t<double, py::array::c_style | py::array::forcecast>& samples) {
    if (samples.ndim() != 2 || samples.shape(1) != 5) {
      throw py::value_error("expected an n×5 array of track samples (t, x, y, vx, vy)");
    }
    const auto rows = samples.unchecked<2>();
    std::vector<int> symbols;
    std::vector<std::array<double, 3>> events;
    py::gil_scoped_release release;
    for (py::ssize_t row = 0; row < rows.shape(0); ++row) {
      const TrackSample sample{rows(row, 0), rows(row, 1), rows(row, 2), rows(row, 3),
                               rows(row, 4)};
      if (const std::optional<int> symbol = encoder_.observe(sample)) {
        symbols.push_back(*symbol);
        events.push_back({static_cast<double>(row), encoder_.last_event().leg_start,
                          encoder_.last_event().leg_end});
      }
    }
    return {std::move(symbols), std::move(events)};
  }

 private:
  static const TrackEncoderParams& checked(const EncoderSpec& spec) {
    if (!spec.tracks_based()) {
      throw py::value_error("the \"" + spec.name +
                            "\" encoder does not encode tracks (its symbols come from outside; "
                            "track encoders: heading_change, turn_leg_ratio)");
    }
    return spec.track;
  }

  EncoderSpec spec_;
  TrackEncoder encoder_;
};

EncoderSpec encoder_spec_from_python(py::handle spec) {
  if (py::isinstance<BehaviorModel>(spec)) return spec.cast<const BehaviorModel&>().encoder;
  return parse_encoder_spec(json_from_python(spec, "encoder"), "/encoder");
}

py::object encode_result(std::pair<std::vector<int>, std::vector<std::array<double, 3>>>&& result,
                         bool events) {
  py::array_t<int> symbols = array_from_vector(std::move(result.first));
  if (!events) return std::move(symbols);
  py::array_t<double> timing({static_cast<py::ssize_t>(result.second.size()), py::ssize_t{3}});
  auto view = timing.mutable_unchecked<2>();
  for (std::size_t k = 0; k < result.second.size(); ++k) {
    for (py::ssize_t column = 0; column < 3; ++column) {
      view(static_cast<py::ssize_t>(k), column) =
          result.second[k][static_cast<std::size_t>(column)];
    }
  }
  return py::make_tuple(symbols, timing);
}

const char* const kEncodeDoc =
    "Symbols of an n×5 array of one agent's track samples (t, x, y, vx, vy) in time order.\n"
    "With events=True, (symbols, events): events[k] = (row of the sample that emitted symbol\n"
    "k, its leg's start time, its leg's end time), as augurd reports them.";

}  // namespace

void register_encoders(py::module_& module) {
  py::class_<Encoder>(module, "Encoder",
                      "A track encoder (heading_change or turn_leg_ratio) for one agent, made "
                      "from an\nencoder spec (a dict, as in a model file's \"encoder\", or a "
                      "BehaviorModel). It keeps\nits state between calls: reset() starts a new "
                      "episode.")
      .def(py::init([](py::handle spec) { return Encoder(encoder_spec_from_python(spec)); }),
           py::arg("spec"))
      .def_property_readonly(
          "spec", [](const Encoder& self) { return json_to_python(self.spec().to_json()); },
          "The spec with every default filled in.")
      .def_property_readonly(
          "alphabet_size", [](const Encoder& self) { return self.spec().alphabet_size(); },
          "M, the number of symbols it emits.")
      .def("reset", [](Encoder& self) { self.encoder().reset(); })
      .def(
          "observe",
          [](Encoder& self, double t, double x, double y, double vx, double vy) {
            return self.encoder().observe({t, x, y, vx, vy});
          },
          py::arg("t"), py::arg("x"), py::arg("y"), py::arg("vx"), py::arg("vy"),
          "One sample; the symbol when an event completes, else None.")
      .def_property_readonly(
          "last_event",
          [](Encoder& self) {
            return py::make_tuple(self.encoder().last_event().leg_start,
                                  self.encoder().last_event().leg_end);
          },
          "(leg_start, leg_end) of the last symbol's event, in sample time.")
      .def(
          "encode",
          [](Encoder& self,
             const py::array_t<double, py::array::c_style | py::array::forcecast>& samples,
             bool events) { return encode_result(self.encode(samples), events); },
          py::arg("samples"), py::arg("events") = false, kEncodeDoc);
  module.def(
      "encode",
      [](const py::array_t<double, py::array::c_style | py::array::forcecast>& samples,
         py::handle spec, bool events) {
        Encoder encoder(encoder_spec_from_python(spec));
        return encode_result(encoder.encode(samples), events);
      },
      py::arg("samples"), py::arg("encoder"), py::arg("events") = false,
      (std::string(kEncodeDoc) + "\nA fresh Encoder(encoder) each call.").c_str());

  module.def(
      "read_track_file",
      [](const std::string& path, const std::string& format, double fps, double hz,
         double max_gap) {
        const auto file_format = cli::track_file_format(format);
        if (!file_format) {
          throw py::value_error("unknown format '" + format + "' (obsmat, trajnet or csv)");
        }
        std::ifstream in(path);
        if (!in) throw cli::TrackFileError(path + ": cannot read");
        cli::TrackFileOptions options;
        options.fps = fps;
        options.hz = hz;
        options.max_gap_s = max_gap;
        std::vector<cli::TrackFrame> frames;
        {
          py::gil_scoped_release release;
          frames = cli::read_track_file(in, path, *file_format, options);
        }
        py::ssize_t rows = 0;
        for (const auto& frame : frames) rows += static_cast<py::ssize_t>(frame.tracks.size());
        py::array_t<double> out({rows, py::ssize_t{6}});
        auto view = out.mutable_unchecked<2>();
        py::ssize_t row = 0;
        for (const auto& frame : frames) {
          for (const auto& sample : frame.tracks) {
            view(row, 0) = frame.t;
            view(row, 1) = static_cast<double>(sample.agent_id);
            view(row, 2) = sample.x;
            view(row, 3) = sample.y;
            view(row, 4) = sample.vx;
            view(row, 5) = sample.vy;
            ++row;
          }
        }
        return out;
      },
      py::arg("path"), py::arg("format"), py::arg("fps") = 0.0, py::arg("hz") = 0.0,
      py::arg("max_gap") = 0.0,
      "A pedestrian-annotation track file read as `augur publish-tracks --format` reads it: an\n"
      "n×6 array of rows (t, agent_id, x, y, vx, vy) in frame order. format: 'obsmat', 'trajnet'\n"
      "(both need fps: t = frame / fps) or 'csv'; hz resamples every track; a gap longer than\n"
      "max_gap s (default 3 median intervals) splits a track. Raises augur.TrackFileError.");
}

}  // namespace augur::python
