#pragma once
// rotkit::legoland — upright pictures: the homography of a virtual turn of
// the camera about its centre that makes the scene's vertical the
// picture's vertical and the horizon level (UprightMode::vertical: the
// keystone correction of a photo editor, c kept), or that only levels the
// horizon (UprightMode::level: a roll about the optical axis).
//
// A turn Q of the camera maps an undistorted pixel x to K Q K⁻¹ x (the
// pixel's ray r becomes Q r in the turned camera; K = [c 0 x0; 0 c y0; 0 0 1]).
// With d the scene's downward vertical in the camera frame (the frame's
// column nearest the image's y axis, signed so that d_y > 0):
// - vertical: Q is the smallest turn with Q d = (0, 1, 0) (about d × y):
//   vertical lines become vertical, the horizon the row y0;
// - level: Q is the roll about z with (Q d)_x = 0: the horizon becomes
//   level, verticals converge to a point straight below (or above) x0.
// The output either keeps the whole input (the box of its warped corners,
// at most kUprightMaxGrowth times the input's size on each side) or is
// cropped to the largest rectangle of the input's aspect, centred on the
// image of the input's centre, that holds only warped input pixels.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>

#include "rotkit/detail/checks.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/horizon.hpp"
#include "rotkit/rotation.hpp"

