#pragma once
// rotkit::legoland — camera geometry of one image (Förstner 1999, sec. 4.2,
// eq. 20).
//
// Conventions (the README's "Conventions"): pixel (x, y) with x right, y down, origin at the
// centre of the top-left pixel; camera frame x right, y down, z forward;
// interior orientation = principal point (x0, y0) and principal distance
// c > 0, both in pixels, and the lens's radial distortion κ of the
// one-parameter division model (Fitzgibbon 2001; 0: a pinhole). A pixel's
// ray is N(x' − x0, y' − y0, c) with (x', y') the pixel undistorted; a
// segment's interpretation plane has the normal N(p_s × p_e) of its
// undistorted endpoints' rays. Vanishing points are homogeneous points
// (x, y, w) of the undistorted image, w = 0 for points at infinity.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <vector>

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

/// Principal point (x0, y0) and principal distance c > 0, in pixels, and
/// the radial distortion of the lens.
///
/// `distortion` is κ of the one-parameter division model over the radius
/// r₀ = `distortion_radius` (the image's half-diagonal ½√(W² + H²),
/// half_diagonal): a pixel at offset d from the principal point is the image
/// of the undistorted offset d / (1 + κ |d|²/r₀²). κ < 0 is barrel
/// distortion (a phone's main camera about −0.03, a wide-angle lens −0.1 to
/// −0.3), 0 a pinhole (the default, when r₀ is not needed); |κ| < 1.
template <typename S = double>
struct BasicInteriorOrientation {
  Vector2<S> principal_point;
  S principal_distance;
  S distortion = 0;
  S distortion_radius = 0;
};
using InteriorOrientation = BasicInteriorOrientation<double>;

/// An image's half-diagonal ½√(W² + H²), the radius r₀ of the distortion
/// model (BasicInteriorOrientation::distortion_radius).
inline double half_diagonal(const ImageSize& size) { return 0.5 * std::hypot(double(size.width), double(size.height)); }

/// The largest |κ| of the division model that rotkit accepts: at κ = −1 the
/// model maps the corners of an image centred on the principal point to
/// infinity.
constexpr double kMaxDistortion = 1.0;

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
  if (!(std::abs(io.distortion) < S(kMaxDistortion))) {
    std::ostringstream out;
    out << "the distortion κ must be finite with |κ| < " << kMaxDistortion << ", got " << io.distortion;
    rotkit::detail::fail(where, out.str());
  }
  if (io.distortion != 0 && !(io.distortion_radius > 0 && std::isfinite(io.distortion_radius))) {
    std::ostringstream out;
    out << "a distortion κ ≠ 0 needs the distortion radius r₀ (the image's half-diagonal) finite and positive, got "
        << io.distortion_radius;
    rotkit::detail::fail(where, out.str());
  }
}

