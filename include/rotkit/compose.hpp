#pragma once
// rotkit — closed-form concatenation of Rodrigues and Cayley vectors
// (Förstner 1999, sec. 2.2, eqs. 7–14).
//
// Both follow from the quaternion product (1, a/2)(1, b/2) with no
// trigonometry: for R(m) = R(m') R(m''),
//   m = 2 (2(m' + m'') + m' × m'') / (4 − m'·m'')        (eqs. 7–10)
//   u = (u' + u'' + u' × u'') / (1 − u'·u'')              (eqs. 11–14)
// Eq. 14 in the paper repeats v'v''; the denominator is
// D = 1 − u'u'' − v'v'' − w'w'' (docs/paper.md, erratum 1). D = 0 means that the
// product is a rotation by 180°, which neither vector can represent.

#include <Eigen/Core>

#include <sstream>

#include "rotkit/detail/checks.hpp"
#include "rotkit/representations.hpp"

namespace rotkit {

namespace detail {
template <typename S>
Vector3<S> compose_vectors(const Vector3<S>& a, const Vector3<S>& b, S scale_of_one, const char* where) {
  // With t = scale_of_one (2 for Rodrigues, 1 for Cayley):
  // result = t (t(a + b) + a × b) / (t² − a·b).
  require_finite(a, where, "first vector");
  require_finite(b, where, "second vector");
  const S t = scale_of_one;
  const S d = t * t - a.dot(b);
  const Vector3<S> num = t * (t * (a + b) + a.cross(b));
  if (d == S(0)) {
    fail(where, "the composed rotation is a rotation by 180°, which has no finite vector (D = 0)");
  }
  const Vector3<S> r = num / d;
  if (!r.allFinite()) {
    std::ostringstream out;
    out << "the composed rotation is too close to 180° for a finite vector (D = " << d << ")";
    fail(where, out.str());
  }
  return r;
}
}  // namespace detail

/// Rodrigues vector of R(m1) R(m2), eqs. 7–10. Throws when the product is a
/// rotation by 180° (D = 4 − m1·m2 = 0).
template <typename S>
Vector3<S> compose_rodrigues(const Vector3<S>& m1, const Vector3<S>& m2) {
  return detail::compose_vectors<S>(m1, m2, S(2), "compose_rodrigues");
}

/// Cayley vector of R(u1) R(u2), eqs. 11–14 with the corrected eq. 14.
/// Throws when the product is a rotation by 180° (D = 1 − u1·u2 = 0).
template <typename S>
Vector3<S> compose_cayley(const Vector3<S>& u1, const Vector3<S>& u2) {
  return detail::compose_vectors<S>(u1, u2, S(1), "compose_cayley");
}

}  // namespace rotkit
