#pragma once
// rotkit — closed-form and iterative estimators of rotations (Förstner 1999,
// sec. 3), each with an uncertainty: orthonormalisation (3.1), means of
// rotations (3.2), rotation from homologous directions (3.3) by SVD,
// quaternions and Cayley vectors, the shortest-arc rotation, and absolute
// orientation of point sets.
//
// Covariances (the paper's outlook asks for them; rotkit gives them) describe
// the estimate's error, estimate minus truth. For a rotation that is the
// small vector δ on the left, R̂ = exp([δ]×) R_true, δ in the target frame
// (the frame of y in y = R x); its 3×3 covariance is also that of −δ, i.e.
// of R_true = exp([δ]×) R̂. Joint covariances (align_points) use the same
// δ beside translation and scale errors t̂ − t, ŝ − s. For the right-hand
// error ε (R̂ = R_true exp([ε]×)) use R̂ᵀ Σ R̂.
//
// Weights w_i ≥ 0 are relative precisions (inverse variances up to a common
// factor); that factor, the variance of unit weight, is estimated from the
// residuals, so covariances need no a-priori noise level. Empty weights mean
// all ones.

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "rotkit/detail/checks.hpp"
#include "rotkit/errors.hpp"
#include "rotkit/rotation.hpp"
#include "rotkit/tolerances.hpp"

namespace rotkit {

template <typename S>
using VectorX = Eigen::Matrix<S, Eigen::Dynamic, 1>;
template <typename S>
using Matrix3X = Eigen::Matrix<S, 3, Eigen::Dynamic>;

namespace detail {
/// The rotation of a matrix that is orthonormal up to the rounding of the
/// computation that produced it (an SVD): Shepperd's quaternion, normalised.
template <typename S>
Rotation<S> rotation_from_orthonormal(const Matrix3<S>& m) {
  return Rotation<S>::from_quaternion(quaternion_from_rotation_matrix(m));
}
}  // namespace detail

// ---------------------------------------------------------------------------
// 3.1 Orthonormalisation
// ---------------------------------------------------------------------------

/// The rotation closest to A in the Frobenius norm, eq. 15 with the
/// determinant fix of PAPER.md erratum 2 (Umeyama 1991):
/// R = U diag(1, 1, det(U Vᵀ)) Vᵀ for A = U Σ Vᵀ. A reflection or a noisy
/// matrix gives a proper rotation, never det −1. Throws for non-finite A and
/// for rank < 2 (then the closest rotation is not unique). When σ2 = σ3 and
/// det A < 0 the minimiser is not unique either; one of them is returned.
template <typename S>
Rotation<S> orthonormalize(const Matrix3<S>& a) {
  const char* where = "orthonormalize";
  detail::require_finite(a, where, "matrix");
  const Eigen::JacobiSVD<Matrix3<S>> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vector3<S> sv = svd.singularValues();
  if (!(sv(1) > Tolerances<S>::degenerate_relative() * sv(0))) {
    std::ostringstream out;
    out << "the matrix has rank < 2 (singular values " << sv.transpose()
        << "): its closest rotation is not unique";
    detail::fail(where, out.str());
  }
  Matrix3<S> u = svd.matrixU();
  const Matrix3<S>& v = svd.matrixV();
  if ((u * v.transpose()).determinant() < S(0)) u.col(2) = -u.col(2);
  return detail::rotation_from_orthonormal<S>(u * v.transpose());
}

// ---------------------------------------------------------------------------
// 3.2 Means of rotations
// ---------------------------------------------------------------------------

/// A mean rotation and the dispersion of the data about it.
/// sigma_angle: estimated standard deviation (rad) of the total rotation
/// angle of one unit-weight rotation about the mean, √(E θ²) (per axis it is
/// sigma_angle/√3), with redundancy I − 1 (PAPER.md erratum 3). NaN when it
/// cannot be estimated (fewer than two rotations with positive weight).
template <typename S>
struct RotationMean {
  Rotation<S> mean;
  S sigma_angle;

