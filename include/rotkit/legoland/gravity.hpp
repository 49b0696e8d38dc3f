#pragma once
// rotkit::legoland — a device's gravity vector as a prior of the scene's
// vertical: the accelerometer's direction g in the camera frame with its σ,
// fused with a rotation (and its covariance) whose column nearest g is the
// vertical. One update serves the single-image estimate (CameraPrior::gravity)
// and the tracker's filter (tracker.hpp), whose state adds a rate to the
// rotation.
//
// The measurement: the vertical column r_k of R = exp([δ]×) R̂ should be ±g.
// With T an orthonormal 3×2 basis of g's tangent plane, h(δ) = Tᵀ r_k(δ) is
// 0 for the truth up to g's error, whose covariance there is σ² I₂ (σ in
// radians: an isotropic error of the unit g). r_k(δ) ≈ r_k + δ × r_k, so
// ∂h/∂δ = −Tᵀ [r_k]×. The update is the iterated extended Kalman filter's
// (Bell and Cathey 1993), relinearised at each iterate: g and R̂ may differ
// by a few degrees, where one linear step leaves a visible remainder.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <string>

#include "rotkit/detail/checks.hpp"
#include "rotkit/errors.hpp"
#include "rotkit/constants.hpp"
#include "rotkit/rotation.hpp"

namespace rotkit {
namespace legoland {

/// The direction of gravity in the camera frame (either sign: up or down,
/// the accelerometer's reading or its opposite; any length but 0), and the
/// standard deviation of its direction (degrees, per tangent axis; a
/// phone's accelerometer at rest about 0.5–1°, more when the device
/// accelerates).
template <typename S = double>
struct BasicGravity {
  Vector3<S> direction = Vector3<S>::Zero();
  S sigma_deg = 1;

