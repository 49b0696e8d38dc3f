#pragma once
// rotkit — means of rotations (Förstner 1999, sec. 3.2): chordal, quaternion,
// geodesic, and the L1 median, each with the dispersion of the data about it
// (docs/paper.md, erratum 3 for its redundancy).
//
// Covariances and weights follow the conventions written at the top of
// estimators.hpp.

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <vector>

#include "rotkit/detail/checks.hpp"
#include "rotkit/detail/estimation.hpp"
#include "rotkit/detail/symmetric_eigen.hpp"
#include "rotkit/orthonormalize.hpp"
#include "rotkit/rotation.hpp"
#include "rotkit/tolerances.hpp"

namespace rotkit {

/// A mean rotation and the dispersion of the data about it.
/// sigma_angle: estimated standard deviation (rad) of the total rotation
/// angle of one unit-weight rotation about the mean, √(E θ²) (per axis it is
/// sigma_angle/√3), with redundancy I − 1 (docs/paper.md, erratum 3). NaN when it
/// cannot be estimated (fewer than two rotations with positive weight).
template <typename S>
struct RotationMean {
  Rotation<S> mean;
  S sigma_angle;
  /// Σw, the total weight of the rotations averaged (their number when
  /// unweighted).
  S total_weight = S(1);

  /// Covariance of the mean's left error vector δ, isotropic:
  /// (sigma_angle² / 3) / Σw · I. Sound for small dispersions.
  Matrix3<S> covariance() const {
    return Matrix3<S>::Identity() * (sigma_angle * sigma_angle / (S(3) * total_weight));
  }
};

namespace detail {

/// The weights of a mean's input, checked (all ones when none are given),
/// after checking that there are rotations at all.
template <typename S>
VectorX<S> checked_mean_input(const std::vector<Rotation<S>>& r, const VectorX<S>& weights, const char* where) {
  if (r.empty()) fail(where, "no rotations given");
  return checked_weights(weights, static_cast<Eigen::Index>(r.size()), where);
}

/// 2 atan2(|v|, |w|) of q_a⁻¹ q_b: the angle between two rotations.
template <typename S>
S angle_between(const Quaternion<S>& a, const Quaternion<S>& b) {
  using std::abs;
  using std::atan2;
  const Quaternion<S> d = a.conjugate() * b;
  return S(2) * atan2(d.vec().norm(), abs(d.w()));
}

/// √(Σ w θ_i² / (I − 1)) over the rotations with positive weight.
template <typename S>
S sigma_from_angles(const std::vector<Rotation<S>>& rotations, const VectorX<S>& w, const Rotation<S>& mean) {
  using std::sqrt;
  const Eigen::Index used = count_positive(w);
  if (used < 2) return std::numeric_limits<S>::quiet_NaN();
  S sum = S(0);
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    const S theta = angle_between(mean.quaternion(), rotations[i].quaternion());
    sum += w(static_cast<Eigen::Index>(i)) * theta * theta;
  }
  return sqrt(sum / S(used - 1));
}

}  // namespace detail

/// Chordal L2 mean: argmin Σ w_i ‖R − R_i‖²_F = N(Σ w_i R_i) (3.2.1), computed
/// as the eigenvector of the largest eigenvalue λ of M = Σ w_i q_i q_iᵀ, which
/// minimises the same cost Σ w_i sin²(θ_i/2) (docs/paper.md, erratum 3) and is blind
/// to the sign of each q_i. The cost comes for free:
/// Σ w_i ‖R_i − R̄‖² = 8(Σw − λ), and sigma_angle² = 4(Σw − λ)/(I − 1),
/// the chord 2 sin(θ/2) standing for θ. Throws for no rotations, bad weights,
/// or data without a unique mean (λ not simple).
template <typename S>
RotationMean<S> mean_chordal(const std::vector<Rotation<S>>& rotations, const VectorX<S>& weights = VectorX<S>()) {
  using std::max;
  using std::sqrt;
  const char* where = "mean_chordal";
  const VectorX<S> w = detail::checked_mean_input(rotations, weights, where);
  Eigen::Matrix<S, 4, 4> m = Eigen::Matrix<S, 4, 4>::Zero();
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    const Quaternion<S>& q = rotations[i].quaternion();
    const Vector4<S> v(q.w(), q.x(), q.y(), q.z());
    m.noalias() += w(static_cast<Eigen::Index>(i)) * v * v.transpose();
  }
  const detail::SymmetricEigen<S, 4> eig = detail::symmetric_eigen<S, 4>(m);
  const Vector4<S> lambda = eig.values;  // ascending
  const S total = w.sum();
  if (!(lambda(3) - lambda(2) > Tolerances<S>::degenerate_relative() * total)) {
    detail::fail(where, "the rotations have no unique mean (they are spread too evenly)");
  }
  const Vector4<S> q = eig.vectors.col(3);
  const Eigen::Index used = detail::count_positive(w);
  const S sigma = used < 2 ? std::numeric_limits<S>::quiet_NaN()
                           : sqrt(max(S(0), S(4) * (total - lambda(3))) / S(used - 1));
  return {Rotation<S>::from_wxyz(q), sigma, total};
}

