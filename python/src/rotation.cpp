// rotkit.Rotation: scipy's names over rotkit's conversions, batch loops in C++.

#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <rotkit/constants.hpp>
#include <rotkit/rotation.hpp>

#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <tuple>

#include "py_rotation.hpp"

namespace rotkit_python {

namespace {

using rotkit::Rotationd;
using Eigen::Matrix3d;
using Eigen::Vector3d;

Vector3d vector3(const double* p) { return Vector3d(p[0], p[1], p[2]); }

void write3(const Vector3d& v, double* out) {
  out[0] = v.x();
  out[1] = v.y();
  out[2] = v.z();
}

/// The rotations as an array of `item`-shaped rows, each written by write(r, out).
template <class Write>
NumpyArray rows(const PyRotation& self, std::initializer_list<std::size_t> item, Write&& write) {
  double* data = nullptr;
  NumpyArray out = new_array(self.size(), self.single, item, data);
  std::size_t stride = 1;
  for (std::size_t d : item) stride *= d;
  for_each_index(self.size(), [&](std::size_t i) { write(self.r[i], data + i * stride); });
  return out;
}

/// A rotation for each item of a batch input, made by make(pointer to item).
template <class Make>
PyRotation from_rows(nb::handle obj, const char* name, std::initializer_list<std::size_t> item, Make&& make) {
  const Batch b = to_batch(obj, name, item);
  return make_rotation(b.count, b.single, [&](std::size_t i) { return make(b.item(i)); });
}

double angle_unit(bool degrees) { return degrees ? rotkit::kDegree : 1.0; }

/// Broadcasts 1 with N: the size of a binary operation's result, or a
/// ValueError when the sizes differ and neither is one.
std::size_t broadcast(std::size_t a, bool a_single, std::size_t b, bool b_single, const char* what) {
  if (a_single || a == 1) return b_single ? a : b;
  if (b_single || b == 1 || a == b) return a;
  throw nb::value_error((std::string(what) + ": cannot broadcast " + std::to_string(a) + " rotations with " +
                         std::to_string(b) + (std::string(what) == "apply" ? " vectors" : " rotations"))
                            .c_str());
}

PyRotation from_quat(nb::handle q, bool scalar_first) {
  if (scalar_first) {
    return from_rows(q, "quat", {4}, [](const double* p) { return Rotationd::from_quaternion(p[0], p[1], p[2], p[3]); });
  }
  return from_rows(q, "quat", {4}, [](const double* p) { return Rotationd::from_quaternion(p[3], p[0], p[1], p[2]); });
}

NumpyArray as_quat(const PyRotation& self, bool scalar_first) {
  return rows(self, {4}, [scalar_first](const Rotationd& r, double* out) {
    const Eigen::Quaterniond q = r.as_quaternion();
    if (scalar_first) {
      out[0] = q.w(), out[1] = q.x(), out[2] = q.y(), out[3] = q.z();
    } else {
      out[0] = q.x(), out[1] = q.y(), out[2] = q.z(), out[3] = q.w();
    }
  });
}

PyRotation from_matrix(nb::handle m) {
  return from_rows(m, "matrix", {3, 3}, [](const double* p) {
    return Rotationd::from_matrix(Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p));
  });
}

NumpyArray as_matrix(const PyRotation& self) {
  return rows(self, {3, 3}, [](const Rotationd& r, double* out) {
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> view(out);
    view = r.as_matrix();
  });
}

PyRotation from_euler(const std::string& seq, nb::handle angles, bool degrees) {
  const rotkit::EulerSequence sequence = rotkit::EulerSequence::parse(seq);
  const double unit = angle_unit(degrees);
  return from_rows(angles, "angles", {3},
                   [&](const double* p) { return Rotationd::from_euler(sequence, unit * vector3(p)); });
}

NumpyArray as_euler(const PyRotation& self, const std::string& seq, bool degrees) {
  const rotkit::EulerSequence sequence = rotkit::EulerSequence::parse(seq);
  const double unit = 1.0 / angle_unit(degrees);
  return rows(self, {3}, [&](const Rotationd& r, double* out) { write3(unit * r.as_euler(sequence), out); });
}

/// A batch of n values (one when single) as a float or a 1-D array.
template <class Value>
nb::object scalars(std::size_t n, bool single, Value&& value) {
  if (single) return nb::float_(value(0));
  double* data = nullptr;
  NumpyArray out = new_array(n, false, {}, data);
  for_each_index(n, [&](std::size_t i) { data[i] = value(i); });
  return nb::cast(out);
}

PyRotation from_axis_angle(nb::handle axis, nb::handle angle, bool degrees) {
  const Batch a = to_batch(axis, "axis", {3});
  const Batch t = to_batch(angle, "angle", {});
  const std::size_t n = broadcast(a.count, a.single, t.count, t.single, "from_axis_angle");
  const double unit = angle_unit(degrees);
  return make_rotation(n, a.single && t.single, [&](std::size_t i) {
    return Rotationd::from_axis_angle(vector3(a.item(a.count == n ? i : 0)), unit * *t.item(t.count == n ? i : 0));
  });
}

nb::tuple as_axis_angle(const PyRotation& self, bool degrees) {
  const double unit = 1.0 / angle_unit(degrees);
  NumpyArray axes = rows(self, {3}, [](const Rotationd& r, double* out) { write3(r.as_axis_angle().axis, out); });
  nb::object angles = scalars(self.size(), self.single, [&](std::size_t i) { return unit * self.r[i].angle(); });
  return nb::make_tuple(axes, angles);
}

PyRotation compose(const PyRotation& a, const PyRotation& b) {
  const std::size_t n = broadcast(a.size(), a.single, b.size(), b.single, "compose");
  return make_rotation(n, a.single && b.single, [&](std::size_t i) {
    return a.r[a.size() == n ? i : 0] * b.r[b.size() == n ? i : 0];
  });
}

NumpyArray apply(const PyRotation& self, nb::handle vectors, bool inverse) {
  const Batch v = to_batch(vectors, "vectors", {3});
  const std::size_t n = broadcast(self.size(), self.single, v.count, v.single, "apply");
  double* data = nullptr;
  NumpyArray out = new_array(n, self.single && v.single, {3}, data);
  if (self.size() == 1 && n > 1) {
    // One rotation, many vectors: its matrix once.
    const Matrix3d m = inverse ? self.r[0].as_matrix().transpose() : self.r[0].as_matrix();
    for_each_index(n, [&](std::size_t i) {
      Eigen::Map<Vector3d> y(data + 3 * i);
      y = m * Eigen::Map<const Vector3d>(v.item(i));
    });
    return out;
  }
  for_each_index(n, [&](std::size_t i) {
    const Rotationd& r = self.r[self.size() == n ? i : 0];
    const Vector3d x = vector3(v.item(v.count == n ? i : 0));
    write3(inverse ? r.inverse() * x : r * x, data + 3 * i);
  });
  return out;
}

PyRotation random_rotations(std::optional<std::size_t> num, std::optional<std::uint64_t> seed) {
  std::mt19937_64 engine(seed ? *seed : std::random_device{}());
  std::normal_distribution<double> normal;
  // A standard normal 4-vector has a direction uniform on the 3-sphere, so
  // its quaternion is uniform on SO(3) (Haar measure).
  PyRotation out;
  out.single = !num;
  out.r.resize(num ? *num : 1);
  for (Rotationd& r : out.r) {
    const double w = normal(engine), x = normal(engine), y = normal(engine), z = normal(engine);
    r = Rotationd::from_quaternion(w, x, y, z);
  }
  return out;
}

std::size_t checked_index(const PyRotation& self, std::int64_t index) {
  const auto n = static_cast<std::int64_t>(self.size());
  const std::int64_t i = index < 0 ? index + n : index;
  if (i < 0 || i >= n) {
    throw nb::index_error(("index " + std::to_string(index) + " is out of range for " + std::to_string(n) +
                           " rotations")
                              .c_str());
  }
  return static_cast<std::size_t>(i);
}

void require_many(const PyRotation& self, const char* what) {
  if (self.single) throw nb::type_error((std::string("a single rotation has no ") + what).c_str());
}

PyRotation item(const PyRotation& self, nb::handle key) {
  require_many(self, "items");
  if (nb::isinstance<nb::int_>(key)) {
    PyRotation out;
    out.r.push_back(self.r[checked_index(self, nb::cast<std::int64_t>(key))]);
    return out;
  }
  PyRotation out;
  out.single = false;
  if (nb::isinstance<nb::slice>(key)) {
    const auto [start, stop, step, length] = nb::borrow<nb::slice>(key).compute(self.size());
    (void)stop;
    for (std::size_t k = 0; k < length; ++k) {
      out.r.push_back(self.r[static_cast<std::size_t>(static_cast<Py_ssize_t>(start) +
                                                      static_cast<Py_ssize_t>(k) * static_cast<Py_ssize_t>(step))]);
    }
    return out;
  }
  // An array of indices or a boolean mask, read by numpy.
  static nb::handle asarray = nb::object(nb::module_::import_("numpy").attr("asarray")).release();
  nb::object indices = asarray(key);
  const std::string kind = nb::cast<std::string>(indices.attr("dtype").attr("kind"));
  if (kind == "b") indices = indices.attr("nonzero")()[0];
  else if (kind != "i" && kind != "u") throw nb::type_error("rotations are indexed by integers, slices, integer arrays or masks");
  if (kind == "b" && nb::cast<std::size_t>(nb::borrow(key).attr("__len__")()) != self.size()) {
    throw nb::index_error("the boolean mask's length differs from the number of rotations");
  }
  for (nb::handle i : indices.attr("ravel")()) out.r.push_back(self.r[checked_index(self, nb::cast<std::int64_t>(i))]);
  return out;
}

PyRotation concatenate(nb::iterable rotations) {
  PyRotation out;
  out.single = false;
  for (nb::handle h : rotations) {
    const PyRotation& r = as_rotation(h, "concatenate");
    out.r.insert(out.r.end(), r.r.begin(), r.r.end());
  }
  return out;
}

std::string repr(const PyRotation& self) {
  std::ostringstream out;
  out.precision(17);
  auto quat = [&](const Rotationd& r) {
    const Eigen::Quaterniond q = r.as_quaternion();
    out << "[" << q.w() << ", " << q.x() << ", " << q.y() << ", " << q.z() << "]";
  };
  out << "Rotation.from_quat(";
  if (self.single) {
    quat(self.r[0]);
  } else {
    out << "[";
    const std::size_t shown = self.size() <= 6 ? self.size() : 3;
    for (std::size_t i = 0; i < shown; ++i) {
      if (i) out << ", ";
      quat(self.r[i]);
    }
    if (shown < self.size()) out << ", ... (" << self.size() << " rotations)";
    out << "]";
  }
  out << ")";
  return out.str();
}

}  // namespace

