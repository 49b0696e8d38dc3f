#pragma once
// rotkit::legoland — rotation and interior orientation from vanishing points
// (Förstner 1999, sec. 4.1).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <sstream>
#include <string>

#include "rotkit/detail/checks.hpp"
#include "rotkit/orthonormalize.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/rotation.hpp"
#include "rotkit/legoland/tolerances.hpp"

namespace rotkit {
namespace legoland {

namespace detail {

/// The pixel of a homogeneous vanishing point; throws when it is at infinity
/// (|w| below 1e-12 of |(x, y)|, i.e. beyond 1e12 pixels).
template <typename S = double>
Vector2<S> finite_point(const Vector3<S>& v, int index, const char* where) {
  rotkit::detail::require_finite(v, where, "vanishing point");
  const S scale = std::max(std::abs(v.x()), std::abs(v.y()));
  if (!(std::abs(v.z()) > Tolerances<S>::at_infinity_relative() * scale) || v.z() == 0) {
    std::ostringstream out;
    out << "vanishing point " << index << " is at infinity (w = " << v.z()
        << "): the principal point needs three finite vanishing points";
    rotkit::detail::fail(where, out.str());
  }
  return v.template head<2>() / v.z();
}

}  // namespace detail

/// The rotation whose columns are the directions of three orthogonal
/// vanishing points (4.1.1): D = [d1 d2 d3], d_k = N(x_k − w_k x0, y_k − w_k y0,
/// w_k c), then the closest rotation N(D) (eq. 15 with erratum 2). Column k
/// belongs to v_k; d1 and d2 point forward (z ≥ 0), d3 takes the sign that
/// makes the frame right-handed. Throws for non-finite input and for two
/// vanishing points with the same direction.
template <typename S = double>
Rotation<S> rotation_from_vanishing_points(const detail::NonDeduced<Vector3<S>>& v1, const detail::NonDeduced<Vector3<S>>& v2,
                                                const detail::NonDeduced<Vector3<S>>& v3, const BasicInteriorOrientation<S>& io) {
  const char* where = "legoland::rotation_from_vanishing_points";
  const std::array<Vector3<S>, 3> d = {direction_from_vanishing_point(v1, io),
                                            direction_from_vanishing_point(v2, io),
                                            direction_from_vanishing_point(v3, io)};
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      if (!(d[std::size_t(i)].cross(d[std::size_t(j)]).norm() > Tolerances<S>::parallel_directions())) {
        std::ostringstream out;
        out << "vanishing points " << i + 1 << " and " << j + 1 << " give the same direction";
        rotkit::detail::fail(where, out.str());
      }
    }
  }
  Matrix3<S> m;
  m << d[0], d[1], d[2];
  if (m.determinant() < 0) m.col(2) = -m.col(2);
  return orthonormalize<S>(m);
}

/// From two orthogonal vanishing points; the third direction is d1 × d2.
/// orthonormalize([d1, d2, d1 × d2]) shares the error of d1·d2 ≠ 0 between
/// the two columns.
template <typename S = double>
Rotation<S> rotation_from_vanishing_points(const detail::NonDeduced<Vector3<S>>& v1, const detail::NonDeduced<Vector3<S>>& v2,
                                                const BasicInteriorOrientation<S>& io) {
  const char* where = "legoland::rotation_from_vanishing_points";
  const Vector3<S> d1 = direction_from_vanishing_point(v1, io);
  const Vector3<S> d2 = direction_from_vanishing_point(v2, io);
  const Vector3<S> d3 = d1.cross(d2);
  if (!(d3.norm() > Tolerances<S>::parallel_directions())) rotkit::detail::fail(where, "vanishing points 1 and 2 give the same direction");
  Matrix3<S> m;
  m << d1, d2, d3.normalized();
  return orthonormalize<S>(m);
}

