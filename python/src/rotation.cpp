// The batch kernels under rotkit.Rotation (python/rotkit/_rotation.py).
//
// rotkit.Rotation keeps scipy's storage: a float64 array (..., 4) of unit
// quaternions x, y, z, w, sign as stored. The Python class owns the shapes,
// the arguments and scipy's errors; these kernels own the loops. Each takes
// rows of a C-contiguous (M, k) array (the Python side flattens the leading
// dimensions) and returns a new (M, ...) array. Where two inputs meet, one
// of them may be a single row, which broadcasts.
//
// Every conversion is rotkit's own (include/rotkit/representations.hpp):
// accurate at 0 and at 180 degrees.

#include <nanobind/stl/string.h>

#include <rotkit/representations.hpp>
#include <rotkit/rotation.hpp>

#include <cmath>
#include <cstdint>
#include <string>

#include "py_rotation.hpp"

namespace rotkit_python {

namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using RowMatrix = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

/// A quaternion stored x, y, z, w (scipy's order).
Quaterniond read_quat(const double* p) { return Quaterniond(p[3], p[0], p[1], p[2]); }

void write_quat(const Quaterniond& q, double* out) {
  out[0] = q.x(), out[1] = q.y(), out[2] = q.z(), out[3] = q.w();
}

Vector3d read3(const double* p) { return Vector3d(p[0], p[1], p[2]); }

void write3(const Vector3d& v, double* out) { out[0] = v.x(), out[1] = v.y(), out[2] = v.z(); }

/// Rows of an (M, item...) input: its data, M, and doubles per row.
struct Rows {
  Float64 values;
  std::size_t count = 0;
  std::size_t stride = 0;
  const double* row(std::size_t i) const { return values.data() + i * stride; }
};

Rows rows_of(nb::handle obj, const char* name, std::initializer_list<std::size_t> item) {
  Batch b = to_batch(obj, name, item);
  if (b.single) throw nb::value_error((std::string(name) + ": the kernels take a stack of rows").c_str());
  return Rows{std::move(b.values), b.count, b.stride};
}

/// The number of rows of a binary operation: one of the two may be 1.
std::size_t broadcast_rows(std::size_t a, std::size_t b, const char* what) {
  if (a == b || b == 1) return a;
  if (a == 1) return b;
  throw nb::value_error((std::string(what) + ": cannot broadcast " + std::to_string(a) + " rows with " +
                         std::to_string(b))
                            .c_str());
}

/// Fills `out`, a C-contiguous float64 array of n rows of `item` that the
/// caller allocated (numpy's allocation is cheaper than a new array's
/// export, which dominated a single rotation's call), row by row by
/// write(i, row).
template <class Write>
void fill_rows(nb::handle out, std::size_t n, std::initializer_list<std::size_t> item, Write&& write) {
  Float64Out o;
  std::size_t stride = 1;
  for (std::size_t d : item) stride *= d;
  if (!nb::try_cast<Float64Out>(out, o, false) || o.size() != n * stride) {
    throw nb::value_error("out: expected a C-contiguous float64 array of the result's shape");
  }
  double* data = o.data();
  for_each_index(n, [&](std::size_t i) { write(i, data + i * stride); });
}

/// p (x, y, z, w) divided by its norm, written to o; false (and zeros) for a
/// zero or non-finite norm.
bool write_normalized(const double* p, double* o) {
  const double n = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3]);
  if (!(n > 0) || !std::isfinite(n)) {
    o[0] = o[1] = o[2] = o[3] = 0;
    return false;
  }
  o[0] = p[0] / n, o[1] = p[1] / n, o[2] = p[2] / n, o[3] = p[3] / n;
  return true;
}

