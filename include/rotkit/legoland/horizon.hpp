#pragma once
// rotkit::legoland — the horizon of an estimate: the vanishing line of the
// planes perpendicular to the scene's vertical, the direction of the frame
// closest to the image's vertical (camera y). For a direction d it is the
// image line l ∝ K^(−T) d with K = [c 0 x0; 0 c y0; 0 0 1], i.e.
//   l = (d_x, d_y, c d_z − x0 d_x − y0 d_y),  l · (x, y, 1) = 0,
// and its uncertainty, from the rotation's covariance and c's standard
// deviation, as the standard deviation of its height at the image's left
// and right edges (the band a user sees).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/tolerances.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/rotation.hpp"

namespace rotkit {
namespace legoland {

/// The horizon of an estimate in an image.
template <typename S = double>
struct BasicHorizon {
  /// [a, b, c] with a x + b y + c = 0, scaled so that a² + b² = 1 and b ≥ 0.
  Vector3<S> line = Vector3<S>::Constant(std::numeric_limits<S>::quiet_NaN());
  int vertical = -1;  ///< the rotation's column taken as vertical (0–2)
  /// 1σ of the horizon's y at x = 0 and x = width − 1 (pixels); NaN where the
  /// horizon is (nearly) vertical in the image.
  std::array<S, 2> sigma{{std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::quiet_NaN()}};
};
using Horizon = BasicHorizon<double>;

/// The rotation's column most like the image's vertical: the largest |y|.
template <typename S = double>
int vertical_column(const Matrix3<S>& r) {
  Eigen::Index up;
  r.row(1).cwiseAbs().maxCoeff(&up);
  return int(up);
}

/// The vanishing line of the planes perpendicular to direction d (camera
/// frame), normalised as Horizon::line.
template <typename S = double>
Vector3<S> vanishing_line(const detail::NonDeduced<Vector3<S>>& d, const BasicInteriorOrientation<S>& io) {
  const S c = io.principal_distance, x0 = io.principal_point.x(), y0 = io.principal_point.y();
  Vector3<S> l(d.x(), d.y(), c * d.z() - x0 * d.x() - y0 * d.y());
  const S n = l.template head<2>().norm();
  if (n > 0) l /= n;
  if (l.y() < 0) l = -l;
  return l;
}

/// The height y of a line at column x (NaN for a vertical line).
template <typename S = double>
S line_height(const Vector3<S>& l, detail::NonDeduced<S> x) {
  return std::abs(l.y()) > Tolerances<S>::vertical_line() ? -(l.x() * x + l.z()) / l.y()
                                                                  : std::numeric_limits<S>::quiet_NaN();
}

/// The horizon of a frame `rotation` (columns: the scene directions in the
/// camera frame) in an image of `width` columns, with its band from the
/// covariance of the rotation's left error and `principal_distance_sigma`
/// (0: c known).
template <typename S = double>
BasicHorizon<S> horizon(const Rotation<S>& rotation, const detail::NonDeduced<Matrix3<S>>& covariance,
                        const BasicInteriorOrientation<S>& io, detail::NonDeduced<S> width,
                        detail::NonDeduced<S> principal_distance_sigma = 0) {
  BasicHorizon<S> h;
  const Matrix3<S> r = rotation.as_matrix();
  h.vertical = vertical_column(r);
  const Vector3<S> d = r.col(h.vertical);
  h.line = vanishing_line(d, io);
  // First-order propagation by central differences: the left error δ turns
  // d into exp([δ]×) d; c moves K.
  const std::array<S, 2> xs{{0.0, width - 1}};
  const S step = Tolerances<S>::central_difference_step(), c_step = step * io.principal_distance;
  for (std::size_t i = 0; i < 2; ++i) {
    Vector3<S> j_delta;
    for (int k = 0; k < 3; ++k) {
      const Vector3<S> axis = Vector3<S>::Unit(k);
      const Vector3<S> plus = Eigen::AngleAxis<S>(step, axis) * d, minus = Eigen::AngleAxis<S>(-step, axis) * d;
      j_delta(k) = (line_height(vanishing_line(plus, io), xs[i]) - line_height(vanishing_line(minus, io), xs[i])) /
                   (2 * step);
    }
    BasicInteriorOrientation<S> more = io, less = io;
    more.principal_distance += c_step;
    less.principal_distance -= c_step;
    const S j_c =
        (line_height(vanishing_line(d, more), xs[i]) - line_height(vanishing_line(d, less), xs[i])) / (2 * c_step);
    const S variance = j_delta.dot(covariance * j_delta) + j_c * j_c * principal_distance_sigma *
                                                                      principal_distance_sigma;
    h.sigma[i] = std::sqrt(std::max(S(0), variance));
  }
  return h;
}

/// The horizon of an estimate with a rotation (ok or ambiguous: its best frame), with its band from the estimate's
/// covariance and `principal_distance_sigma`. An estimate without a
/// rotation has no horizon (NaN).
template <typename S = double>
BasicHorizon<S> horizon(const BasicManhattanEstimate<S>& e, const BasicInteriorOrientation<S>& io,
                        detail::NonDeduced<S> width, detail::NonDeduced<S> principal_distance_sigma = 0) {
  if (!e.has_rotation()) return {};
  return horizon(e.rotation, e.covariance, io, width, principal_distance_sigma);
}

}  // namespace legoland
}  // namespace rotkit

// The precompiled mode (src/legoland/*.cpp): with
// ROTKIT_LEGOLAND_PRECOMPILED these double versions are declared extern here
// and compiled once in rotkit::legoland_precompiled.
#define ROTKIT_LEGOLAND_HORIZON_INSTANTIATIONS(EXTERN) \
  namespace rotkit { \
  namespace legoland { \
  EXTERN template Horizon horizon<double>(const ManhattanEstimate&, const InteriorOrientation&, double, double); \
  EXTERN template Horizon horizon<double>(const Rotation<double>&, const Matrix3<double>&, const InteriorOrientation&, double, double); \
  } \
  }
#ifdef ROTKIT_LEGOLAND_PRECOMPILED
ROTKIT_LEGOLAND_HORIZON_INSTANTIATIONS(extern)
#endif
