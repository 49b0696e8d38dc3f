#pragma once
// rotkit::legoland — camera geometry of one image (Förstner 1999, sec. 4.2,
// eq. 20).
//
// Conventions (the README's "Conventions"): pixel (x, y) with x right, y down, origin at the
// centre of the top-left pixel; camera frame x right, y down, z forward;
// interior orientation = principal point (x0, y0) and principal distance
// c > 0, both in pixels. A pixel's ray is N(x − x0, y − y0, c); a segment's
// interpretation plane has the normal N(p_s × p_e). Vanishing points are
// homogeneous image points (x, y, w), w = 0 for points at infinity.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <optional>
#include <sstream>

#include "rotkit/detail/checks.hpp"
#include "rotkit/errors.hpp"
#include "rotkit/representations.hpp"

namespace rotkit {
namespace legoland {

/// A straight image line segment from `start` to `end`, in pixels.
///
/// `covariance`, when present, is the 2×2 covariance (pixels²) of the two
/// endpoints' displacements across the segment, (e_start, e_end) along
/// ν = (−t_y, t_x), t = N(end − start): what a line fit knows of the
/// segment's offset and angle, correlated (line_refit.hpp fills it).
/// Absent, the noise model's isotropic endpoint σ stands in.
template <typename S = double>
struct BasicSegment {
  Vector2<S> start;
  Vector2<S> end;
  std::optional<Matrix2<S>> covariance{};
  S length() const { return (end - start).norm(); }
};
using Segment = BasicSegment<double>;

/// An image's size in pixels.
struct ImageSize {
  int width = 0, height = 0;
};

/// Principal point (x0, y0) and principal distance c > 0, in pixels.
template <typename S = double>
struct BasicInteriorOrientation {
  Vector2<S> principal_point;
  S principal_distance;
};
using InteriorOrientation = BasicInteriorOrientation<double>;

namespace detail {

/// T as a parameter type that template argument deduction skips (C++20's
/// std::type_identity_t): S is deduced from the other arguments, so an
/// Eigen expression such as r.col(k) converts to Vector3<S> as it would for
/// a non-template function.
template <class T>
struct NonDeducedType {
  using type = T;
};
template <class T>
using NonDeduced = typename NonDeducedType<T>::type;

template <typename S = double>
void check_interior_orientation(const BasicInteriorOrientation<S>& io, const char* where) {
  rotkit::detail::require_finite(io.principal_point, where, "principal point");
  if (!(io.principal_distance > 0) || !std::isfinite(io.principal_distance)) {
    std::ostringstream out;
    out << "the principal distance must be finite and positive, got " << io.principal_distance;
    rotkit::detail::fail(where, out.str());
  }
}

/// The sign of a direction that a vanishing point fixes only up to sign:
/// z ≥ 0 (in front of the camera); at z = 0 (a point at infinity) x > 0, or
/// y > 0 when x = 0 too.
template <typename S = double>
Vector3<S> forward(const Vector3<S>& d) {
  const bool flip = d.z() < 0 || (d.z() == 0 && (d.x() < 0 || (d.x() == 0 && d.y() < 0)));
  return flip ? Vector3<S>(-d) : d;
}

/// An orthonormal basis (t1, t2) of the plane ⊥ the unit vector d, as the
/// columns of a 3×2 matrix; t2 = d × t1, so (t1, t2, d) is right-handed.
/// The tangent plane of a direction, and the plane of the great circle ⊥ d.
template <typename S>
Eigen::Matrix<S, 3, 2> tangent_basis(const Vector3<S>& d) {
  Eigen::Matrix<S, 3, 2> t;
  t.col(0) = d.unitOrthogonal();
  t.col(1) = d.cross(t.col(0));
  return t;
}

/// The unnormalised ray (x − x0, y − y0, c) of a pixel.
template <typename S = double>
Vector3<S> ray(const NonDeduced<Vector2<S>>& pixel, const BasicInteriorOrientation<S>& io) {
  return Vector3<S>(pixel.x() - io.principal_point.x(), pixel.y() - io.principal_point.y(),
                         io.principal_distance);
}

}  // namespace detail

/// Unit direction of a pixel's ray in the camera frame, N(x − x0, y − y0, c).
template <typename S = double>
Vector3<S> direction(const detail::NonDeduced<Vector2<S>>& pixel, const BasicInteriorOrientation<S>& io) {
  const char* where = "legoland::direction";
  rotkit::detail::require_finite(pixel, where, "pixel");
  detail::check_interior_orientation(io, where);
  return detail::ray(pixel, io).normalized();
}

/// Unit normal of a segment's interpretation plane (the plane through the
/// projection centre and the segment), N(p_s × p_e), eq. 20. Its sign follows
/// the segment's orientation. Throws for a zero-length or non-finite segment.
template <typename S = double>
Vector3<S> normal(const BasicSegment<S>& segment, const BasicInteriorOrientation<S>& io) {
  const char* where = "legoland::normal";
  rotkit::detail::require_finite(segment.start, where, "segment start");
  rotkit::detail::require_finite(segment.end, where, "segment end");
  detail::check_interior_orientation(io, where);
  const Vector3<S> m = detail::ray(segment.start, io).cross(detail::ray(segment.end, io));
  const S n = m.norm();
  if (!(n > 0)) rotkit::detail::fail(where, "the segment has zero length (its start equals its end)");
  return m / n;
}

/// The camera direction of a homogeneous vanishing point v = (x, y, w):
/// N(x − w x0, y − w y0, w c), with the sign that makes z ≥ 0 (in front of
/// the camera; for a point at infinity, x > 0, or y > 0). v and −3v give the
/// same direction. Throws for v = 0.
template <typename S = double>
Vector3<S> direction_from_vanishing_point(const detail::NonDeduced<Vector3<S>>& v, const BasicInteriorOrientation<S>& io) {
  const char* where = "legoland::direction_from_vanishing_point";
  rotkit::detail::require_finite(v, where, "vanishing point");
  detail::check_interior_orientation(io, where);
  const Vector3<S> d(v.x() - v.z() * io.principal_point.x(), v.y() - v.z() * io.principal_point.y(),
                          v.z() * io.principal_distance);
  const S n = d.norm();
  if (!(n > 0)) rotkit::detail::fail(where, "the vanishing point is the zero vector");
  return detail::forward(d) / n;
}

/// The homogeneous vanishing point of a camera direction d: K d / |d| with
/// K = [c 0 x0; 0 c y0; 0 0 1], for the sign of d that direction_from_vanishing_point
/// uses (so w ≥ 0; w = 0 for a direction parallel to the image plane, a point
/// at infinity).
/// Divide by w for the pixel when w ≠ 0. Throws for d = 0.
template <typename S = double>
Vector3<S> vanishing_point_from_direction(const detail::NonDeduced<Vector3<S>>& d, const BasicInteriorOrientation<S>& io) {
  const char* where = "legoland::vanishing_point_from_direction";
  rotkit::detail::require_finite(d, where, "direction");
  detail::check_interior_orientation(io, where);
  const S n = d.norm();
  if (!(n > 0)) rotkit::detail::fail(where, "the direction is the zero vector");
  const Vector3<S> u = detail::forward(d) / n;
  return Vector3<S>(io.principal_distance * u.x() + io.principal_point.x() * u.z(),
                         io.principal_distance * u.y() + io.principal_point.y() * u.z(), u.z());
}

}  // namespace legoland
}  // namespace rotkit

// The precompiled mode (src/legoland/*.cpp): with
// ROTKIT_LEGOLAND_PRECOMPILED these double versions are declared extern here
// and compiled once in rotkit::legoland_precompiled.
#define ROTKIT_LEGOLAND_CAMERA_INSTANTIATIONS(EXTERN) \
  namespace rotkit { \
  namespace legoland { \
  EXTERN template Vector3<double> direction<double>(const Vector2<double>&, const InteriorOrientation&); \
  EXTERN template Vector3<double> normal<double>(const Segment&, const InteriorOrientation&); \
  EXTERN template Vector3<double> direction_from_vanishing_point<double>(const Vector3<double>&, const InteriorOrientation&); \
  EXTERN template Vector3<double> vanishing_point_from_direction<double>(const Vector3<double>&, const InteriorOrientation&); \
  } \
  }
#ifdef ROTKIT_LEGOLAND_PRECOMPILED
ROTKIT_LEGOLAND_CAMERA_INSTANTIATIONS(extern)
#endif