namespace rotkit {
namespace legoland {

enum class UprightMode { vertical, level };
/// What the upright picture keeps of the input: all of it, or the largest
/// centred rectangle with no pixel from outside it.
enum class UprightCrop { whole, valid };

inline const char* to_string(UprightMode m) { return m == UprightMode::vertical ? "vertical" : "level"; }
inline const char* to_string(UprightCrop c) { return c == UprightCrop::whole ? "whole" : "valid"; }

/// "vertical" or "level"; throws invalid_input for anything else.
inline UprightMode upright_mode_from_string(const std::string& name) {
  if (name == "vertical") return UprightMode::vertical;
  if (name == "level") return UprightMode::level;
  rotkit::detail::fail("legoland::upright_mode_from_string", "unknown upright mode '" + name + "' (vertical or level)");
}

/// "whole" or "valid"; throws invalid_input for anything else.
inline UprightCrop upright_crop_from_string(const std::string& name) {
  if (name == "whole") return UprightCrop::whole;
  if (name == "valid") return UprightCrop::valid;
  rotkit::detail::fail("legoland::upright_crop_from_string", "unknown upright crop '" + name + "' (whole or valid)");
}

/// The whole upright picture is at most this many times the input's width
/// and height (a camera tilted far down stretches the far corners without
/// bound).
constexpr double kUprightMaxGrowth = 3.0;

/// An upright picture's geometry: the homography from the input's
/// undistorted pixels to the output's, the output's size, and the turn Q
/// of the camera (a ray r of the input is Q r of the output's camera).
template <typename S = double>
struct BasicUpright {
  UprightMode mode = UprightMode::vertical;
  UprightCrop crop = UprightCrop::whole;
  Matrix3<S> homography = Matrix3<S>::Identity();
  ImageSize size{0, 0};
  Matrix3<S> turn = Matrix3<S>::Identity();
};
using Upright = BasicUpright<double>;

namespace detail {

/// The turn Q of the header comment for the frame `r`.
template <typename S>
Matrix3<S> upright_turn(const Matrix3<S>& r, UprightMode mode) {
  Vector3<S> d = r.col(vertical_column(r));
  if (d.y() < 0) d = -d;
  if (mode == UprightMode::vertical) {
    return Eigen::Quaternion<S>::FromTwoVectors(d, Vector3<S>::UnitY()).toRotationMatrix();
  }
  const S phi = std::atan2(d.x(), d.y());
  return Eigen::AngleAxis<S>(phi, Vector3<S>::UnitZ()).toRotationMatrix();
}

/// Whether p lies inside the convex quadrilateral q (either orientation).
template <typename S>
bool inside_convex(const std::array<Vector2<S>, 4>& q, const Vector2<S>& p) {
  int positive = 0, negative = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    const Vector2<S> e = q[(i + 1) % 4] - q[i], f = p - q[i];
    const S cross = e.x() * f.y() - e.y() * f.x();
    positive += cross > 0;
    negative += cross < 0;
  }
  return positive == 0 || negative == 0;
}

/// The box [lo, hi] of the upright picture in the warped plane: the
/// largest centred rectangle of the input's aspect inside the warped
/// corners (valid, by bisection of its scale), or the box of the corners
/// (whole; a corner behind the camera makes it unbounded); either within
/// kUprightMaxGrowth times the input's size of the centre.
template <typename S>
std::pair<Vector2<S>, Vector2<S>> upright_box(const std::array<Vector2<S>, 4>& warped, bool in_front,
                                              const Vector2<S>& centre, S w, S h, UprightCrop crop) {
  const S growth = S(kUprightMaxGrowth);
  const Vector2<S> limit(growth * w / 2, growth * h / 2);
  if (crop == UprightCrop::valid && in_front) {
    S a = 0, b = 4 * growth;
    for (int it = 0; it < 50; ++it) {
      const S s = (a + b) / 2;
      const Vector2<S> half(s * w / 2, s * h / 2);
      bool fits = true;
      for (const Vector2<S>& sign : {Vector2<S>(-1, -1), Vector2<S>(1, -1), Vector2<S>(1, 1), Vector2<S>(-1, 1)}) {
        fits = fits && inside_convex(warped, Vector2<S>(centre + sign.cwiseProduct(half)));
      }
      (fits ? a : b) = s;
    }
    const Vector2<S> half(a * w / 2, a * h / 2);
    return {centre - half, centre + half};
  }
  if (!in_front) return {centre - limit, centre + limit};
  Vector2<S> lo = centre, hi = centre;
  for (const Vector2<S>& p : warped) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return {lo.cwiseMax(Vector2<S>(centre - limit)), hi.cwiseMin(Vector2<S>(centre + limit))};
}

}  // namespace detail

/// The upright picture of a camera with frame `rotation` (columns: the
/// scene directions in the camera frame, as a ManhattanEstimate's) and
/// interior orientation `io`, for an input of `size` (see the header
/// comment). Throws invalid_input for a bad interior orientation or size.
template <typename S = double>
BasicUpright<S> upright_homography(const Rotation<S>& rotation, const BasicInteriorOrientation<S>& io,
                                   const ImageSize& size, UprightMode mode, UprightCrop crop = UprightCrop::whole) {
  const char* where = "legoland::upright_homography";
  detail::check_interior_orientation(io, where);
  if (size.width < 1 || size.height < 1) rotkit::detail::fail(where, "the image size is not positive");
  BasicUpright<S> out;
  out.mode = mode;
  out.crop = crop;
  out.turn = detail::upright_turn(rotation.as_matrix(), mode);
  Matrix3<S> k = Matrix3<S>::Identity();
  k(0, 0) = k(1, 1) = io.principal_distance;
  k(0, 2) = io.principal_point.x();
  k(1, 2) = io.principal_point.y();
  const Matrix3<S> h0 = k * out.turn * k.inverse();
  const S w = S(size.width - 1), h = S(size.height - 1);
  const std::array<Vector2<S>, 4> corners{{{0, 0}, {w, 0}, {w, h}, {0, h}}};
  std::array<Vector2<S>, 4> warped;
  bool in_front = true;
  for (std::size_t i = 0; i < 4; ++i) {
    const Vector3<S> x = h0 * corners[i].homogeneous();
    in_front = in_front && x.z() > 0;
    warped[i] = x.hnormalized();
  }
  // the output's box in the warped plane
  const Vector2<S> centre = (h0 * Vector2<S>(w / 2, h / 2).homogeneous()).hnormalized();
  const auto [lo, hi] = detail::upright_box(warped, in_front, centre, w, h, crop);
  // whole: the pixels that cover the box; valid: those inside it (within
  // 1e-6 px, the rounding of the homography's product)
  const bool inward = crop == UprightCrop::valid && in_front;
  const S slack = inward ? S(-1e-6) : S(1e-6);
  const Vector2<S> first = inward ? Vector2<S>((lo.array() + slack).ceil()) : Vector2<S>((lo.array() + slack).floor());
  const Vector2<S> last = inward ? Vector2<S>((hi.array() - slack).floor()) : Vector2<S>((hi.array() - slack).ceil());
  Matrix3<S> shift = Matrix3<S>::Identity();
  shift(0, 2) = -first.x();
  shift(1, 2) = -first.y();
  out.homography = shift * h0;
  out.size = ImageSize{std::max(1, int(last.x() - first.x()) + 1), std::max(1, int(last.y() - first.y()) + 1)};
  return out;
}

}  // namespace legoland
}  // namespace rotkit