/// Quaternion mean of 3.2.2: the normalised sum of the sign-aligned
/// quaternions, N(Σ w_i q_i). Signs are aligned to the first rotation, then
/// once more to the mean found. sigma_angle² = 8 Σw (1 − |q̄|)/(I − 1) with
/// q̄ = Σ w_i q_i / Σw — the paper's estimate with the unbiased redundancy
/// I − 1 of docs/paper.md, erratum 3 (the paper's I − 3 overestimates σ² by
/// (I−1)/(I−3)); valid for small dispersions. A close approximation of the
/// chordal mean.
template <typename S>
RotationMean<S> mean_quaternion(const std::vector<Rotation<S>>& rotations, const VectorX<S>& weights = VectorX<S>()) {
  using std::max;
  using std::sqrt;
  const char* where = "mean_quaternion";
  const VectorX<S> w = detail::checked_mean_input(rotations, weights, where);
  auto aligned_sum = [&](const Vector4<S>& reference) {
    Vector4<S> sum = Vector4<S>::Zero();
    for (std::size_t i = 0; i < rotations.size(); ++i) {
      const Quaternion<S>& q = rotations[i].quaternion();
      const Vector4<S> v(q.w(), q.x(), q.y(), q.z());
      sum += (v.dot(reference) < S(0) ? -w(static_cast<Eigen::Index>(i)) : w(static_cast<Eigen::Index>(i))) * v;
    }
    return sum;
  };
  const Quaternion<S>& q0 = rotations.front().quaternion();
  Vector4<S> sum = aligned_sum(Vector4<S>(q0.w(), q0.x(), q0.y(), q0.z()));
  if (!(sum.norm() > S(0))) detail::fail(where, "the aligned quaternions sum to zero: no mean");
  sum = aligned_sum(sum);
  const S total = w.sum();
  const S mean_norm = sum.norm() / total;  // |q̄|
  if (!(mean_norm > S(0))) detail::fail(where, "the aligned quaternions sum to zero: no mean");
  const Eigen::Index used = detail::count_positive(w);
  const S sigma = used < 2 ? std::numeric_limits<S>::quiet_NaN()
                           : sqrt(max(S(0), S(8) * total * (S(1) - mean_norm)) / S(used - 1));
  return {Rotation<S>::from_wxyz(sum), sigma, total};
}