  /// Covariance of the mean's left error vector δ, isotropic:
  /// (sigma_angle² / 3) / Σw · I. Sound for small dispersions.
  Matrix3<S> covariance(S total_weight) const {
    return Matrix3<S>::Identity() * (sigma_angle * sigma_angle / (S(3) * total_weight));
  }
};

namespace detail {

template <typename S>
VectorX<S> checked_weights(const VectorX<S>& weights, Eigen::Index n, const char* where) {
  if (weights.size() == 0) return VectorX<S>::Ones(n);
  if (weights.size() != n) {
    std::ostringstream out;
    out << "got " << weights.size() << " weights for " << n << " observations";
    fail(where, out.str());
  }
  S total = S(0);
  for (Eigen::Index i = 0; i < n; ++i) {
    const S w = weights(i);
    if (!(w >= S(0)) || !std::isfinite(w)) {
      std::ostringstream out;
      out << "weight " << i << " is " << w << "; weights must be finite and non-negative";
      fail(where, out.str());
    }
    total += w;
  }
  if (!(total > S(0))) fail(where, "the weights sum to zero");
  if (!std::isfinite(total)) fail(where, "the weights' sum overflows; scale them down (only their ratios matter)");
  return weights;
}

template <typename S>
Eigen::Index count_positive(const VectorX<S>& w) {
  return (w.array() > S(0)).count();
}

template <typename S>
void require_rotations(const std::vector<Rotation<S>>& r, const char* where) {
  if (r.empty()) fail(where, "no rotations given");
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
/// minimises the same cost Σ w_i sin²(θ_i/2) (PAPER.md erratum 3) and is blind
/// to the sign of each q_i. The cost comes for free:
/// Σ w_i ‖R_i − R̄‖² = 8(Σw − λ), and sigma_angle² = 4(Σw − λ)/(I − 1),
/// the chord 2 sin(θ/2) standing for θ. Throws for no rotations, bad weights,
/// or data without a unique mean (λ not simple).
template <typename S>
RotationMean<S> mean_chordal(const std::vector<Rotation<S>>& rotations, const VectorX<S>& weights = VectorX<S>()) {
  using std::max;
  using std::sqrt;
  const char* where = "mean_chordal";
  detail::require_rotations(rotations, where);
  const VectorX<S> w = detail::checked_weights(weights, static_cast<Eigen::Index>(rotations.size()), where);
  Eigen::Matrix<S, 4, 4> m = Eigen::Matrix<S, 4, 4>::Zero();
  for (std::size_t i = 0; i < rotations.size(); ++i) {
    const Quaternion<S>& q = rotations[i].quaternion();
    const Vector4<S> v(q.w(), q.x(), q.y(), q.z());
    m.noalias() += w(static_cast<Eigen::Index>(i)) * v * v.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<S, 4, 4>> eig(m);
  const Vector4<S> lambda = eig.eigenvalues();  // ascending
  const S total = w.sum();
  if (!(lambda(3) - lambda(2) > Tolerances<S>::degenerate_relative() * total)) {
    detail::fail(where, "the rotations have no unique mean (they are spread too evenly)");
  }
  const Vector4<S> q = eig.eigenvectors().col(3);
  const Eigen::Index used = detail::count_positive(w);
  const S sigma = used < 2 ? std::numeric_limits<S>::quiet_NaN()
                           : sqrt(max(S(0), S(4) * (total - lambda(3))) / S(used - 1));
  return {Rotation<S>::from_wxyz(q), sigma};
}

/// Quaternion mean of 3.2.2: the normalised sum of the sign-aligned
/// quaternions, N(Σ w_i q_i). Signs are aligned to the first rotation, then
/// once more to the mean found. sigma_angle² = 8 Σw (1 − |q̄|)/(I − 1) with
/// q̄ = Σ w_i q_i / Σw — the paper's estimate with the unbiased redundancy
/// I − 1 of PAPER.md erratum 3 (the paper's I − 3 overestimates σ² by
/// (I−1)/(I−3)); valid for small dispersions. A close approximation of the
/// chordal mean.
template <typename S>
RotationMean<S> mean_quaternion(const std::vector<Rotation<S>>& rotations, const VectorX<S>& weights = VectorX<S>()) {
  using std::max;
  using std::sqrt;
  const char* where = "mean_quaternion";
  detail::require_rotations(rotations, where);
  const VectorX<S> w = detail::checked_weights(weights, static_cast<Eigen::Index>(rotations.size()), where);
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
  return {Rotation<S>::from_wxyz(sum), sigma};
}

/// Geodesic (Karcher) L2 mean: argmin Σ w_i θ_i², θ_i the angle between R and
/// R_i. Gradient steps R ← R exp(Σ w_i log(R⁻¹ R_i) / Σw) from the chordal
/// mean, halved whenever the cost would grow beyond its rounding, until the
/// step is below 4ε or after `max_iterations`. sigma_angle² = Σ w_i θ_i² / (I − 1).
template <typename S>
RotationMean<S> mean_geodesic(const std::vector<Rotation<S>>& rotations, const VectorX<S>& weights = VectorX<S>(),
                              int max_iterations = 100) {
  const char* where = "mean_geodesic";
  detail::require_rotations(rotations, where);
  const VectorX<S> w = detail::checked_weights(weights, static_cast<Eigen::Index>(rotations.size()), where);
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
  for (int it = 0; it < max_iterations && step.norm() > S(4) * Tolerances<S>::epsilon(); ++it) {
    // A rise of the cost beyond its own rounding means the data reach
    // beyond the ball where the full step descends: halve the step. (Near
    // the optimum the decrease, ~|step|², is below that rounding.)
    const S slack = S(64) * Tolerances<S>::epsilon() * cost;
    S scale = S(1);
    Vector3<S> next_step;
    Rotation<S> next = r * Rotation<S>::from_rotation_vector(step);
    S next_cost = cost_and_step(next, next_step);
    while (next_cost > cost + slack && scale > S(1e-4)) {
      scale *= S(0.5);
      next = r * Rotation<S>::from_rotation_vector(scale * step);
      next_cost = cost_and_step(next, next_step);
    }
    if (next_cost > cost + slack) break;
    r = next;
    cost = next_cost;
    step = next_step;
  }
  return {r, detail::sigma_from_angles(rotations, w, r)};
}

/// Geodesic L1 median: argmin Σ w_i θ_i, robust to outliers (breakdown near
/// 50 %). Weiszfeld iterations on SO(3) (Hartley, Aftab & Trumpf 2011) from
/// the chordal mean: R ← R exp(Σ (w_i/θ_i) v_i / Σ (w_i/θ_i)), v_i =
/// log(R⁻¹ R_i), until the step is below 1e-4 √ε rad; rotations within
/// 1e3·ε of R are skipped (their direction is undefined). sigma_angle is robust: 1.1260 × the weighted median of
/// √w_i θ_i, which is consistent for isotropic Gaussian errors (the median of
/// a χ₃ variable is 1.5382, and √3/1.5382 = 1.1260).
template <typename S>
RotationMean<S> median_l1(const std::vector<Rotation<S>>& rotations, const VectorX<S>& weights = VectorX<S>(),
                          int max_iterations = 200) {
  using std::sqrt;
  const char* where = "median_l1";
  detail::require_rotations(rotations, where);
  const VectorX<S> w = detail::checked_weights(weights, static_cast<Eigen::Index>(rotations.size()), where);
  const S close = S(1000) * Tolerances<S>::epsilon();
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
    // Weiszfeld converges linearly; 1e-4 √ε (1.5e-12 rad in double) is far
    // below the statistical precision of any median.
    if (step.norm() <= S(1e-4) * Tolerances<S>::series_threshold()) break;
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
  return {r, sigma};
}

// ---------------------------------------------------------------------------
// 3.3 Rotation from homologous directions
// ---------------------------------------------------------------------------

enum class AlignMethod {
  svd,         ///< 3.3.1, Kabsch/Arun with the determinant fix (erratum 2)
  quaternion,  ///< 3.3.2, Horn/Davenport: largest eigenvector of the 4×4 quadratic form
  cayley,      ///< 3.3.3, the paper's linear least squares in u (eq. 19), re-linearised
};

/// Options of align_directions.
struct AlignOptions {
  /// AlignMethod::cayley: re-linearisations after the paper's linear
  /// solution. Eq. 19 is biased (its design matrix holds the noisy
  /// directions, PAPER.md erratum 4); each re-linearisation about the current
  /// estimate shrinks the remaining rotation and with it the bias, converging
  /// to the least-squares optimum. 0 gives the paper's one-step solution.
  int cayley_iterations = 20;
};

/// Result of align_directions: the rotation, the 3×3 covariance of its left
/// error δ (R_true = exp([δ]×) R̂, δ in the frame of y), and the weighted rms
/// of the residuals |y_i − R̂ x_i| of the unit directions.
template <typename S>
struct Alignment {
  Rotation<S> rotation;
  Matrix3<S> covariance;
  S rms;
};

namespace detail {

/// Inverse of a symmetric positive semi-definite 3×3 normal matrix by
/// cofactors; throws `why` when it is singular to working precision, judged
/// by det N ≤ degenerate_relative · (tr N / 3)³ (a relative test on the
/// product of the eigenvalues: with two of them of size λ it flags the third
/// below ~ degenerate_relative · λ).
template <typename S>
Matrix3<S> inverse_of_normal_matrix(const Matrix3<S>& n, const char* where, const char* why) {
  // The test and the inverse on n / (tr n / 3): the cube of a tiny trace
  // would underflow, and the inverse of a tiny n overflow.
  const S third = n.trace() / S(3);
  if (!(third > S(0)) || !std::isfinite(third)) fail(where, why);
  const Matrix3<S> m = n / third;
  if (!(m.determinant() > Tolerances<S>::degenerate_relative())) fail(where, why);
  return m.inverse() / third;
}

/// Column i of m as a unit vector (as is when already unit to working
/// precision); throws for a zero or non-finite column.
template <typename S>
EIGEN_STRONG_INLINE Vector3<S> unit_column(const Matrix3X<S>& m, Eigen::Index i, const char* where, const char* name) {
  using std::abs;
  using std::sqrt;
  const Vector3<S> c = m.col(i);
  const S n2 = c.squaredNorm();
  if (abs(n2 - S(1)) <= S(4) * Tolerances<S>::epsilon()) return c;
  if (n2 > std::numeric_limits<S>::min() && n2 < std::numeric_limits<S>::max()) return c / sqrt(n2);
  if (!c.allFinite() || c.isZero(S(0))) {
    std::ostringstream out;
    out << name << " column " << i << " is " << format_values(c) << "; directions must be finite and non-zero";
    fail(where, out.str());
  }
  return normalized_by_largest(c);  // a finite direction of any magnitude, 1e-320 or 1e300
}

/// Calls f(x_i, y_i, w_i) for the pairs with w_i > 0, the directions unit.
template <typename S, typename F>
void for_each_pair(const Matrix3X<S>& x, const Matrix3X<S>& y, const VectorX<S>& w, const char* where, F&& f) {
  const bool unweighted = w.size() == 0;
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    const S wi = unweighted ? S(1) : w(i);
    if (wi == S(0)) continue;
    f(unit_column(x, i, where, "x"), unit_column(y, i, where, "y"), wi);
  }
}

/// Sums over the direction pairs that every method works from.
template <typename S>
struct DirectionSums {
  Matrix3<S> h = Matrix3<S>::Zero();    // Σ w y xᵀ
  Matrix3<S> sxx = Matrix3<S>::Zero();  // Σ w x xᵀ
  Matrix3<S> syy = Matrix3<S>::Zero();  // Σ w y yᵀ (only for the Cayley method)
  S total = S(0);                       // Σ w
  Eigen::Index used = 0;                // pairs with w > 0
};

template <typename S>
DirectionSums<S> direction_sums(const Matrix3X<S>& x, const Matrix3X<S>& y, const VectorX<S>& w, bool with_syy,
                                const char* where) {
  // Local accumulators: the compiler keeps them in registers (through a
  // reference it could not rule out aliasing with x and y, and every
  // update would round-trip through memory).
  Matrix3<S> h = Matrix3<S>::Zero(), sxx = Matrix3<S>::Zero(), syy = Matrix3<S>::Zero();
  S total = S(0);
  Eigen::Index used = 0;
  const bool unweighted = w.size() == 0;
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    const S wi = unweighted ? S(1) : w(i);
    if (wi == S(0)) continue;
    const Vector3<S> xi = unit_column(x, i, where, "x"), yi = unit_column(y, i, where, "y");
    const Vector3<S> wx = wi * xi;
    h.noalias() += yi * wx.transpose();
    sxx.noalias() += xi * wx.transpose();
    if (with_syy) syy.noalias() += yi * (wi * yi).transpose();
    total += wi;
    ++used;
  }
  DirectionSums<S> s;
  s.h = h;
  s.sxx = sxx;
  s.syy = syy;
  s.total = total;
  s.used = used;
  return s;
}

/// Kabsch: the rotation maximising tr(R Hᵀ) = Σ w yᵀ R x.
template <typename S>
Rotation<S> rotation_from_h_svd(const Matrix3<S>& h) {
  const Eigen::JacobiSVD<Matrix3<S>> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix3<S> u = svd.matrixU();
  const Matrix3<S>& v = svd.matrixV();
  if ((u * v.transpose()).determinant() < S(0)) u.col(2) = -u.col(2);
  return rotation_from_orthonormal<S>(u * v.transpose());
}

/// Horn (1987) / Davenport: Σ w yᵀ R(q) x = qᵀ N q with N built from
/// M = Hᵀ = Σ w x yᵀ; the optimum is the unit eigenvector of N's largest
/// eigenvalue, in the order (w, x, y, z).
template <typename S>
Rotation<S> rotation_from_h_quaternion(const Matrix3<S>& h) {
  const Matrix3<S> m = h.transpose();
  const S sxx = m(0, 0), sxy = m(0, 1), sxz = m(0, 2);
  const S syx = m(1, 0), syy = m(1, 1), syz = m(1, 2);
  const S szx = m(2, 0), szy = m(2, 1), szz = m(2, 2);
  Eigen::Matrix<S, 4, 4> n;
  n << sxx + syy + szz, syz - szy, szx - sxz, sxy - syx,  //
      syz - szy, sxx - syy - szz, sxy + syx, szx + sxz,   //
      szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy,  //
      sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<S, 4, 4>> eig(n);
  return Rotation<S>::from_wxyz(eig.eigenvectors().col(3));
}

/// The paper's linear Cayley solution (eq. 19) for the pairs (R0 x_i, y_i):
/// Σ w (|s|² I − s sᵀ) u = 2 Σ w x' × y, s = x' + y, from the sums alone
/// (x' = R0 x gives H' = H R0ᵀ, S_x'x' = R0 Sxx R0ᵀ). Returns false when
/// the system is singular (a relative rotation of 180°).
template <typename S>
bool cayley_step(const DirectionSums<S>& s, const Matrix3<S>& r0, Vector3<S>& u) {
  const Matrix3<S> h = s.h * r0.transpose();
  const Matrix3<S> sxx = r0 * s.sxx * r0.transpose();
  // Σ w |s|² = Σ w (|x|² + |y|² + 2 x·y) = tr Sxx + tr Syy + 2 tr H
  const S s2 = sxx.trace() + s.syy.trace() + S(2) * h.trace();
  // Σ w s sᵀ = Sxx + Syy + H + Hᵀ  (H = Σ y xᵀ)
  const Matrix3<S> a = s2 * Matrix3<S>::Identity() - (sxx + s.syy + h + h.transpose());
  // Σ w x × y: (x × y)_0 = x1 y2 − x2 y1 = H(2,1) − H(1,2), cyclically.
  const Vector3<S> b(S(2) * (h(2, 1) - h(1, 2)), S(2) * (h(0, 2) - h(2, 0)), S(2) * (h(1, 0) - h(0, 1)));
  const Eigen::LDLT<Matrix3<S>> ldlt(a);
  const Vector3<S> d = ldlt.vectorD();
  const S scale = a.diagonal().cwiseAbs().maxCoeff();
  if (ldlt.info() != Eigen::Success || !(d.minCoeff() > Tolerances<S>::degenerate_relative() * scale)) return false;
  u = ldlt.solve(b);
  return u.allFinite();
}

template <typename S>
Rotation<S> rotation_from_sums_cayley(const DirectionSums<S>& s, int iterations) {
  using std::sqrt;
  // The Cayley vector cannot represent 180°: start from the identity or, if
  // that leaves more than 90° (|u| > 1) or a singular system, from the half
  // turn about x, y or z that leaves the smallest remaining rotation; one of
  // them leaves at most 120°.
  const Matrix3<S> starts[4] = {Matrix3<S>::Identity(), Vector3<S>(1, -1, -1).asDiagonal(),
                                Vector3<S>(-1, 1, -1).asDiagonal(), Vector3<S>(-1, -1, 1).asDiagonal()};
  int best = -1;
  Vector3<S> best_u = Vector3<S>::Zero();
  for (int k = 0; k < 4; ++k) {
    Vector3<S> u;
    if (!cayley_step(s, starts[k], u)) continue;
    if (best < 0 || u.squaredNorm() < best_u.squaredNorm()) {
      best = k;
      best_u = u;
    }
    if (k == 0 && u.squaredNorm() <= S(1)) break;  // within 90° of the identity
  }
  if (best < 0) fail("align_directions", "the Cayley system is singular for every start: degenerate directions");
  Rotation<S> r = Rotation<S>::from_cayley(best_u) * Rotation<S>::from_matrix_unchecked(starts[best]);
  for (int it = 0; it < iterations; ++it) {
    Vector3<S> u;
    if (!cayley_step(s, r.as_matrix(), u)) break;
    r = Rotation<S>::from_cayley(u) * r;
    if (u.norm() <= S(4) * Tolerances<S>::epsilon()) break;
  }
  return r;
}

/// Covariance of the left error δ and rms for directions x, y (unit) and R:
/// r_i = y_i − R x_i ≈ S(R x_i) δ, normal matrix Σ w (I − x' x'ᵀ) =
/// Σw I − R Sxx Rᵀ, variance factor Σ w |r_i|² / (2 I − 3) (each residual
/// has two components across the direction; the rotation takes three).
/// For unit directions Σ w |r_i|² = 2 Σw − 2 tr(R Hᵀ) comes from the sums;
/// only when that difference is within its cancellation error (nearly
/// noise-free data) are the residuals summed one by one.
template <typename S>
void direction_covariance(const Matrix3X<S>& x, const Matrix3X<S>& y, const VectorX<S>& w, const DirectionSums<S>& s,
                          const Rotation<S>& r, Matrix3<S>& covariance, S& rms, const char* where) {
  using std::max;
  using std::sqrt;
  const Matrix3<S> rm = r.as_matrix();
  S ssr = S(2) * (s.total - (rm.cwiseProduct(s.h)).sum());
  if (!(ssr > S(1024) * Tolerances<S>::epsilon() * s.total)) {
    ssr = S(0);
    for_each_pair(x, y, w, where,
                  [&](const Vector3<S>& xi, const Vector3<S>& yi, S wi) { ssr += wi * (yi - rm * xi).squaredNorm(); });
  }
  ssr = max(ssr, S(0));
  rms = sqrt(ssr / s.total);
  const Matrix3<S> normal = s.total * Matrix3<S>::Identity() - rm * s.sxx * rm.transpose();
  covariance = (ssr / S(2 * s.used - 3)) * inverse_of_normal_matrix(normal, where,
                                                                      "the directions are all parallel: the "
                                                                      "rotation about them is not determined");
}

}  // namespace detail

/// The rotation R with y_i ≈ R x_i, minimising Σ w_i |y_i − R x_i|² over unit
/// directions (eqs. 16–17). x and y are 3 × N; their columns are normalised
/// (a direction's length does not act as a weight: use `weights` for that).
/// Needs at least two non-parallel directions with positive weight.
/// Methods: svd (3.3.1), quaternion (3.3.2), cayley (3.3.3, see AlignOptions;
/// a relative rotation beyond 90° is handled by starting from a half turn,
/// since u cannot represent 180°). All three give the same optimum to
/// rounding (the cayley one after its re-linearisations).
/// Throws for mismatched sizes, non-finite or zero directions, bad weights,
/// and degenerate (all parallel) directions.
template <typename S>
Alignment<S> align_directions(const Matrix3X<S>& x, const Matrix3X<S>& y, const VectorX<S>& weights = VectorX<S>(),
                              AlignMethod method = AlignMethod::svd, const AlignOptions& options = AlignOptions()) {
  const char* where = "align_directions";
  if (x.cols() != y.cols()) {
    std::ostringstream out;
    out << "x has " << x.cols() << " directions and y has " << y.cols();
    detail::fail(where, out.str());
  }
  // Only the weights' ratios act, on the rotation and (the variance factor
  // being estimated from the residuals) on the covariance: they are scaled
  // exactly, by a power of two, to a maximum in [1/2, 1), so that tiny ones
  // cannot underflow the sums (a fuzz finding: weights of 1e-105 gave an
  // infinite covariance).
  VectorX<S> w = weights;
  if (w.size() != 0) {
    detail::checked_weights(weights, x.cols(), where);
    int exponent = 0;
    std::frexp(w.maxCoeff(), &exponent);
    w *= std::ldexp(S(1), -exponent);
  }
  const detail::DirectionSums<S> sums = detail::direction_sums(x, y, w, method == AlignMethod::cayley, where);
  if (sums.used < 2) detail::fail(where, "need at least two directions with positive weight");
  Alignment<S> result{Rotation<S>::identity(), Matrix3<S>::Zero(), S(0)};
  switch (method) {
    case AlignMethod::svd:
      result.rotation = detail::rotation_from_h_svd(sums.h);
      break;
    case AlignMethod::quaternion:
      result.rotation = detail::rotation_from_h_quaternion(sums.h);
      break;
    case AlignMethod::cayley:
      result.rotation = detail::rotation_from_sums_cayley(sums, options.cayley_iterations);
      break;
  }
  detail::direction_covariance(x, y, w, sums, result.rotation, result.covariance, result.rms, where);
  return result;
}

/// The shortest-arc rotation taking direction a to direction b (any non-zero
/// lengths), exact to a few ulps at every angle: |R a − b| ≤ 1e-15 also within
/// 1e-12 of a half turn, where Eigen's FromTwoVectors (which goes through
/// 1 + a·b) has a √ε floor. Of the unit vectors, with c = a·b = cos θ and
/// a × b = sin θ n, the quaternion is ∝ (1 + c, a × b) (half-angle formulas).
/// For c < 0, 1 + c cancels; multiplied by 1 − c it is
/// (sin²θ, (1 − c) a × b), since 1 − c² = |a × b|², and no digit is lost. Near
/// θ = π the rounding of a × b along a is what would move R a (its error
/// within the plane ⊥ a is damped by sin θ), so that component is removed.
/// Exactly antiparallel vectors give the half turn about the axis ⊥ a built
/// from a's smallest coordinate.
template <typename S>
Rotation<S> rotation_between(const Vector3<S>& a_in, const Vector3<S>& b_in) {
  const char* where = "rotation_between";
  auto unit = [&](const Vector3<S>& v, const char* name) -> Vector3<S> {
    detail::require_finite(v, where, name);
    if (v.isZero(S(0))) detail::fail(where, std::string(name) + " is the zero vector");
    return detail::normalized_robust(v);
  };
  const Vector3<S> a = unit(a_in, "a"), b = unit(b_in, "b");
  Vector3<S> v = a.cross(b);  // sin θ n
  const S c = a.dot(b);       // cos θ
  const S sin_squared = v.squaredNorm();
  if (sin_squared == S(0)) {
    if (c > S(0)) return Rotation<S>::identity();
    Eigen::Index k;  // exactly antiparallel: a half turn about any axis ⊥ a
    a.cwiseAbs().minCoeff(&k);
    const Vector3<S> axis = a.cross(Vector3<S>::Unit(k)).normalized();
    return Rotation<S>::from_quaternion(S(0), axis.x(), axis.y(), axis.z());
  }
  S w = S(1) + c;
  if (c < S(0)) {
    w = sin_squared;
    v *= S(1) - c;
    v -= v.dot(a) * a;
  }
  return Rotation<S>::from_quaternion(w, v.x(), v.y(), v.z());
}

// ---------------------------------------------------------------------------
// Absolute orientation (3.3: translation from the centroids, scale, rotation)
// ---------------------------------------------------------------------------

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

/// Similarity (with_scale) or rigid transform minimising Σ w_i |y_i − (s R x_i + t)|²
/// (Umeyama 1991, with the determinant fix): centroids give t, the SVD of
/// the centred cross-covariance gives R, and the scale is tr(D Σ)/Σ w |x̃|².
/// Covariance from the Jacobian [−s S(R x_i), I, R x_i] of the model, scaled
/// by the variance factor Σ w |r|² / (3 I − 7) (3 I − 6 without scale). Needs
/// three non-collinear points. Throws for mismatched sizes, non-finite
/// points, bad weights and collinear or coincident points.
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
  Eigen::SelfAdjointEigenSolver<Matrix3<S>> spread;
  spread.computeDirect(xx * Matrix3<S>::Identity() - sxx);
  if (!(spread.eigenvalues()(0) > Tolerances<S>::degenerate_relative() * xx) || !(xx > S(0))) {
    detail::fail(where, "the points are collinear (or coincide): the rotation is not determined");
  }
  const Eigen::JacobiSVD<Matrix3<S>> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Matrix3<S> u = svd.matrixU();
  const Matrix3<S>& v = svd.matrixV();
  Vector3<S> d = Vector3<S>::Ones();
  if ((u * v.transpose()).determinant() < S(0)) d(2) = S(-1);
  const Matrix3<S> rm = u * d.asDiagonal() * v.transpose();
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
  using MatrixXS = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
  const MatrixXS nn = normal.topLeftCorner(params, params);
  result.covariance.topLeftCorner(params, params) =
      (ssr / redundancy) * nn.ldlt().solve(MatrixXS::Identity(params, params));
  return result;
}

}  // namespace detail

template <typename S>
PointAlignment<S> align_points(const Matrix3X<S>& x, const Matrix3X<S>& y, const VectorX<S>& weights = VectorX<S>(),
                               bool with_scale = true) {
  const char* where = "align_points";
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