/// 1 + κ |d|²/r₀², the division model's denominator at the offset d.
template <typename S>
S division(const Vector2<S>& d, const BasicInteriorOrientation<S>& io) {
  return 1 + io.distortion * d.squaredNorm() / (io.distortion_radius * io.distortion_radius);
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

/// The undistorted pixel and the Jacobian of the undistortion there
/// (io checked by the caller): u = x0 + d / w, w = 1 + κ|d|²/r₀², d = x − x0,
/// ∂u/∂x = (I − 2κ d dᵀ / (r₀² w)) / w. NaN beyond the model's reach (w ≤ 0).
template <typename S>
Vector2<S> undistort_point_with_jacobian(const Vector2<S>& pixel, const BasicInteriorOrientation<S>& io,
                                         Matrix2<S>* jacobian) {
  if (io.distortion == 0) {
    if (jacobian) jacobian->setIdentity();
    return pixel;
  }
  const Vector2<S> d = pixel - io.principal_point;
  const S w = division(d, io);
  if (!(w > 0)) {
    if (jacobian) jacobian->setConstant(std::numeric_limits<S>::quiet_NaN());
    return Vector2<S>::Constant(std::numeric_limits<S>::quiet_NaN());
  }
  if (jacobian) {
    const S r02 = io.distortion_radius * io.distortion_radius;
    *jacobian = (Matrix2<S>::Identity() - (2 * io.distortion / (r02 * w)) * d * d.transpose()) / w;
  }
  return io.principal_point + d / w;
}

/// distort_point without its checks: NaN where no pixel maps to the point.
template <typename S>
Vector2<S> distort_unchecked(const Vector2<S>& undistorted, const BasicInteriorOrientation<S>& io) {
  if (io.distortion == 0) return undistorted;
  const Vector2<S> u = undistorted - io.principal_point;
  const S discriminant =
      1 - 4 * io.distortion * u.squaredNorm() / (io.distortion_radius * io.distortion_radius);
  if (!(discriminant >= 0)) return Vector2<S>::Constant(std::numeric_limits<S>::quiet_NaN());
  return io.principal_point + (2 / (1 + std::sqrt(discriminant))) * u;
}

/// How a point map with the Jacobians `js`, `je` at a segment's start and
/// end stretches displacements across it onto the mapped segment `to`: a
/// displacement e along the normal ν becomes one of (ν'ᵀ J ν) e along the
/// mapped segment's normal ν'. NaN for a segment of zero length.
template <typename S>
Vector2<S> across_stretch(const BasicSegment<S>& from, const BasicSegment<S>& to, const Matrix2<S>& js,
                          const Matrix2<S>& je) {
  if (!(to.length() > 0) || !(from.length() > 0)) return Vector2<S>::Constant(std::numeric_limits<S>::quiet_NaN());
  const Vector2<S> t = (from.end - from.start) / from.length(), nu(-t.y(), t.x());
  const Vector2<S> t2 = (to.end - to.start) / to.length(), nu2(-t2.y(), t2.x());
  return Vector2<S>(nu2.dot(js * nu), nu2.dot(je * nu));
}

/// A segment's covariance (of its endpoints' displacements across it,
/// Segment::covariance) carried through a point map that stretches those
/// displacements by `stretch` (across_stretch). Empty when the source has
/// none or the result is not finite.
template <typename S>
std::optional<Matrix2<S>> carried_covariance(const BasicSegment<S>& from, const Vector2<S>& stretch) {
  if (!from.covariance) return std::nullopt;
  const S s0 = stretch.x(), s1 = stretch.y();
  // diag(s) C diag(s), written out so that it stays exactly symmetric
  const Matrix2<S>& c = *from.covariance;
  const S across = s0 * s1 * c(0, 1);
  Matrix2<S> out;
  out << s0 * s0 * c(0, 0), across, across, s1 * s1 * c(1, 1);
  if (!out.allFinite()) return std::nullopt;
  return out;
}

/// The segment undistorted by io's division model (κ ≠ 0, io checked by
/// the caller): its endpoints, its covariance carried, and in `stretch` how
/// displacements across it stretch at its two ends. NaN endpoints beyond
/// the model's reach.
template <typename S>
BasicSegment<S> undistort_unchecked(const BasicSegment<S>& segment, const BasicInteriorOrientation<S>& io,
                                    Vector2<S>& stretch) {
  BasicSegment<S> out;
  Matrix2<S> js, je;
  out.start = undistort_point_with_jacobian<S>(segment.start, io, &js);
  out.end = undistort_point_with_jacobian<S>(segment.end, io, &je);
  if (!out.start.allFinite() || !out.end.allFinite()) {
    stretch.setConstant(std::numeric_limits<S>::quiet_NaN());
    return out;
  }
  stretch = across_stretch(segment, out, js, je);
  out.covariance = carried_covariance(segment, stretch);
  return out;
}

}  // namespace detail

/// The pixel undistorted by io's division model: x0 + d / (1 + κ|d|²/r₀²)
/// for d = pixel − x0 (the pixel itself for κ = 0). Throws invalid_input
/// for a non-finite pixel, a bad interior orientation, or a pixel beyond
/// the model's reach (1 + κ|d|²/r₀² ≤ 0).
template <typename S = double>
Vector2<S> undistort_point(const detail::NonDeduced<Vector2<S>>& pixel, const BasicInteriorOrientation<S>& io) {
  const char* where = "legoland::undistort_point";
  rotkit::detail::require_finite(pixel, where, "pixel");
  detail::check_interior_orientation(io, where);
  const Vector2<S> u = detail::undistort_point_with_jacobian<S>(pixel, io, nullptr);
  if (!u.allFinite()) rotkit::detail::fail(where, "the pixel lies beyond the distortion model's reach (1 + κ|d|²/r₀² ≤ 0)");
  return u;
}