/// Geodesic (Karcher) L2 mean: argmin Σ w_i θ_i², θ_i the angle between R and
/// R_i. Gradient steps R ← R exp(Σ w_i log(R⁻¹ R_i) / Σw) from the chordal
/// mean, halved whenever the cost would grow beyond its rounding, until the
/// step is below 4ε or after `max_iterations`. sigma_angle² = Σ w_i θ_i² / (I − 1).
template <typename S>
RotationMean<S> mean_geodesic(const std::vector<Rotation<S>>& rotations, const VectorX<S>& weights = VectorX<S>(),
                              int max_iterations = 100) {
  const char* where = "mean_geodesic";
  const VectorX<S> w = detail::checked_mean_input(rotations, weights, where);
  const S total = w.sum();
  auto cost_and_step = [&](const Rotation<S>& r, Vector3<S>& step) {
    S cost = S(0);
    step.setZero();
    const Rotation<S> inv = r.inverse();
    for (std::size_t i = 0; i < rotations.size(); ++i) {
      const Vector3<S> v = (inv * rotations[i]).as_rotation_vector();
      const S wi = w(static_cast<Eigen::Index>(i));
      cost += wi * v.squaredNorm();
      step += wi * v;
    }
    step /= total;
    return cost;
  };
  Rotation<S> r = mean_chordal(rotations, w).mean;
  Vector3<S> step;
  S cost = cost_and_step(r, step);
  for (int it = 0; it < max_iterations && step.norm() > Tolerances<S>::converged_step(); ++it) {
    // A rise of the cost beyond its own rounding means the data reach
    // beyond the ball where the full step descends: halve the step. (Near
    // the optimum the decrease, ~|step|², is below that rounding.)
    const S slack = Tolerances<S>::cost_rounding() * cost;
    S scale = S(1);
    Vector3<S> next_step;
    Rotation<S> next = r * Rotation<S>::from_rotation_vector(step);
    S next_cost = cost_and_step(next, next_step);
    while (next_cost > cost + slack && scale > Tolerances<S>::min_step_fraction()) {
      scale *= S(0.5);
      next = r * Rotation<S>::from_rotation_vector(scale * step);
      next_cost = cost_and_step(next, next_step);
    }
    if (next_cost > cost + slack) break;
    r = next;
    cost = next_cost;
    step = next_step;
  }
  return {r, detail::sigma_from_angles(rotations, w, r), total};
}

/// Geodesic L1 median: argmin Σ w_i θ_i, robust to outliers (breakdown near
/// 50 %). Weiszfeld iterations on SO(3) (Hartley, Aftab & Trumpf 2011) from
/// the chordal mean: R ← R exp(Σ (w_i/θ_i) v_i / Σ (w_i/θ_i)), v_i =
/// log(R⁻¹ R_i), until the step is below Tolerances::weiszfeld_step(); rotations within
/// Tolerances::coincident_angle() of R are skipped (their direction is undefined). sigma_angle is robust: 1.1260 × the weighted median of
/// √w_i θ_i, which is consistent for isotropic Gaussian errors (the median of
/// a χ₃ variable is 1.5382, and √3/1.5382 = 1.1260).
template <typename S>
RotationMean<S> median_l1(const std::vector<Rotation<S>>& rotations, const VectorX<S>& weights = VectorX<S>(),
                          int max_iterations = 200) {
  using std::sqrt;
  const char* where = "median_l1";
  const VectorX<S> w = detail::checked_mean_input(rotations, weights, where);
  const S close = Tolerances<S>::coincident_angle();
  Rotation<S> r = mean_chordal(rotations, w).mean;
  for (int it = 0; it < max_iterations; ++it) {
    const Rotation<S> inv = r.inverse();
    Vector3<S> num = Vector3<S>::Zero();
    S den = S(0);
    for (std::size_t i = 0; i < rotations.size(); ++i) {
      const Vector3<S> v = (inv * rotations[i]).as_rotation_vector();
      const S theta = v.norm();
      if (theta <= close) continue;
      const S k = w(static_cast<Eigen::Index>(i)) / theta;
      num += k * v;
      den += k;
    }
    if (!(den > S(0))) break;
    const Vector3<S> step = num / den;
    r = r * Rotation<S>::from_rotation_vector(step);
    if (step.norm() <= Tolerances<S>::weiszfeld_step()) break;
  }
  // robust dispersion
  std::vector<std::pair<S, S>> scaled;  // (√w θ, w)
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    const S wi = w(static_cast<Eigen::Index>(i));
    if (wi > S(0)) scaled.emplace_back(sqrt(wi) * detail::angle_between(r.quaternion(), rotations[i].quaternion()), wi);
  }
  S sigma = std::numeric_limits<S>::quiet_NaN();
  if (scaled.size() >= 2) {
    std::sort(scaled.begin(), scaled.end());
    S half = S(0), total = S(0);
    for (const auto& p : scaled) total += p.second;
    for (const auto& p : scaled) {
      half += p.second;
      if (half >= total / S(2)) {
        sigma = S(1.1260) * p.first;
        break;
      }
    }
  }
  return {r, sigma, w.sum()};
}

}  // namespace rotkit