/// Unit quaternions from any non-zero ones; a zero (or non-finite) norm is
/// scipy's ValueError.
void quat_normalize(nb::handle quat, nb::handle out) {
  const Rows q = rows_of(quat, "quat", {4});
  bool bad = false;
  fill_rows(out, q.count, {4}, [&](std::size_t i, double* o) {
    if (!write_normalized(q.row(i), o)) bad = true;
  });
  if (bad) throw nb::value_error("Found zero norm quaternions in `quat`.");
}

/// The matrix of a unit quaternion in the homogeneous form scipy uses
/// (diagonal w² + x² − y² − z², ...): equal to rotkit's
/// matrix_from_unit_quaternion to rounding, and, like scipy's, exactly 0 and
/// ±1 for the quarter and half turns about the axes (whose normalised
/// components square to 0.4999999999999999 each).
void quat_to_matrix(nb::handle quat, nb::handle out) {
  const Rows q = rows_of(quat, "quat", {4});
  fill_rows(out, q.count, {3, 3}, [&](std::size_t i, double* o) {
    const double* p = q.row(i);
    const double x = p[0], y = p[1], z = p[2], w = p[3];
    const double xx = x * x, yy = y * y, zz = z * z, ww = w * w;
    const double xy = x * y, zw = z * w, xz = x * z, yw = y * w, yz = y * z, xw = x * w;
    o[0] = xx - yy - zz + ww, o[1] = 2 * (xy - zw), o[2] = 2 * (xz + yw);
    o[3] = 2 * (xy + zw), o[4] = -xx + yy - zz + ww, o[5] = 2 * (yz - xw);
    o[6] = 2 * (xz - yw), o[7] = 2 * (yz + xw), o[8] = -xx - yy + zz + ww;
  });
}

/// The quaternion of a rotation matrix by Shepperd's choice among w, x, y, z
/// of the component with the largest square (4w² = 1 + tr R,
/// 4q_i² = 1 + 2r_ii − tr R), which is made positive: scipy's choice, so
/// that the stored sign is scipy's too. Then normalised.
Quaterniond shepperd(const RowMatrix& m) {
  const double trace = m(0, 0) + m(1, 1) + m(2, 2);
  int choice = 3;
  double best = trace;
  for (int k = 0; k < 3; ++k) {
    if (m(k, k) > best) best = m(k, k), choice = k;
  }
  double x, y, z, w;
  if (choice == 3) {
    w = 1 + trace, x = m(2, 1) - m(1, 2), y = m(0, 2) - m(2, 0), z = m(1, 0) - m(0, 1);
  } else if (choice == 0) {
    x = 1 - trace + 2 * m(0, 0), y = m(1, 0) + m(0, 1), z = m(2, 0) + m(0, 2), w = m(2, 1) - m(1, 2);
  } else if (choice == 1) {
    x = m(1, 0) + m(0, 1), y = 1 - trace + 2 * m(1, 1), z = m(2, 1) + m(1, 2), w = m(0, 2) - m(2, 0);
  } else {
    x = m(2, 0) + m(0, 2), y = m(2, 1) + m(1, 2), z = 1 - trace + 2 * m(2, 2), w = m(1, 0) - m(0, 1);
  }
  const double n = std::sqrt(x * x + y * y + z * z + w * w);
  return Quaterniond(w / n, x / n, y / n, z / n);
}

