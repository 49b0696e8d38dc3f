#pragma once
// rotkit — absolute orientation of point sets (Förstner 1999, sec. 3.3: the
// translation from the centroids, the scale, the rotation; Umeyama 1991),
// with the 7×7 covariance of rotation, translation and scale.
//
// Covariances and weights follow the conventions written at the top of
// estimators.hpp.

#include <Eigen/Core>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "rotkit/detail/checks.hpp"
#include "rotkit/detail/cholesky.hpp"
#include "rotkit/detail/estimation.hpp"
#include "rotkit/detail/symmetric_eigen.hpp"
#include "rotkit/representations.hpp"
#include "rotkit/rotation.hpp"
#include "rotkit/tolerances.hpp"

namespace rotkit {

/// The transform align_points fits: a similarity (rotation, translation and
/// scale, 7 parameters) or a rigid motion (scale 1, 6).
enum class PointTransform { similarity, rigid };

/// Result of align_points: y_i ≈ scale · R x_i + translation. covariance is
/// 7×7 of the errors (δ, t̂ − t, ŝ − s), δ the left rotation error of the
/// estimate (R̂ = exp([δ]×) R_true); when the scale was not estimated it is 1
/// and its row and column are zero.
template <typename S>
struct PointAlignment {
  Rotation<S> rotation;
  Vector3<S> translation;
  S scale;
  Eigen::Matrix<S, 7, 7> covariance;
  S rms;
};

namespace detail {

/// align_points on data of moderate size (the caller scales it).
template <typename S>
PointAlignment<S> align_points_scaled(const Matrix3X<S>& x, const Matrix3X<S>& y, const VectorX<S>& w,
                                      bool with_scale, const char* where) {
  using std::sqrt;
  const Eigen::Index used = detail::count_positive(w);
  if (used < 3) detail::fail(where, "need at least three points with positive weight");
  const S total = w.sum();
  const Vector3<S> xm = (x * w) / total, ym = (y * w) / total;
  Matrix3<S> h = Matrix3<S>::Zero();
  Matrix3<S> sxx = Matrix3<S>::Zero();
  S xx = S(0);
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    if (w(i) == S(0)) continue;
    const Vector3<S> xc = x.col(i) - xm, yc = y.col(i) - ym;
    h.noalias() += (w(i) * yc) * xc.transpose();
    sxx.noalias() += (w(i) * xc) * xc.transpose();
    xx += w(i) * xc.squaredNorm();
  }
  // Collinear points leave the rotation about their line undetermined.
  const S least_spread = detail::symmetric_eigen<S, 3>(xx * Matrix3<S>::Identity() - sxx).values(0);
  if (!(least_spread > Tolerances<S>::degenerate_relative() * xx) || !(xx > S(0))) {
    detail::fail(where, "the points are collinear (or coincide): the rotation is not determined");
  }
  const Eigen::JacobiSVD<Matrix3<S>> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vector3<S> d = detail::reflection_fix(svd);
  const Matrix3<S> rm = svd.matrixU() * d.asDiagonal() * svd.matrixV().transpose();
  const S scale = with_scale ? svd.singularValues().dot(d) / xx : S(1);
  if (with_scale && !(scale > S(0))) detail::fail(where, "the estimated scale is not positive");
  const Vector3<S> t = ym - scale * rm * xm;

  PointAlignment<S> result{detail::rotation_from_orthonormal<S>(rm), t, scale, Eigen::Matrix<S, 7, 7>::Zero(), S(0)};
  const int params = with_scale ? 7 : 6;
  Eigen::Matrix<S, 7, 7> normal = Eigen::Matrix<S, 7, 7>::Zero();
  S ssr = S(0);
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    if (w(i) == S(0)) continue;
    const Vector3<S> rx = rm * x.col(i);
    ssr += w(i) * (y.col(i) - scale * rx - t).squaredNorm();
    Eigen::Matrix<S, 3, 7> j = Eigen::Matrix<S, 3, 7>::Zero();
    j.template leftCols<3>() = -scale * skew(rx);
    j.template middleCols<3>(3).setIdentity();
    if (with_scale) j.col(6) = rx;
    normal.noalias() += w(i) * j.transpose() * j;
  }
  result.rms = sqrt(ssr / total);
  // Three or more points leave a redundancy 3I − 7 ≥ 2 (3I − 6 ≥ 3 without scale).
  const S redundancy = S(3 * used - params);
  // Without a scale its row and column are zero; a 1 on the diagonal leaves
  // the inverse of the other six as it is, and is removed after.
  if (!with_scale) normal(6, 6) = S(1);
  Eigen::Matrix<S, 7, 7> inverse;
  if (!detail::cholesky_inverse<S, 7>(normal, inverse)) {
    detail::fail(where, "the points are collinear (or coincide): the rotation is not determined");
  }
  if (!with_scale) inverse(6, 6) = S(0);
  result.covariance = (ssr / redundancy) * inverse;
  return result;
}

}  // namespace detail

/// Similarity or rigid transform (`transform`) minimising Σ w_i |y_i − (s R x_i + t)|²
/// (Umeyama 1991, with the determinant fix): centroids give t, the SVD of
/// the centred cross-covariance gives R, and the scale is tr(D Σ)/Σ w |x̃|².
/// Covariance from the Jacobian [−s S(R x_i), I, R x_i] of the model, scaled
/// by the variance factor Σ w |r|² / (3 I − 7) (3 I − 6 without scale). Needs
/// three non-collinear points. Throws for mismatched sizes, non-finite
/// points, bad weights and collinear or coincident points.
template <typename S>
PointAlignment<S> align_points(const Matrix3X<S>& x, const Matrix3X<S>& y, const VectorX<S>& weights = VectorX<S>(),
                               PointTransform transform = PointTransform::similarity) {
  const char* where = "align_points";
  const bool with_scale = transform == PointTransform::similarity;
  if (x.cols() != y.cols()) {
    std::ostringstream out;
    out << "x has " << x.cols() << " points and y has " << y.cols();
    detail::fail(where, out.str());
  }
  detail::require_finite(x, where, "x");
  detail::require_finite(y, where, "y");
  const VectorX<S> w = detail::checked_weights(weights, x.cols(), where);
  // Solve for x/a and y/b, each of largest coordinate 1, so that no sum of
  // squares over- or underflows whatever the units: y = s R x + t becomes
  // y/b = (s a/b) R (x/a) + t/b. Without a scale both use max(a, b).
  S a = x.cwiseAbs().maxCoeff(), b = y.cwiseAbs().maxCoeff();
  if (x.cols() == 0 || !(a > S(0)) || !(b > S(0))) {
    detail::fail(where, "the points are collinear (or coincide): the rotation is not determined");
  }
  if (!with_scale) a = b = std::max(a, b);
  PointAlignment<S> r = detail::align_points_scaled<S>(x / a, y / b, w, with_scale, where);
  const S ratio = b / a;
  r.scale *= ratio;
  if (!std::isfinite(r.scale) || !(r.scale > S(0))) {
    detail::fail(where, "the scale between the two point sets is beyond the floating-point range");
  }
  r.translation *= b;
  r.rms *= b;
  Eigen::Matrix<S, 7, 1> units;
  units << S(1), S(1), S(1), b, b, b, ratio;
  r.covariance = units.asDiagonal() * r.covariance * units.asDiagonal();
  if (!r.translation.allFinite() || !std::isfinite(r.rms) || !r.covariance.allFinite()) {
    detail::fail(where, "the translation or its covariance is beyond the floating-point range");
  }
  return r;
}

}  // namespace rotkit
