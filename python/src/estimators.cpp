// rotkit.mean, rotkit.align_vectors and the finite groups.

#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>

#include <rotkit/alignment.hpp>
#include <rotkit/groups.hpp>
#include <rotkit/means.hpp>

#include <cstdint>
#include <optional>
#include <string>

#include "py_rotation.hpp"

namespace rotkit_python {

namespace {

using rotkit::Rotationd;

/// Optional weights: none, or one per item.
Eigen::VectorXd weights_of(const nb::object& weights, std::size_t n) {
  if (weights.is_none()) return Eigen::VectorXd();
  const Float64 w = to_float64(weights, "weights", "(N,)");
  if (w.ndim() != 1 || w.size() != n) {
    throw nb::value_error(("weights must have shape (" + std::to_string(n) + ",), got " + shape_text(w.shape())).c_str());
  }
  return Eigen::Map<const Eigen::VectorXd>(w.data(), static_cast<Eigen::Index>(n));
}

nb::tuple mean(nb::handle rotations_obj, const nb::object& weights, const std::string& kind) {
  const std::vector<Rotationd> rotations = rotations_of(rotations_obj, "mean");
  using Mean = rotkit::RotationMean<double> (*)(const std::vector<Rotationd>&, const Eigen::VectorXd&);
  Mean f = nullptr;
  if (kind == "chordal") f = [](const std::vector<Rotationd>& r, const Eigen::VectorXd& w) { return rotkit::mean_chordal(r, w); };
  if (kind == "quaternion") f = [](const std::vector<Rotationd>& r, const Eigen::VectorXd& w) { return rotkit::mean_quaternion(r, w); };
  if (kind == "geodesic") f = [](const std::vector<Rotationd>& r, const Eigen::VectorXd& w) { return rotkit::mean_geodesic(r, w); };
  if (kind == "l1") f = [](const std::vector<Rotationd>& r, const Eigen::VectorXd& w) { return rotkit::median_l1(r, w); };
  if (!f) throw nb::value_error(("mean kind '" + kind + "' is none of 'chordal', 'quaternion', 'geodesic', 'l1'").c_str());
  const Eigen::VectorXd w = weights_of(weights, rotations.size());
  rotkit::RotationMean<double> m{Rotationd(), 0.0};
  {
    nb::gil_scoped_release release;
    m = f(rotations, w);
  }
  return nb::make_tuple(make_rotation({m.mean}, true), m.sigma_angle);
}

rotkit::AlignMethod align_method(const std::string& name) {
  if (name == "svd") return rotkit::AlignMethod::svd;
  if (name == "quaternion") return rotkit::AlignMethod::quaternion;
  if (name == "cayley") return rotkit::AlignMethod::cayley;
  throw nb::value_error(("align_vectors method '" + name + "' is none of 'svd', 'quaternion', 'cayley'").c_str());
}

/// An (N, 3) array as the 3 × N matrix of its rows (the same memory).
Eigen::Map<const Eigen::Matrix3Xd> columns(const Batch& b) {
  return Eigen::Map<const Eigen::Matrix3Xd>(b.values.data(), 3, static_cast<Eigen::Index>(b.count));
}

nb::tuple align_vectors(nb::handle a, nb::handle b, const nb::object& weights, const std::string& method) {
  const Batch ya = to_batch(a, "a", {3});
  const Batch xb = to_batch(b, "b", {3});
  if (ya.count != xb.count) {
    throw nb::value_error(("a has " + std::to_string(ya.count) + " vectors and b has " + std::to_string(xb.count)).c_str());
  }
  const Eigen::VectorXd w = weights_of(weights, ya.count);
  const rotkit::AlignMethod m = align_method(method);
  const Eigen::Matrix3Xd x = columns(xb), y = columns(ya);
  rotkit::Alignment<double> result;
  {
    nb::gil_scoped_release release;
    result = rotkit::align_directions(x, y, w, m);  // y = a ≈ R x = R b
  }
  nb::object r = make_rotation({result.rotation}, true);
  double* data = nullptr;
  NumpyArray covariance = new_array(1, true, {3, 3}, data);
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> view(data);
  view = result.covariance;
  return nb::make_tuple(r, covariance, result.rms);
}

using Group = rotkit::FiniteGroup<double>;

/// A finite group as Python sees it: a reference to one of the three.
struct PyGroup {
  const Group* group;
  const char* name;
};

nb::tuple reduce(const PyGroup& g, nb::handle rotation) {
  bool single = false;
  const std::vector<Rotationd> r = rotations_of(rotation, "reduce", &single);
  std::vector<Rotationd> reduced(r.size());
  std::int64_t* index = new std::int64_t[r.empty() ? 1 : r.size()];
  nb::capsule owner(index, [](void* p) noexcept { delete[] static_cast<std::int64_t*>(p); });
  for_each_index(r.size(), [&](std::size_t i) {
    const Group::Reduction red = g.group->reduce(r[i]);
    reduced[i] = red.rotation;
    index[i] = static_cast<std::int64_t>(red.element);
  });
  if (single) {
    const std::int64_t first = index[0];
    return nb::make_tuple(make_rotation(reduced, true), first);  // owner frees index
  }
  const std::size_t shape[1] = {r.size()};
  return nb::make_tuple(make_rotation(reduced, false), nb::ndarray<nb::numpy, std::int64_t>(index, 1, shape, owner));
}

}  // namespace

void bind_estimators(nb::module_& m) {
  using nb::arg;
  m.def("mean", &mean, arg("rotations"), arg("weights") = nb::none(), arg("kind") = "chordal",
        "(mean, dispersion) of N rotations: kind 'chordal', 'quaternion' (paper 3.2), 'geodesic' or\n"
        "'l1' (robust median). dispersion is the estimated standard deviation (rad) of one\n"
        "unit-weight rotation's angle about the mean.");
  m.def("align_vectors", &align_vectors, arg("a"), arg("b"), arg("weights") = nb::none(), arg("method") = "svd",
        "(rotation, covariance, rms) with a ~ R b for directions a, b of shape (N, 3) (scipy's\n"
        "meaning): method 'svd', 'quaternion' or 'cayley' (paper 3.3). covariance is that of the\n"
        "left error vector, scaled by the variance factor.");
  nb::class_<PyGroup>(m, "FiniteGroup", "A finite rotation group: tetrahedral, octahedral or icosahedral.")
      .def(
          "elements",
          [](const PyGroup& g) { return make_rotation(g.group->elements(), false); },
          "The group's rotations (12, 24 or 60).")
      .def("reduce", &reduce, arg("rotation"),
           "(reduced, index): the member R G of each rotation's class closest to the identity,\n"
           "and the index of G in elements().")
      .def(
          "distance",
          [](const PyGroup& g, nb::handle a_obj, nb::handle b_obj) -> nb::object {
            bool a_single = false, b_single = false;
            const std::vector<Rotationd> a = rotations_of(a_obj, "distance", &a_single);
            const std::vector<Rotationd> b = rotations_of(b_obj, "distance", &b_single);
            const std::size_t n = a.size() == 1 ? b.size() : a.size();
            if (!(a.size() == 1 || b.size() == 1 || a.size() == b.size())) {
              throw nb::value_error("distance: cannot broadcast the two sets of rotations");
            }
            if (a_single && b_single) return nb::float_(g.group->distance(a[0], b[0]));
            double* data = nullptr;
            NumpyArray out = new_array(n, false, {}, data);
            for_each_index(n, [&](std::size_t i) {
              data[i] = g.group->distance(a[a.size() == n ? i : 0], b[b.size() == n ? i : 0]);
            });
            return nb::cast(out);
          },
          arg("a"), arg("b"), "min over G of the angle of a^T b G (rad).")
      .def("__len__", [](const PyGroup& g) { return g.group->order(); })
      .def("__repr__", [](const PyGroup& g) { return std::string("rotkit.") + g.name + "()"; });
  m.def("tetrahedral", [] { return PyGroup{&Group::tetrahedral(), "tetrahedral"}; }, "T: 12 rotations.");
  m.def("octahedral", [] { return PyGroup{&Group::octahedral(), "octahedral"}; }, "O: 24 rotations.");
  m.def("icosahedral", [] { return PyGroup{&Group::icosahedral(), "icosahedral"}; }, "I: 60 rotations.");
}

}  // namespace rotkit_python
