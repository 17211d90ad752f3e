// conversions.cpp: Python objects to and from the core's types: JSON documents and symbol
// sequences (NumPy integer arrays of any width, or lists; batches viewed in place when they are
// contiguous int32).
#include <climits>
#include <cstdint>
#include <fstream>
#include <functional>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "augur/core/error.hpp"
#include "augur/core/json_numbers.hpp"
#include "augur/core/model.hpp"
#include "bindings.hpp"

namespace augur::python {
namespace {

template <class T>
struct TypeTag {
  using type = T;
};

template <class T>
bool fits_int(T value) {
  if constexpr (std::is_signed_v<T>) {
    return value >= static_cast<T>(INT_MIN) && value <= static_cast<T>(INT_MAX);
  } else {
    return value <= static_cast<std::make_unsigned_t<int>>(INT_MAX);
  }
}

template <class T>
int checked_symbol(T value) {
  if (!fits_int(value)) {
    throw py::value_error("symbol " + std::to_string(value) + " is outside the range of int");
  }
  return static_cast<int>(value);
}

bool is_contiguous(const py::array& array) {
  return (array.flags() & py::array::c_style) != 0;
}

/// Appends symbols [begin, end) of a contiguous array to `symbols`: a plain copy for int, a
/// checked narrowing for wider types (one pass that the compiler vectorises, then a second one
/// for the message only when a value does not fit).
template <class T>
void append_symbols(const T* begin, const T* end, std::vector<int>& symbols) {
  if constexpr (std::is_same_v<T, int>) {
    symbols.insert(symbols.end(), begin, end);
  } else {
    const std::size_t start = symbols.size();
    symbols.resize(start + static_cast<std::size_t>(end - begin));
    int* out = symbols.data() + start;
    bool all_fit = true;
    for (const T* symbol = begin; symbol != end; ++symbol, ++out) {
      all_fit &= fits_int(*symbol);
      *out = static_cast<int>(*symbol);
    }
    if (!all_fit) {
      for (const T* symbol = begin; symbol != end; ++symbol) checked_symbol(*symbol);
    }
  }
}

/// Calls visit(TypeTag<T>{}) with the C type of an integer array's elements; returns false when
/// the array holds anything else (floats, bools, objects, a foreign byte order).
template <class Visitor>
bool visit_integer_array(const py::array& array, Visitor&& visit) {
  if (py::isinstance<py::array_t<std::int64_t>>(array)) {
    visit(TypeTag<std::int64_t>{});
    return true;
  }
  if (py::isinstance<py::array_t<std::int32_t>>(array)) {
    visit(TypeTag<std::int32_t>{});
    return true;
  }
  if (py::isinstance<py::array_t<std::int16_t>>(array)) {
    visit(TypeTag<std::int16_t>{});
    return true;
  }
  if (py::isinstance<py::array_t<std::int8_t>>(array)) {
    visit(TypeTag<std::int8_t>{});
    return true;
  }
  if (py::isinstance<py::array_t<std::uint64_t>>(array)) {
    visit(TypeTag<std::uint64_t>{});
    return true;
  }
  if (py::isinstance<py::array_t<std::uint32_t>>(array)) {
    visit(TypeTag<std::uint32_t>{});
    return true;
  }
  if (py::isinstance<py::array_t<std::uint16_t>>(array)) {
    visit(TypeTag<std::uint16_t>{});
    return true;
  }
  if (py::isinstance<py::array_t<std::uint8_t>>(array)) {
    visit(TypeTag<std::uint8_t>{});
    return true;
  }
  return false;
}

/// `object` as a NumPy array (no copy when it already is one); empty input of no type (an empty
/// list becomes float64 in NumPy) counts as integer.
py::array integer_array(py::handle object) {
  py::array array = py::array::ensure(object);
  if (!array) throw py::type_error("expected an array of integer symbols");
  if (array.size() == 0 && array.dtype().kind() == 'f') {
    return py::array_t<std::int32_t>(
        std::vector<py::ssize_t>(array.shape(), array.shape() + array.ndim()));
  }
  const char kind = array.dtype().kind();
  if (kind != 'i' && kind != 'u') {
    throw py::type_error("expected integer symbols, found an array of dtype " +
                         py::str(array.dtype()).cast<std::string>());
  }
  return array;
}

void require_one_dimension(const py::array& array) {
  if (array.ndim() != 1) {
    throw py::value_error("expected a 1-D array of symbols, found " + std::to_string(array.ndim()) +
                          " dimensions");
  }
}

/// Appends the elements of a 1-D or 2-D integer array, in C order, to `symbols`.
void append_array(const py::array& array, std::vector<int>& symbols) {
  const bool native = visit_integer_array(array, [&](auto tag) {
    using T = typename decltype(tag)::type;
    if (is_contiguous(array)) {
      const T* first = static_cast<const T*>(array.data());
      append_symbols(first, first + array.size(), symbols);
      return;
    }
    symbols.reserve(symbols.size() + static_cast<std::size_t>(array.size()));
    if (array.ndim() == 1) {
      const auto view = array.unchecked<T, 1>();
      for (py::ssize_t t = 0; t < view.shape(0); ++t) symbols.push_back(checked_symbol(view(t)));
    } else {
      const auto view = array.unchecked<T, 2>();
      for (py::ssize_t s = 0; s < view.shape(0); ++s) {
        for (py::ssize_t t = 0; t < view.shape(1); ++t) {
          symbols.push_back(checked_symbol(view(s, t)));
        }
      }
    }
  });
  if (!native)
    append_array(py::array_t<std::int64_t, py::array::forcecast>::ensure(array), symbols);
}

Sequence read_sequence(const py::array& array) {
  require_one_dimension(array);
  Sequence sequence;
  append_array(array, sequence);
  return sequence;
}

}  // namespace

nlohmann::json json_from_python(py::handle object, const std::string& what) {
  // NumPy arrays and scalars become lists and numbers; anything else json cannot write is an error.
  static const auto numpy_to_builtin = [](py::handle value) -> py::object {
    if (py::hasattr(value, "tolist")) return value.attr("tolist")();
    throw py::type_error(py::repr(value).cast<std::string>() + " is not JSON serializable");
  };
  const py::object dumps = py::module_::import("json").attr("dumps");
  const std::string text = dumps(object, py::arg("allow_nan") = false,
                                 py::arg("default") = py::cpp_function(numpy_to_builtin))
                               .cast<std::string>();
  return parse_json_text(text, what);
}

py::object json_to_python(const nlohmann::json& json) {
  return py::module_::import("json").attr("loads")(json.dump());
}

Sequence sequence_from_python(py::handle symbols) {
  return read_sequence(integer_array(symbols));
}

void SymbolBatch::borrow_or_convert(const py::array& array) {
  static_assert(sizeof(int) == sizeof(std::int32_t), "int32 arrays are viewed as int");
  const bool aligned = (array.flags() & py::detail::npy_api::NPY_ARRAY_ALIGNED_) != 0;
  if (py::isinstance<py::array_t<int>>(array) && is_contiguous(array) && aligned) {
    owner_ = array;
    symbols_ = static_cast<const int*>(array.data());
    return;
  }
  converted_.clear();
  append_array(array, converted_);
  symbols_ = converted_.data();
}

SymbolBatch::SymbolBatch(py::handle sequences, py::handle lengths) {
  if (!lengths.is_none()) {
    py::array concatenated = integer_array(sequences);
    if (concatenated.ndim() == 2 && concatenated.shape(1) == 1) {
      concatenated = concatenated.attr("reshape")(-1);
    }
    require_one_dimension(concatenated);
    const auto total = static_cast<std::size_t>(concatenated.shape(0));
    std::size_t start = 0;
    for (const int length : read_sequence(integer_array(lengths))) {
      if (length < 0 || start + static_cast<std::size_t>(length) > total) {
        throw py::value_error("lengths add up to more than the " + std::to_string(total) +
                              " samples given");
      }
      start += static_cast<std::size_t>(length);
      offsets_.push_back(start);
    }
    if (start != total) {
      throw py::value_error("lengths add up to " + std::to_string(start) + ", but " +
                            std::to_string(total) + " samples were given");
    }
    borrow_or_convert(concatenated);
    return;
  }
  if (py::isinstance<py::array>(sequences)) {
    const auto array = py::reinterpret_borrow<py::array>(sequences);
    if (array.ndim() == 2) {
      const py::array rows = integer_array(array);
      const auto row_length = static_cast<std::size_t>(rows.shape(1));
      offsets_.reserve(static_cast<std::size_t>(rows.shape(0)) + 1);
      for (py::ssize_t s = 1; s <= rows.shape(0); ++s) {
        offsets_.push_back(static_cast<std::size_t>(s) * row_length);
      }
      borrow_or_convert(rows);
      return;
    }
    if (array.dtype().kind() != 'O') {
      throw py::value_error(
          "expected several sequences (a 2-D array, or a list of 1-D arrays); for one sequence "
          "pass [symbols], or give lengths");
    }
  }
  // An iterable of sequences: one buffer for them all, allocated once.
  std::vector<py::array> arrays;
  std::size_t total = 0;
  for (py::handle sequence : py::iter(sequences)) {
    arrays.push_back(integer_array(sequence));
    require_one_dimension(arrays.back());
    total += static_cast<std::size_t>(arrays.back().shape(0));
  }
  converted_.reserve(total);
  offsets_.reserve(arrays.size() + 1);
  for (const py::array& array : arrays) {
    append_array(array, converted_);
    offsets_.push_back(converted_.size());
  }
  symbols_ = converted_.data();
}

std::vector<Sequence> SymbolBatch::to_sequences() const {
  const SequenceBatch batch = view();
  std::vector<Sequence> sequences;
  sequences.reserve(batch.size());
  for (std::size_t s = 0; s < batch.size(); ++s) {
    sequences.emplace_back(batch.symbols(s), batch.symbols(s) + batch.length(s));
  }
  return sequences;
}

std::vector<Sequence> sequences_from_python(py::handle sequences, py::handle lengths) {
  return SymbolBatch(sequences, lengths).to_sequences();
}

void write_json_file(const nlohmann::json& json, const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error("augur.cli.604", path, "", "cannot open for writing");
  out << dump_json(json, 1) << "\n";
  if (!out) throw Error("augur.cli.604", path, "", "write failed");
}

std::function<void(int, double)> python_callback(const py::object& callable) {
  if (callable.is_none()) return {};
  return [callable](int index, double loglik) {
    py::gil_scoped_acquire acquire;
    callable(index, loglik);
  };
}

void check_keywords(const py::kwargs& kwargs, const std::set<std::string>& options,
                    const std::set<std::string>& also_allowed) {
  for (const auto& item : kwargs) {
    const std::string name = py::str(item.first);
    if (options.count(name) == 0 && also_allowed.count(name) == 0) {
      throw py::type_error("unexpected keyword argument '" + name + "'");
    }
  }
}

}  // namespace augur::python