  /// Throws invalid_input for a zero or non-finite direction or a σ that
  /// is not positive and finite.
  void validate(const char* where) const {
    if (!direction.allFinite() || !(direction.norm() > 0)) {
      throw invalid_input(std::string(where) + ": the gravity direction must be a finite, non-zero vector");
    }
    rotkit::detail::require_option(sigma_deg > 0 && std::isfinite(double(sigma_deg)), where, "gravity sigma_deg",
                                   double(sigma_deg), "positive and finite");
  }
};
using Gravity = BasicGravity<double>;

/// The 99.9 % quantile of χ² with 2 degrees of freedom: a gravity vector
/// farther than this from the rotation's vertical (in the metric of both
/// covariances) contradicts it and is not fused.
constexpr double kGravityChi2Quantile999 = 13.816;

/// What the gravity prior did: the column of the rotation it was taken for
/// (0-based; the one nearest g), its χ² (2 dof) against the rotation's
/// vertical before the update, and whether it was fused (χ² at most
/// kGravityChi2Quantile999).
template <typename S = double>
struct BasicGravityFit {
  int column = -1;
  S chi2 = std::numeric_limits<S>::quiet_NaN();
  bool applied = false;
  /// The angle (degrees) between g and the vertical column before the update.
  S angle_deg = std::numeric_limits<S>::quiet_NaN();
};
using GravityFit = BasicGravityFit<double>;

namespace detail {

/// The iterated EKF update of an error state x of N ≥ 3 components, whose
/// first three are the left error δ of `rotation` (the others, e.g. a rate,
/// correlate with it through `covariance`), by the gravity prior. On
/// success (applied), `rotation` becomes exp([x₀..₂]×) rotation,
/// `covariance` the posterior's, and `correction` holds x for the caller's
/// other components. Nothing changes when the χ² test rejects g or the
/// covariance is not finite.
template <int N, typename S>
BasicGravityFit<S> update_with_gravity(Rotation<S>& rotation, Eigen::Matrix<S, N, N>& covariance,
                                       Eigen::Matrix<S, N, 1>& correction, const BasicGravity<S>& gravity) {
  static_assert(N >= 3, "the state's first three components are the rotation's left error");
  using Vec = Eigen::Matrix<S, N, 1>;
  using Gain = Eigen::Matrix<S, N, 2>;
  using Jacobian = Eigen::Matrix<S, 2, N>;
  BasicGravityFit<S> fit;
  correction.setZero();
  const Vector3<S> g = gravity.direction.normalized();
  const Matrix3<S> r = rotation.as_matrix();
  Eigen::Index k = 0;
  (r.transpose() * g).cwiseAbs().maxCoeff(&k);
  fit.column = int(k);
  const S sign = r.col(k).dot(g) < 0 ? S(-1) : S(1);
  const Vector3<S> up = sign * g;
  fit.angle_deg = std::atan2(r.col(k).cross(up).norm(), r.col(k).dot(up)) / S(kDegree);
  if (!covariance.allFinite()) return fit;
  Eigen::Matrix<S, 3, 2> t;
  t.col(0) = up.unitOrthogonal();
  t.col(1) = up.cross(Vector3<S>(t.col(0)));
  const S sigma = gravity.sigma_deg * S(kDegree);
  const Matrix2<S> noise = sigma * sigma * Matrix2<S>::Identity();
  auto column_at = [&](const Vec& x) {
    return Vector3<S>(Rotation<S>::from_rotation_vector(Vector3<S>(x.template head<3>())) * Vector3<S>(r.col(k)));
  };
  auto jacobian_at = [&](const Vector3<S>& column) {
    Jacobian h = Jacobian::Zero();
    Matrix3<S> cross;
    cross << 0, -column.z(), column.y(), column.z(), 0, -column.x(), -column.y(), column.x(), 0;
    h.template leftCols<3>() = -t.transpose() * cross;
    return h;
  };
  {
    const Jacobian h = jacobian_at(Vector3<S>(r.col(k)));
    const Vector2<S> innovation = -t.transpose() * Vector3<S>(r.col(k));
    const Matrix2<S> s = h * covariance * h.transpose() + noise;
    fit.chi2 = innovation.dot(s.ldlt().solve(innovation));
  }
  if (!(fit.chi2 <= S(kGravityChi2Quantile999))) return fit;
  Vec x = Vec::Zero();
  Gain gain = Gain::Zero();
  Jacobian h = Jacobian::Zero();
  for (int iteration = 0; iteration < 4; ++iteration) {
    const Vector3<S> column = column_at(x);
    h = jacobian_at(column);
    const Matrix2<S> s = h * covariance * h.transpose() + noise;
    gain = covariance * h.transpose() * s.inverse();
    const Vec next = gain * (-t.transpose() * column + h * x);
    const S step = (next - x).template head<3>().norm();
    x = next;
    if (step < S(1e-3) * sigma) break;
  }
  const Eigen::Matrix<S, N, N> identity = Eigen::Matrix<S, N, N>::Identity();
  const Eigen::Matrix<S, N, N> posterior = (identity - gain * h) * covariance;
  covariance = S(0.5) * (posterior + posterior.transpose());
  rotation = Rotation<S>::from_rotation_vector(Vector3<S>(x.template head<3>())) * rotation;
  correction = x;
  fit.applied = true;
  return fit;
}

}  // namespace detail

/// Fuses the gravity prior with a rotation whose covariance (of its left
/// error δ, R = exp([δ]×) R̂) is `covariance`: the column of the rotation
/// nearest g (either sign) is the vertical; when g agrees with it within
/// both uncertainties (χ² ≤ kGravityChi2Quantile999), the rotation and its
/// covariance become the posterior's. The other two columns follow the
/// vertical's correction through the covariance (the rotation about the
/// vertical is what the lines alone tell). Throws invalid_input for a bad
/// gravity vector.
template <typename S = double>
BasicGravityFit<S> fuse_gravity(Rotation<S>& rotation, Matrix3<S>& covariance, const BasicGravity<S>& gravity) {
  gravity.validate("legoland::fuse_gravity");
  Vector3<S> correction;
  return detail::update_with_gravity<3>(rotation, covariance, correction, gravity);
}

}  // namespace legoland
}  // namespace rotkit
