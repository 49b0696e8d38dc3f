#pragma once
// rotkit.Rotation as the native module sees it: a Python object (defined in
// python/rotkit/_rotation.py) holding a float64 array (..., 4) of unit
// quaternions x, y, z, w. The estimators and legoland read and make those
// objects through these two functions; the batch kernels are in rotation.cpp.

#include <rotkit/rotation.hpp>

#include <cstddef>
#include <vector>

#include "arrays.hpp"

namespace rotkit_python {

/// The rotations of a rotkit.Rotation (any shape, flattened in C order), and
/// whether it is a single one. A TypeError names `name` for other objects.
std::vector<rotkit::Rotationd> rotations_of(nb::handle obj, const char* name, bool* single = nullptr);

/// A new rotkit.Rotation of these rotations: one (single) or a stack of N.
nb::object make_rotation(const std::vector<rotkit::Rotationd>& rotations, bool single);

void bind_rotation(nb::module_& m);
void bind_estimators(nb::module_& m);
void bind_legoland(nb::module_& m);

}  // namespace rotkit_python