/// Quaternions of (M, 3, 3) matrices and, unless assume_valid, a code per
/// matrix: 0 a rotation (M Mᵀ = I to scipy's isclose, atol 1e-12 and rtol
/// 1e-5), 1 not orthogonal (the caller replaces it by its nearest rotation),
/// 2 a determinant ≤ 0 (the caller raises).
void matrix_to_quat(nb::handle matrix, bool assume_valid, nb::handle out, nb::handle codes_out) {
  const Rows m = rows_of(matrix, "matrix", {3, 3});
  nb::ndarray<std::int8_t, nb::c_contig, nb::device::cpu> code_view;
  if (!nb::try_cast(codes_out, code_view, false) || code_view.size() != m.count) {
    throw nb::value_error("codes: expected a C-contiguous int8 array of one code per matrix");
  }
  std::int8_t* codes = code_view.data();
  fill_rows(out, m.count, {4}, [&](std::size_t i, double* o) {
    const Eigen::Map<const RowMatrix> r(m.row(i));
    codes[i] = 0;
    if (!assume_valid) {
      if (!(r.determinant() > 0)) {
        codes[i] = 2;
        o[0] = o[1] = o[2] = o[3] = 0;
        return;
      }
      const Matrix3d gram = r * r.transpose();
      for (int a = 0; a < 3 && codes[i] == 0; ++a) {
        for (int b = 0; b < 3; ++b) {
          const double target = a == b ? 1.0 : 0.0;
          if (!(std::abs(gram(a, b) - target) <= 1e-12 + 1e-5 * target)) {
            codes[i] = 1;
            break;
          }
        }
      }
    }
    write_quat(shepperd(r), o);
  });
}

/// exp map: (sin(θ/2) v/θ, cos(θ/2)), θ = |v|; w < 0 past θ = π, as scipy stores it.
void rotvec_to_quat(nb::handle rotvec, double unit, nb::handle out) {
  const Rows v = rows_of(rotvec, "rotvec", {3});
  fill_rows(out, v.count, {4}, [&](std::size_t i, double* o) {
    write_quat(rotkit::quaternion_from_rotation_vector<double>(unit * read3(v.row(i))), o);
  });
}

/// Rotation vectors, angle in [0, π] (the sign of w is made positive first).
void quat_to_rotvec(nb::handle quat, double unit, nb::handle out) {
  const Rows q = rows_of(quat, "quat", {4});
  fill_rows(out, q.count, {3}, [&](std::size_t i, double* o) {
    write3(unit * rotkit::rotation_vector_from_unit_quaternion(read_quat(q.row(i))), o);
  });
}

/// p q (Hamilton), renormalised as scipy renormalises a product: q first,
/// then p. One of the two may be a single row.
void quat_compose(nb::handle first, nb::handle second, nb::handle out) {
  const Rows p = rows_of(first, "p", {4}), q = rows_of(second, "q", {4});
  const std::size_t n = broadcast_rows(p.count, q.count, "compose");
  fill_rows(out, n, {4}, [&](std::size_t i, double* o) {
    double product[4];
    write_quat(read_quat(p.row(p.count == 1 ? 0 : i)) * read_quat(q.row(q.count == 1 ? 0 : i)), product);
    write_normalized(product, o);
  });
}

/// R v for a unit quaternion (u, w), written to out: with t = 2 u × v,
/// R v = v + w t + u × t (fewer operations than building R); Rᵀ v is the
/// same with −u.
inline void rotate(const double* q, const double* v, double s, double* out) {
  const double ux = s * q[0], uy = s * q[1], uz = s * q[2], w = q[3];
  const double tx = 2 * (uy * v[2] - uz * v[1]), ty = 2 * (uz * v[0] - ux * v[2]), tz = 2 * (ux * v[1] - uy * v[0]);
  out[0] = v[0] + w * tx + (uy * tz - uz * ty);
  out[1] = v[1] + w * ty + (uz * tx - ux * tz);
  out[2] = v[2] + w * tz + (ux * ty - uy * tx);
}

/// R v (or Rᵀ v). One of the two may be a single row.
void quat_apply(nb::handle quat, nb::handle vectors, bool inverse, nb::handle out) {
  const Rows q = rows_of(quat, "quat", {4}), v = rows_of(vectors, "vectors", {3});
  const std::size_t n = broadcast_rows(q.count, v.count, "apply");
  if (q.count == 1 && n > 1) {
    // One rotation, many vectors: its matrix once.
    const Matrix3d m = rotkit::matrix_from_unit_quaternion(read_quat(q.row(0)));
    const Matrix3d r = inverse ? Matrix3d(m.transpose()) : m;
    fill_rows(out, n, {3}, [&](std::size_t i, double* o) { write3(r * read3(v.row(i)), o); });
    return;
  }
  const double sign = inverse ? -1.0 : 1.0;
  fill_rows(out, n, {3}, [&](std::size_t i, double* o) { rotate(q.row(i), v.row(v.count == 1 ? 0 : i), sign, o); });
}

