// errors.cpp: the core's augur::Error as the Python exception augur.Error (a ValueError) that
// carries its id, source, location (the JSON pointer) and rule; track-file errors likewise.
#include "augur/core/error.hpp"
#include "bindings.hpp"
#include "track_files.hpp"

namespace augur::python {

void register_errors(py::module_& module) {
  static py::exception<Error> error_type(module, "Error", PyExc_ValueError);
  error_type.attr("__module__") = "augur";  // shown as augur.Error in tracebacks
  error_type.doc() =
      "Bad input (a model file, arguments, data), raised by Augur's core.\n\n"
      "Attributes: id (stable, listed in docs/errors.md, e.g. 'augur.model.204'), source (the\n"
      "file or '<input>'), location (a JSON pointer such as '/hmm/A/0', or 'line 3, column 7'),\n"
      "path (the same as location) and rule (what was broken). str() is\n"
      "'<source>: <location>: <rule> [<id>]'.";
  py::register_exception_translator([](std::exception_ptr thrown) {
    try {
      if (thrown) std::rethrow_exception(thrown);
    } catch (const Error& error) {
      py::object instance = py::reinterpret_borrow<py::object>(error_type.ptr())(error.what());
      instance.attr("id") = error.id();
      instance.attr("source") = error.source();
      instance.attr("location") = error.location();
      instance.attr("path") = error.location();
      instance.attr("rule") = error.rule();
      PyErr_SetObject(error_type.ptr(), instance.ptr());
    }
  });
  auto track_file_error =
      py::register_exception<cli::TrackFileError>(module, "TrackFileError", PyExc_ValueError);
  track_file_error.doc() = "A bad line in a track file: str() is 'FILE:LINE: message'.";
  track_file_error.attr("__module__") = "augur";
}

}  // namespace augur::python
