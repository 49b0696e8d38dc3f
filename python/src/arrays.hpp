#pragma once
// numpy in and out for rotkit's Python module: inputs are read as
// C-contiguous float64 arrays (converted by numpy when they are not, e.g. a
// list, an int array or a strided view), checked against the shape a
// function expects, and outputs are new numpy arrays that own their data.
// A wrong shape or an input numpy cannot read as numbers is a ValueError
// that names the expected shape.

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstddef>
#include <initializer_list>
#include <sstream>
#include <string>
#include <vector>

namespace rotkit_python {

namespace nb = nanobind;

using Float64In = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using NumpyArray = nb::ndarray<nb::numpy, double>;
using Float64Out = nb::ndarray<double, nb::c_contig, nb::device::cpu>;

/// Above this many elements a batch loop releases the GIL (below it the
/// release costs more than it frees).
constexpr std::size_t kReleaseGilAbove = 256;

inline std::string shape_text(const std::vector<std::size_t>& shape) {
  std::ostringstream out;
  out << "(";
  for (std::size_t i = 0; i < shape.size(); ++i) out << (i ? ", " : "") << shape[i];
  out << (shape.size() == 1 ? ",)" : ")");
  return out.str();
}

/// "(3, 3) or (N, 3, 3)" for the item shape {3, 3}.
inline std::string expected_text(std::initializer_list<std::size_t> item, bool batch) {
  std::vector<std::size_t> shape(item);
  std::string one = shape_text(shape);
  if (!batch) return one;
  std::string many = "(N" + (shape.empty() ? std::string(",)") : ", " + one.substr(1));
  if (shape.size() == 1) many = "(N, " + std::to_string(shape[0]) + ")";
  return one + " or " + many;
}

/// A float64 view of a Python object, and the reference that keeps it alive.
struct Float64 {
  Float64In array;
  nb::object keep;
  const double* data() const { return array.data(); }
  std::size_t ndim() const { return array.ndim(); }
  std::size_t size() const { return array.size(); }
  std::vector<std::size_t> shape() const {
    std::vector<std::size_t> s(array.ndim());
    for (std::size_t i = 0; i < s.size(); ++i) s[i] = array.shape(i);
    return s;
  }
};

/// The object as a C-contiguous float64 array: itself when it already is
/// one, else numpy.ascontiguousarray(obj, dtype=float64). `expected` (a
/// shape's text) is called only to word an error.
template <class Expected>
Float64 to_float64(nb::handle obj, const char* name, Expected&& expected) {
  Float64 out;
  if (nb::try_cast<Float64In>(obj, out.array, false)) return out;
  auto fail = [&] {
    return nb::value_error((std::string(name) + " must be an array of numbers of shape " + expected()).c_str());
  };
  try {
    // Kept for the life of the process (released, never decref'd at exit).
    static nb::handle ascontiguousarray =
        nb::object(nb::module_::import_("numpy").attr("ascontiguousarray")).release();
    out.keep = ascontiguousarray(obj, nb::arg("dtype") = "float64");
  } catch (const nb::python_error&) {
    throw fail();
  }
  if (!nb::try_cast<Float64In>(out.keep, out.array, false)) throw fail();
  return out;
}

inline Float64 to_float64(nb::handle obj, const char* name, const char* expected) {
  return to_float64(obj, name, [expected] { return std::string(expected); });
}

/// An input of one item of shape `item`, or N of them stacked along a first
/// axis (N may be 0).
struct Batch {
  Float64 values;
  std::size_t count = 1;
  bool single = true;
  std::size_t stride = 0;  // doubles per item
  const double* item(std::size_t i) const { return values.data() + i * stride; }
};

inline Batch to_batch(nb::handle obj, const char* name, std::initializer_list<std::size_t> item) {
  auto expected = [item] { return expected_text(item, true); };
  Batch b{to_float64(obj, name, expected)};
  const Float64In& a = b.values.array;
  const std::size_t k = item.size();
  const std::size_t offset = a.ndim() == k + 1 ? 1 : 0;
  bool fits = a.ndim() == k || a.ndim() == k + 1;
  std::size_t stride = 1;
  std::size_t j = 0;
  for (std::size_t d : item) {
    if (fits && a.shape(offset + j) != d) fits = false;
    stride *= d;
    ++j;
  }
  if (!fits) {
    throw nb::value_error(
        (std::string(name) + " must have shape " + expected() + ", got " + shape_text(b.values.shape())).c_str());
  }
  b.single = offset == 0;
  b.count = b.single ? 1 : a.shape(0);
  b.stride = stride;
  return b;
}

/// A new numpy float64 array of shape `item` (single) or (n, item...), and
/// where to write it.
inline NumpyArray new_array(std::size_t n, bool single, std::initializer_list<std::size_t> item, double*& data) {
  std::size_t shape[4];
  std::size_t ndim = 0, total = 1;
  if (!single) shape[ndim++] = n, total = n;
  for (std::size_t d : item) shape[ndim++] = d, total *= d;
  data = new double[total == 0 ? 1 : total];
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return NumpyArray(data, ndim, shape, owner);
}

/// Runs body(i) for i in [0, n), without the GIL when n is large.
template <class Body>
void for_each_index(std::size_t n, Body&& body) {
  if (n > kReleaseGilAbove) {
    nb::gil_scoped_release release;
    for (std::size_t i = 0; i < n; ++i) body(i);
  } else {
    for (std::size_t i = 0; i < n; ++i) body(i);
  }
}

}  // namespace rotkit_python