void euler_to_quat(const std::string& seq, nb::handle angles, double unit, nb::handle out) {
  const rotkit::EulerSequence sequence = rotkit::EulerSequence::parse(seq);
  const Rows a = rows_of(angles, "angles", {3});
  fill_rows(out, a.count, {4}, [&](std::size_t i, double* o) {
    write_quat(rotkit::quaternion_from_euler<double>(sequence, unit * read3(a.row(i))), o);
  });
}

/// Euler angles in scipy's ranges; at gimbal lock the third angle is 0.
/// (Radians: the caller still replaces the rows at scipy's wider gimbal band.)
void quat_to_euler(const std::string& seq, nb::handle quat, nb::handle out) {
  const rotkit::EulerSequence sequence = rotkit::EulerSequence::parse(seq);
  const Rows q = rows_of(quat, "quat", {4});
  fill_rows(out, q.count, {3}, [&](std::size_t i, double* o) {
    write3(rotkit::euler_from_unit_quaternion(read_quat(q.row(i)), sequence), o);
  });
}

/// rotkit.Rotation, imported once (kept for the life of the process).
nb::handle rotation_class() {
  static nb::handle cls = nb::object(nb::module_::import_("rotkit._rotation").attr("Rotation")).release();
  return cls;
}

}  // namespace

std::vector<rotkit::Rotationd> rotations_of(nb::handle obj, const char* name, bool* single) {
  if (!nb::isinstance(obj, rotation_class())) {
    throw nb::type_error((std::string(name) + ": expected a rotkit.Rotation").c_str());
  }
  const Float64 q = to_float64(obj.attr("as_quat")(), name, "(..., 4)");  // x, y, z, w
  if (single) *single = nb::cast<bool>(obj.attr("single"));
  std::vector<rotkit::Rotationd> out(q.size() / 4);
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = rotkit::Rotationd::from_quaternion(read_quat(q.data() + 4 * i));
  return out;
}

nb::object make_rotation(const std::vector<rotkit::Rotationd>& rotations, bool single) {
  double* data = nullptr;
  NumpyArray q = new_array(rotations.size(), single, {4}, data);
  for (std::size_t i = 0; i < rotations.size(); ++i) write_quat(rotations[i].as_quaternion(), data + 4 * i);
  return rotation_class().attr("from_quat")(q);
}

void bind_rotation(nb::module_& m) {
  using nb::arg;
  m.def("_quat_normalize", &quat_normalize, arg("quat"), arg("out"));
  m.def("_quat_to_matrix", &quat_to_matrix, arg("quat"), arg("out"));
  m.def("_matrix_to_quat", &matrix_to_quat, arg("matrix"), arg("assume_valid"), arg("out"), arg("codes"));
  m.def("_rotvec_to_quat", &rotvec_to_quat, arg("rotvec"), arg("unit"), arg("out"));
  m.def("_quat_to_rotvec", &quat_to_rotvec, arg("quat"), arg("unit"), arg("out"));
  m.def("_quat_compose", &quat_compose, arg("p"), arg("q"), arg("out"));
  m.def("_quat_apply", &quat_apply, arg("quat"), arg("vectors"), arg("inverse"), arg("out"));
  m.def("_euler_to_quat", &euler_to_quat, arg("seq"), arg("angles"), arg("unit"), arg("out"));
  m.def("_quat_to_euler", &quat_to_euler, arg("seq"), arg("quat"), arg("out"));
}

}  // namespace rotkit_python