/// Principal point and principal distance from three finite vanishing points
/// of orthogonal directions (4.1.2, with docs/paper.md, erratum 5): the principal
/// point is the orthocentre of the vanishing-point triangle,
///   x0 = −(c·dy)/(x·dy),  y0 = −(c·dx)/(y·dx),
/// c = (p2·p3, p3·p1, p1·p2), dx = (1,1,1) × x, dy = (1,1,1) × y, computed in
/// coordinates centred on the triangle for conditioning; and
/// c² = −(p_i − p)·(p_j − p), equal for all pairs at the orthocentre.
/// Throws for a point at infinity, collinear points (a degenerate
/// triangle), and a triangle that is not acute (c² ≤ 0: no real solution).
template <typename S = double>
BasicInteriorOrientation<S> interior_orientation_from_vanishing_points(const Vector3<S>& v1,
                                                                      const Vector3<S>& v2,
                                                                      const Vector3<S>& v3) {
  const char* where = "legoland::interior_orientation_from_vanishing_points";
  const Vector2<S> q1 = detail::finite_point(v1, 1, where), q2 = detail::finite_point(v2, 2, where),
                        q3 = detail::finite_point(v3, 3, where);
  const Vector2<S> centre = (q1 + q2 + q3) / 3;
  const Vector2<S> p1 = q1 - centre, p2 = q2 - centre, p3 = q3 - centre;
  const S size = std::max({p1.norm(), p2.norm(), p3.norm()});
  const Vector2<S> e1 = p2 - p1, e2 = p3 - p1;
  const S twice_area = e1.x() * e2.y() - e1.y() * e2.x();
  if (!(std::abs(twice_area) > Tolerances<S>::singular_relative() * size * size)) {
    rotkit::detail::fail(where, "the three vanishing points are collinear: the principal point is not determined");
  }
  const Vector3<S> x(p1.x(), p2.x(), p3.x()), y(p1.y(), p2.y(), p3.y());
  const Vector3<S> c(p2.dot(p3), p3.dot(p1), p1.dot(p2));
  const Vector3<S> ones = Vector3<S>::Ones();
  const Vector3<S> dx = ones.cross(x), dy = ones.cross(y);
  const Vector2<S> p(-c.dot(dy) / x.dot(dy), -c.dot(dx) / y.dot(dx));
  const S c2 = -((p1 - p).dot(p2 - p) + (p2 - p).dot(p3 - p) + (p3 - p).dot(p1 - p)) / 3;
  if (!(c2 > 0)) {
    std::ostringstream out;
    out << "the vanishing-point triangle is not acute (c² = " << c2
        << " ≤ 0): no real principal distance fits these vanishing points";
    rotkit::detail::fail(where, out.str());
  }
  return BasicInteriorOrientation<S>{p + centre, std::sqrt(c2)};
}

/// Principal distance from two finite vanishing points of orthogonal
/// directions and a known principal point p: c² = −(p1 − p)·(p2 − p).
/// Throws for a point at infinity and when c² ≤ 0 (the points are not on
/// opposite sides of p as orthogonal directions must be).
template <typename S = double>
S principal_distance_from_vanishing_points(const Vector3<S>& v1, const Vector3<S>& v2,
                                                       const Vector2<S>& principal_point) {
  const char* where = "legoland::principal_distance_from_vanishing_points";
  rotkit::detail::require_finite(principal_point, where, "principal point");
  const Vector2<S> p1 = detail::finite_point(v1, 1, where), p2 = detail::finite_point(v2, 2, where);
  const S c2 = -(p1 - principal_point).dot(p2 - principal_point);
  if (!(c2 > 0)) {
    std::ostringstream out;
    out << "c² = " << c2 << " ≤ 0: these vanishing points cannot belong to orthogonal directions "
        << "with this principal point";
    rotkit::detail::fail(where, out.str());
  }
  return std::sqrt(c2);
}

/// The homogeneous vanishing points K r_k of the columns r_k of R (w ≥ 0).
template <typename S = double>
std::array<Vector3<S>, 3> vanishing_points_of(const Rotation<S>& r, const BasicInteriorOrientation<S>& io) {
  const Matrix3<S> m = r.as_matrix();
  return {vanishing_point_from_direction(m.col(0), io), vanishing_point_from_direction(m.col(1), io),
          vanishing_point_from_direction(m.col(2), io)};
}

}  // namespace legoland
}  // namespace rotkit

// The precompiled mode (src/legoland/*.cpp): with
// ROTKIT_LEGOLAND_PRECOMPILED these double versions are declared extern here
// and compiled once in rotkit::legoland_precompiled.
#define ROTKIT_LEGOLAND_VANISHING_POINTS_INSTANTIATIONS(EXTERN) \
  namespace rotkit { \
  namespace legoland { \
  EXTERN template Rotation<double> rotation_from_vanishing_points<double>(const Vector3<double>&, const Vector3<double>&, const Vector3<double>&, const InteriorOrientation&); \
  EXTERN template Rotation<double> rotation_from_vanishing_points<double>(const Vector3<double>&, const Vector3<double>&, const InteriorOrientation&); \
  EXTERN template InteriorOrientation interior_orientation_from_vanishing_points<double>(const Vector3<double>&, const Vector3<double>&, const Vector3<double>&); \
  EXTERN template double principal_distance_from_vanishing_points<double>(const Vector3<double>&, const Vector3<double>&, const Vector2<double>&); \
  EXTERN template std::array<Vector3<double>, 3> vanishing_points_of<double>(const Rotation<double>&, const InteriorOrientation&); \
  } \
  }
#ifdef ROTKIT_LEGOLAND_PRECOMPILED
ROTKIT_LEGOLAND_VANISHING_POINTS_INSTANTIATIONS(extern)
#endif
