// bindings.hpp: what the parts of the Python extension `augur._augur` share: the registration
// function of each part and the conversions between Python objects and the core's types.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "augur/core/algorithms.hpp"

namespace augur::python {

namespace py = pybind11;

// One registration function per source file, called in this order by module.cpp.
void register_errors(py::module_& module);
void register_hmm(py::module_& module);
void register_training(py::module_& module);
void register_recognition(py::module_& module);
void register_encoders(py::module_& module);
void register_client(py::module_& module);

/// A Python object (dict, list, str, numbers, None) as JSON, through Python's json module, so
/// that every rule of JSON (no NaN, string keys) is Python's own. `what` names it in errors.
/// @throws augur::Error [augur.json.*] when the text is not valid JSON (a NaN, for instance).
nlohmann::json json_from_python(py::handle object, const std::string& what);
/// JSON as Python objects (dict, list, str, float, int, bool, None).
py::object json_to_python(const nlohmann::json& json);

/// One symbol sequence from a 1-D integer array-like (NumPy array of any integer type, list).
/// @throws py::type_error for non-integer data, py::value_error for another shape or a value
///         outside the range of int.
Sequence sequence_from_python(py::handle symbols);
/// Many sequences: a 2-D integer array (one sequence per row), or an iterable of 1-D ones; with
/// `lengths` (not None), `sequences` is the 1-D (or n×1) concatenation that hmmlearn takes and
/// lengths says where each sequence ends.
std::vector<Sequence> sequences_from_python(py::handle sequences, py::handle lengths);

/// A vector handed to NumPy without a copy: the array owns it.
template <class T>
py::array_t<T> array_from_vector(std::vector<T>&& values) {
  auto* owned = new std::vector<T>(std::move(values));
  py::capsule owner(owned, [](void* pointer) { delete static_cast<std::vector<T>*>(pointer); });
  return py::array_t<T>(static_cast<py::ssize_t>(owned->size()), owned->data(), owner);
}

}  // namespace augur::python
