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

namespace rotkit {
namespace legoland {

/// A straight image line segment from `start` to `end`, in pixels.
///
/// `covariance`, when present, is the 2×2 covariance (pixels²) of the two
/// endpoints' displacements across the segment, (e_start, e_end) along
/// ν = (−t_y, t_x), t = N(end − start): what a line fit knows of the
/// segment's offset and angle, correlated (line_refit.hpp fills it).
/// Absent, the noise model's isotropic endpoint σ stands in.
struct Segment {
  Eigen::Vector2d start;
  Eigen::Vector2d end;
  std::optional<Eigen::Matrix2d> covariance{};
  double length() const { return (end - start).norm(); }
};

/// Principal point (x0, y0) and principal distance c > 0, in pixels.
struct InteriorOrientation {
  Eigen::Vector2d principal_point;
  double principal_distance;
};

namespace detail {

inline void check_interior_orientation(const InteriorOrientation& io, const char* where) {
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
inline Eigen::Vector3d forward(const Eigen::Vector3d& d) {
  const bool flip = d.z() < 0 || (d.z() == 0 && (d.x() < 0 || (d.x() == 0 && d.y() < 0)));
  return flip ? Eigen::Vector3d(-d) : d;
}

/// The unnormalised ray (x − x0, y − y0, c) of a pixel.
inline Eigen::Vector3d ray(const Eigen::Vector2d& pixel, const InteriorOrientation& io) {
  return Eigen::Vector3d(pixel.x() - io.principal_point.x(), pixel.y() - io.principal_point.y(),
                         io.principal_distance);
}

}  // namespace detail

/// Unit direction of a pixel's ray in the camera frame, N(x − x0, y − y0, c).
inline Eigen::Vector3d direction(const Eigen::Vector2d& pixel, const InteriorOrientation& io) {
  const char* where = "legoland::direction";
  rotkit::detail::require_finite(pixel, where, "pixel");
  detail::check_interior_orientation(io, where);
  return detail::ray(pixel, io).normalized();
}

/// Unit normal of a segment's interpretation plane (the plane through the
/// projection centre and the segment), N(p_s × p_e), eq. 20. Its sign follows
/// the segment's orientation. Throws for a zero-length or non-finite segment.
inline Eigen::Vector3d normal(const Segment& segment, const InteriorOrientation& io) {
  const char* where = "legoland::normal";
  rotkit::detail::require_finite(segment.start, where, "segment start");
  rotkit::detail::require_finite(segment.end, where, "segment end");
  detail::check_interior_orientation(io, where);
  const Eigen::Vector3d m = detail::ray(segment.start, io).cross(detail::ray(segment.end, io));
  const double n = m.norm();
  if (!(n > 0)) rotkit::detail::fail(where, "the segment has zero length (its start equals its end)");
  return m / n;
}

/// The camera direction of a homogeneous vanishing point v = (x, y, w):
/// N(x − w x0, y − w y0, w c), with the sign that makes z ≥ 0 (in front of
/// the camera; for a point at infinity, x > 0, or y > 0). v and −3v give the
/// same direction. Throws for v = 0.
inline Eigen::Vector3d direction_from_vanishing_point(const Eigen::Vector3d& v, const InteriorOrientation& io) {
  const char* where = "legoland::direction_from_vanishing_point";
  rotkit::detail::require_finite(v, where, "vanishing point");
  detail::check_interior_orientation(io, where);
  const Eigen::Vector3d d(v.x() - v.z() * io.principal_point.x(), v.y() - v.z() * io.principal_point.y(),
                          v.z() * io.principal_distance);
  const double n = d.norm();
  if (!(n > 0)) rotkit::detail::fail(where, "the vanishing point is the zero vector");
  return detail::forward(d) / n;
}

/// The homogeneous vanishing point of a camera direction d: K d / |d| with
/// K = [c 0 x0; 0 c y0; 0 0 1], for the sign of d that direction_from_vanishing_point
/// uses (so w ≥ 0; w = 0 for a direction parallel to the image plane, a point
/// at infinity).
/// Divide by w for the pixel when w ≠ 0. Throws for d = 0.
inline Eigen::Vector3d vanishing_point_from_direction(const Eigen::Vector3d& d, const InteriorOrientation& io) {
  const char* where = "legoland::vanishing_point_from_direction";
  rotkit::detail::require_finite(d, where, "direction");
  detail::check_interior_orientation(io, where);
  const double n = d.norm();
  if (!(n > 0)) rotkit::detail::fail(where, "the direction is the zero vector");
  const Eigen::Vector3d u = detail::forward(d) / n;
  return Eigen::Vector3d(io.principal_distance * u.x() + io.principal_point.x() * u.z(),
                         io.principal_distance * u.y() + io.principal_point.y() * u.z(), u.z());
}

}  // namespace legoland
}  // namespace rotkit