/// The inverse of undistort_point: the pixel of the undistorted point u,
/// x0 + d with d = 2 u' / (1 + √(1 − 4κ|u'|²/r₀²)) for u' = u − x0 (the
/// root of d / (1 + κ|d|²/r₀²) = u' nearest to u'). Throws invalid_input
/// where no pixel maps to u (κ > 0 beyond the radius 1/(2√κ) r₀) and as
/// undistort_point.
template <typename S = double>
Vector2<S> distort_point(const detail::NonDeduced<Vector2<S>>& undistorted, const BasicInteriorOrientation<S>& io) {
  const char* where = "legoland::distort_point";
  rotkit::detail::require_finite(undistorted, where, "point");
  detail::check_interior_orientation(io, where);
  const Vector2<S> d = detail::distort_unchecked<S>(undistorted, io);
  if (!d.allFinite()) rotkit::detail::fail(where, "no pixel of the distortion model maps to the point");
  return d;
}

/// The segment undistorted by io's division model: its endpoints mapped
/// (a straight edge's endpoints then lie on its straight undistorted image)
/// and its covariance carried through the undistortion's Jacobian
/// (detail::carried_covariance). The segment itself for κ = 0. Throws
/// invalid_input as undistort_point.
template <typename S = double>
BasicSegment<S> undistort_segment(const BasicSegment<S>& segment, const BasicInteriorOrientation<S>& io) {
  const char* where = "legoland::undistort_segment";
  rotkit::detail::require_finite(segment.start, where, "segment start");
  rotkit::detail::require_finite(segment.end, where, "segment end");
  detail::check_interior_orientation(io, where);
  if (io.distortion == 0) return segment;
  Vector2<S> stretch;
  const BasicSegment<S> out = detail::undistort_unchecked(segment, io, stretch);
  if (!out.start.allFinite() || !out.end.allFinite()) {
    rotkit::detail::fail(where, "the segment reaches beyond the distortion model (1 + κ|d|²/r₀² ≤ 0)");
  }
  return out;
}

/// undistort_segment of each segment, in order.
template <typename S = double>
std::vector<BasicSegment<S>> undistort_segments(const std::vector<BasicSegment<S>>& segments,
                                                const BasicInteriorOrientation<S>& io) {
  std::vector<BasicSegment<S>> out;
  out.reserve(segments.size());
  for (const BasicSegment<S>& s : segments) out.push_back(undistort_segment(s, io));
  return out;
}

/// Unit direction of a pixel's ray in the camera frame, N(x' − x0, y' − y0,
/// c) for the pixel undistorted (undistort_point).
template <typename S = double>
Vector3<S> direction(const detail::NonDeduced<Vector2<S>>& pixel, const BasicInteriorOrientation<S>& io) {
  const char* where = "legoland::direction";
  rotkit::detail::require_finite(pixel, where, "pixel");
  detail::check_interior_orientation(io, where);
  return detail::ray(io.distortion == 0 ? Vector2<S>(pixel) : undistort_point<S>(pixel, io), io).normalized();
}

/// Unit normal of a segment's interpretation plane (the plane through the
/// projection centre and the segment), N(p_s × p_e), eq. 20, of its
/// undistorted endpoints. Its sign follows the segment's orientation.
/// Throws for a zero-length or non-finite segment.
template <typename S = double>
Vector3<S> normal(const BasicSegment<S>& segment, const BasicInteriorOrientation<S>& io) {
  const char* where = "legoland::normal";
  rotkit::detail::require_finite(segment.start, where, "segment start");
  rotkit::detail::require_finite(segment.end, where, "segment end");
  detail::check_interior_orientation(io, where);
  const BasicSegment<S> u = io.distortion == 0 ? segment : undistort_segment(segment, io);
  const Vector3<S> m = detail::ray(u.start, io).cross(detail::ray(u.end, io));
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
  EXTERN template Vector2<double> undistort_point<double>(const Vector2<double>&, const InteriorOrientation&); \
  EXTERN template Vector2<double> distort_point<double>(const Vector2<double>&, const InteriorOrientation&); \
  EXTERN template Segment undistort_segment<double>(const Segment&, const InteriorOrientation&); \
  EXTERN template std::vector<Segment> undistort_segments<double>(const std::vector<Segment>&, const InteriorOrientation&); \
  EXTERN template Vector3<double> direction_from_vanishing_point<double>(const Vector3<double>&, const InteriorOrientation&); \
  EXTERN template Vector3<double> vanishing_point_from_direction<double>(const Vector3<double>&, const InteriorOrientation&); \
  } \
  }
#ifdef ROTKIT_LEGOLAND_PRECOMPILED
ROTKIT_LEGOLAND_CAMERA_INSTANTIATIONS(extern)
#endif