const PyRotation& as_rotation(nb::handle obj, const char* name) {
  PyRotation* p = nullptr;
  if (!nb::try_cast<PyRotation*>(obj, p, false) || p == nullptr) {
    throw nb::type_error((std::string(name) + ": expected a rotkit.Rotation").c_str());
  }
  return *p;
}

void bind_rotation(nb::module_& m) {
  using nb::arg;
  nb::class_<PyRotation>(m, "Rotation",
                         "One rotation or N of them (active, y = R x), as unit quaternions.\n\n"
                         "Named like scipy.spatial.transform.Rotation, with rotkit's conventions:\n"
                         "quaternions are w, x, y, z with w >= 0 (scalar_first=False reads and\n"
                         "writes scipy's x, y, z, w), a * b applies b first, and every conversion\n"
                         "is accurate at 0 and 180 degrees. Build one with a from_* method.")
      .def_static("from_quat", &from_quat, arg("quat"), arg("scalar_first") = true,
                  "From quaternions of shape (4,) or (N, 4), normalised; w, x, y, z unless scalar_first=False.")
      .def("as_quat", &as_quat, arg("scalar_first") = true, "Unit quaternions with w >= 0, shape (4,) or (N, 4).")
      .def_static("from_matrix", &from_matrix, arg("matrix"),
                  "From rotation matrices of shape (3, 3) or (N, 3, 3); a matrix that is not a rotation\n"
                  "(to sqrt(eps)) is a ValueError.")
      .def("as_matrix", &as_matrix, "Rotation matrices, shape (3, 3) or (N, 3, 3).")
      .def_static(
          "from_rotvec",
          [](nb::handle v, bool degrees) {
            const double unit = angle_unit(degrees);
            return from_rows(v, "rotvec", {3},
                             [unit](const double* p) { return Rotationd::from_rotation_vector(unit * vector3(p)); });
          },
          arg("rotvec"), arg("degrees") = false, "From rotation vectors r * angle, shape (3,) or (N, 3).")
      .def(
          "as_rotvec",
          [](const PyRotation& self, bool degrees) {
            const double unit = 1.0 / angle_unit(degrees);
            return rows(self, {3},
                        [unit](const Rotationd& r, double* out) { write3(unit * r.as_rotation_vector(), out); });
          },
          arg("degrees") = false, "Rotation vectors with angle in [0, pi], shape (3,) or (N, 3).")
      .def_static("from_euler", &from_euler, arg("seq"), arg("angles"), arg("degrees") = false,
                  "From Euler angles of shape (3,) or (N, 3): seq is 3 axes, upper case intrinsic,\n"
                  "lower case extrinsic (scipy's sequences).")
      .def("as_euler", &as_euler, arg("seq"), arg("degrees") = false,
           "Euler angles in scipy's ranges, shape (3,) or (N, 3).")
      .def_static("from_axis_angle", &from_axis_angle, arg("axis"), arg("angle"), arg("degrees") = false,
                  "From axes (3,)/(N, 3) (normalised) and angles ()/(N,); 1 broadcasts with N.")
      .def("as_axis_angle", &as_axis_angle, arg("degrees") = false,
           "(axes, angles): unit axes (3,)/(N, 3) and angles in [0, pi].")
      .def_static(
          "from_rodrigues",
          [](nb::handle v) {
            return from_rows(v, "rodrigues", {3}, [](const double* p) { return Rotationd::from_rodrigues(vector3(p)); });
          },
          arg("m"), "From Rodrigues vectors m = 2 r tan(angle/2) (paper eq. 3), shape (3,) or (N, 3).")
      .def(
          "as_rodrigues",
          [](const PyRotation& self) {
            return rows(self, {3}, [](const Rotationd& r, double* out) { write3(r.as_rodrigues(), out); });
          },
          "Rodrigues vectors m = 2 r tan(angle/2); a half turn is a ValueError.")
      .def_static(
          "from_cayley",
          [](nb::handle v) {
            return from_rows(v, "cayley", {3}, [](const double* p) { return Rotationd::from_cayley(vector3(p)); });
          },
          arg("u"), "From Cayley vectors u = r tan(angle/2) (paper eq. 5), shape (3,) or (N, 3).")
      .def(
          "as_cayley",
          [](const PyRotation& self) {
            return rows(self, {3}, [](const Rotationd& r, double* out) { write3(r.as_cayley(), out); });
          },
          "Cayley vectors u = r tan(angle/2); a half turn is a ValueError.")
      .def_static(
          "identity",
          [](std::optional<std::size_t> num) {
            PyRotation out;
            out.single = !num;
            out.r.assign(num ? *num : 1, Rotationd::identity());
            return out;
          },
          arg("num") = nb::none(), "The identity, once (num=None) or num times.")
      .def_static("random", &random_rotations, arg("num") = nb::none(), arg("seed") = nb::none(),
                  "Rotations uniform on SO(3); the same seed gives the same rotations.")
      .def_static("concatenate", &concatenate, arg("rotations"), "The rotations of several Rotation objects, in order.")
      .def("__mul__", &compose, arg("other"), nb::is_operator(), "a * b: b first, then a; 1 broadcasts with N.")
      .def("apply", &apply, arg("vectors"), arg("inverse") = false,
           "R v for vectors (3,) or (N, 3); 1 broadcasts with N.")
      .def(
          "inv",
          [](const PyRotation& self) {
            return make_rotation(self.size(), self.single, [&](std::size_t i) { return self.r[i].inverse(); });
          },
          "The inverse rotations.")
      .def(
          "magnitude",
          [](const PyRotation& self) {
            return scalars(self.size(), self.single, [&](std::size_t i) { return self.r[i].angle(); });
          },
          "The rotation angles in [0, pi]: a float, or an array of N.")
      .def(
          "approx_equal",
          [](const PyRotation& self, const PyRotation& other, double atol) {
            const std::size_t n = broadcast(self.size(), self.single, other.size(), other.single, "approx_equal");
            if (self.single && other.single) return nb::cast(self.r[0].angle_to(other.r[0]) <= atol);
            nb::list out;
            for (std::size_t i = 0; i < n; ++i) {
              out.append(self.r[self.size() == n ? i : 0].angle_to(other.r[other.size() == n ? i : 0]) <= atol);
            }
            return nb::object(out);
          },
          arg("other"), arg("atol") = 1e-8, "Whether the angle between the rotations is at most atol (rad).")
      .def_prop_ro("single", [](const PyRotation& self) { return self.single; },
                   "True for one rotation, False for a stack of N (even of one).")
      .def("__len__",
           [](const PyRotation& self) {
             require_many(self, "len");
             return self.size();
           })
      .def("__getitem__", &item, arg("key"), "A rotation by index, or N by slice, index array or mask.")
      .def("__repr__", &repr)
      .def("__getstate__",
           [](const PyRotation& self) { return std::make_tuple(as_quat(self, true), self.single); })
      .def("__setstate__", [](PyRotation& self, const std::tuple<nb::object, bool>& state) {
        PyRotation r = from_quat(std::get<0>(state), true);
        r.single = std::get<1>(state);
        new (&self) PyRotation(std::move(r));
      });
}

}  // namespace rotkit_python
