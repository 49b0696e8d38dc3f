#pragma once
// rotkit.Rotation: one rotation or N of them, held as rotkit::Rotation<double>
// values (unit quaternions), so that every conversion is the C++ library's.

#include <rotkit/rotation.hpp>

#include <cstddef>
#include <vector>

#include "arrays.hpp"

namespace rotkit_python {

struct PyRotation {
  std::vector<rotkit::Rotationd> r;
  bool single = true;

  std::size_t size() const { return r.size(); }
};

/// The rotations of a Python object that must be a rotkit.Rotation.
const PyRotation& as_rotation(nb::handle obj, const char* name);

/// A PyRotation of n rotations (single: one), filled by fill(i).
template <class Fill>
PyRotation make_rotation(std::size_t n, bool single, Fill&& fill) {
  PyRotation out;
  out.single = single;
  out.r.resize(n);
  for_each_index(n, [&](std::size_t i) { out.r[i] = fill(i); });
  return out;
}

void bind_rotation(nb::module_& m);
void bind_estimators(nb::module_& m);
void bind_legoland(nb::module_& m);

}  // namespace rotkit_python
