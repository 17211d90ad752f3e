// bindings.hpp: what the parts of the Python extension `augur._augur` share: the registration
// function of each part and the conversions between Python objects and the core's types.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "augur/core/algorithms.hpp"
#include "augur/core/density_hmm.hpp"

namespace augur::python {

namespace py = pybind11;

// One registration function per source file, called in this order by module.cpp.
void register_errors(py::module_& module);
void register_hmm(py::module_& module);
void register_training(py::module_& module);
void register_recognition(py::module_& module);
void register_density(py::module_& module);
void register_encoders(py::module_& module);
void register_client(py::module_& module);

/// A Python object (dict, list, str, numbers, None) as JSON, through Python's json module, so
/// that every rule of JSON (no NaN, string keys) is Python's own. `what` names it in errors.
/// @throws augur::Error [augur.json.*] when the text is not valid JSON (a NaN, for instance).
nlohmann::json json_from_python(py::handle object, const std::string& what);
/// JSON as Python objects (dict, list, str, float, int, bool, None).
py::object json_to_python(const nlohmann::json& json);

/// Writes a model's JSON the way `augur train` does (one-space indent, a final newline).
/// @throws augur::Error [augur.cli.604] when the file cannot be opened or written.
void write_json_file(const nlohmann::json& json, const std::string& path);
/// A Python callable as a core callback: it runs with the GIL, from the thread that trains. An
/// empty function for None.
std::function<void(int, double)> python_callback(const py::object& callable);
/// Refuses (py::type_error) a keyword argument that is neither one of the `options` nor in
/// `also_allowed`.
void check_keywords(const py::kwargs& kwargs, const std::set<std::string>& options,
                    const std::set<std::string>& also_allowed);

/// One symbol sequence from a 1-D integer array-like (NumPy array of any integer type, list).
/// @throws py::type_error for non-integer data, py::value_error for another shape or a value
///         outside the range of int.
Sequence sequence_from_python(py::handle symbols);

/// Many sequences as the core's flat SequenceBatch, read without a copy where a view will do:
/// the symbols are the NumPy array's own memory when it is a C-contiguous array of int (int32),
/// the 2-D array of a sequence per row or hmmlearn's concatenated X; other integer types and
/// strided arrays are converted once into one buffer held here, and so is a list of sequences.
/// It holds a reference to the array it views, so the view stays valid while it lives (the
/// core reads it without the GIL: the array must not be written meanwhile, as with any NumPy
/// function that releases the GIL).
class SymbolBatch {
 public:
  /// From a 2-D integer array (one sequence per row), or an iterable of 1-D ones; with
  /// `lengths` (not None), `sequences` is the 1-D (or n×1) concatenation that hmmlearn takes and
  /// lengths says where each sequence ends.
  /// @throws py::type_error for non-integer data, py::value_error for another shape, lengths
  ///         that do not add up, or a value outside the range of int.
  SymbolBatch(py::handle sequences, py::handle lengths);
  SymbolBatch(const SymbolBatch&) = delete;
  SymbolBatch& operator=(const SymbolBatch&) = delete;

  /// The sequences, for augur::log_likelihoods.
  SequenceBatch view() const { return {symbols_, offsets_.data(), offsets_.size() - 1}; }
  /// Whether the symbols are the array's own memory (no copy was made).
  bool borrowed() const { return owner_.ptr() != nullptr; }
  /// Each sequence copied into a std::vector, for the core functions that take them.
  std::vector<Sequence> to_sequences() const;

 private:
  /// Points symbols_ at a 1-D or 2-D integer array's elements in C order: the array itself
  /// when it holds contiguous ints, else a converted copy.
  void borrow_or_convert(const py::array& array);

  py::object owner_;            ///< the array whose memory symbols_ points into, when borrowed
  std::vector<int> converted_;  ///< the symbols, when they had to be converted
  std::vector<std::size_t> offsets_{0};
  const int* symbols_ = nullptr;
};

/// Many sequences, each copied (SymbolBatch(sequences, lengths).to_sequences()).
std::vector<Sequence> sequences_from_python(py::handle sequences, py::handle lengths);

/// One feature sequence from a (T, D) array-like of numbers (any float or integer dtype, a list
/// of lists), copied into the core's row-major FeatureSequence; an empty 1-D input is 0 vectors.
/// @throws py::type_error for non-numbers, py::value_error for another number of dimensions.
FeatureSequence feature_sequence_from_python(py::handle features);

/// Many feature sequences: a list of (T, D) arrays, an (S, T, D) array, or with `lengths` (not
/// None) their row-wise concatenation, split where lengths says (hmmlearn's X, lengths).
/// @throws py::type_error, py::value_error as feature_sequence_from_python(), and for lengths
///         that do not add up to the rows given.
std::vector<FeatureSequence> feature_sequences_from_python(py::handle sequences,
                                                           py::handle lengths);

/// A vector handed to NumPy without a copy: the array owns it.
template <class T>
py::array_t<T> array_from_vector(std::vector<T>&& values) {
  auto* owned = new std::vector<T>(std::move(values));
  py::capsule owner(owned, [](void* pointer) { delete static_cast<std::vector<T>*>(pointer); });
  return py::array_t<T>(static_cast<py::ssize_t>(owned->size()), owned->data(), owner);
}

}  // namespace augur::python
