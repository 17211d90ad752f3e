// conversions.cpp: Python objects to and from the core's types: JSON documents and symbol
// sequences (NumPy integer arrays of any width, or lists).
#include <climits>
#include <cstdint>
#include <string>
#include <type_traits>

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

/// Appends symbols [begin, end) of a contiguous array to `sequence`: a plain copy for int, a
/// checked narrowing for wider types.
template <class T>
void append_symbols(const T* begin, const T* end, Sequence& sequence) {
  if constexpr (std::is_same_v<T, int>) {
    sequence.assign(begin, end);
  } else {
    sequence.reserve(static_cast<std::size_t>(end - begin));
    for (const T* symbol = begin; symbol != end; ++symbol)
      sequence.push_back(checked_symbol(*symbol));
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
  if (array.size() == 0 && array.dtype().kind() == 'f')
    return py::array_t<std::int32_t>(array.shape(0));
  const char kind = array.dtype().kind();
  if (kind != 'i' && kind != 'u') {
    throw py::type_error("expected integer symbols, found an array of dtype " +
                         py::str(array.dtype()).cast<std::string>());
  }
  return array;
}

Sequence read_sequence(const py::array& array) {
  if (array.ndim() != 1) {
    throw py::value_error("expected a 1-D array of symbols, found " + std::to_string(array.ndim()) +
                          " dimensions");
  }
  Sequence sequence;
  const bool native = visit_integer_array(array, [&](auto tag) {
    using T = typename decltype(tag)::type;
    if (is_contiguous(array)) {
      const T* symbols = static_cast<const T*>(array.data());
      append_symbols(symbols, symbols + array.shape(0), sequence);
      return;
    }
    const auto view = array.unchecked<T, 1>();
    sequence.resize(static_cast<std::size_t>(view.shape(0)));
    for (py::ssize_t t = 0; t < view.shape(0); ++t) {
      sequence[static_cast<std::size_t>(t)] = checked_symbol(view(t));
    }
  });
  if (!native) return read_sequence(py::array_t<std::int64_t, py::array::forcecast>::ensure(array));
  return sequence;
}

std::vector<Sequence> read_rows(const py::array& array) {
  std::vector<Sequence> sequences;
  const bool native = visit_integer_array(array, [&](auto tag) {
    using T = typename decltype(tag)::type;
    sequences.resize(static_cast<std::size_t>(array.shape(0)));
    if (is_contiguous(array)) {
      const T* row = static_cast<const T*>(array.data());
      for (Sequence& sequence : sequences) {
        append_symbols(row, row + array.shape(1), sequence);
        row += array.shape(1);
      }
      return;
    }
    const auto view = array.unchecked<T, 2>();
    for (py::ssize_t s = 0; s < view.shape(0); ++s) {
      Sequence& sequence = sequences[static_cast<std::size_t>(s)];
      sequence.resize(static_cast<std::size_t>(view.shape(1)));
      for (py::ssize_t t = 0; t < view.shape(1); ++t) {
        sequence[static_cast<std::size_t>(t)] = checked_symbol(view(s, t));
      }
    }
  });
  if (!native) return read_rows(py::array_t<std::int64_t, py::array::forcecast>::ensure(array));
  return sequences;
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

std::vector<Sequence> sequences_from_python(py::handle sequences, py::handle lengths) {
  if (!lengths.is_none()) {
    py::array concatenated = integer_array(sequences);
    if (concatenated.ndim() == 2 && concatenated.shape(1) == 1) {
      concatenated = concatenated.attr("reshape")(-1);
    }
    const Sequence all = read_sequence(concatenated);
    std::vector<Sequence> split;
    std::size_t start = 0;
    for (const int length : read_sequence(integer_array(lengths))) {
      if (length < 0 || start + static_cast<std::size_t>(length) > all.size()) {
        throw py::value_error("lengths add up to more than the " + std::to_string(all.size()) +
                              " samples given");
      }
      split.emplace_back(all.begin() + static_cast<std::ptrdiff_t>(start),
                         all.begin() + static_cast<std::ptrdiff_t>(start + length));
      start += static_cast<std::size_t>(length);
    }
    if (start != all.size()) {
      throw py::value_error("lengths add up to " + std::to_string(start) + ", but " +
                            std::to_string(all.size()) + " samples were given");
    }
    return split;
  }
  if (py::isinstance<py::array>(sequences)) {
    const auto array = py::reinterpret_borrow<py::array>(sequences);
    if (array.ndim() == 2) return read_rows(integer_array(array));
    if (array.dtype().kind() != 'O') {
      throw py::value_error(
          "expected several sequences (a 2-D array, or a list of 1-D arrays); for one sequence "
          "pass [symbols], or give lengths");
    }
  }
  std::vector<Sequence> result;
  for (py::handle sequence : py::iter(sequences)) result.push_back(sequence_from_python(sequence));
  return result;
}

}  // namespace augur::python
