#pragma once
// rotkit — the rotation from homologous directions (Förstner 1999, sec. 3.3,
// eqs. 16–19) by SVD, quaternions and Cayley vectors, with its covariance;
// and the shortest-arc rotation between two directions.
//
// Covariances and weights follow the conventions written at the top of
// estimators.hpp.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "rotkit/detail/checks.hpp"
#include "rotkit/detail/cholesky.hpp"
#include "rotkit/detail/estimation.hpp"
#include "rotkit/detail/symmetric_eigen.hpp"
#include "rotkit/rotation.hpp"
#include "rotkit/tolerances.hpp"

namespace rotkit {

enum class AlignMethod {
  svd,         ///< 3.3.1, Kabsch/Arun with the determinant fix (erratum 2)
  quaternion,  ///< 3.3.2, Horn/Davenport: largest eigenvector of the 4×4 quadratic form
  cayley,      ///< 3.3.3, the paper's linear least squares in u (eq. 19), re-linearised
};

/// Options of align_directions.
struct AlignOptions {
  /// AlignMethod::cayley: re-linearisations after the paper's linear
  /// solution. Eq. 19 is biased (its design matrix holds the noisy
  /// directions, docs/paper.md, erratum 4); each re-linearisation about the current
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
  if (abs(n2 - S(1)) <= Tolerances<S>::unit_squared_norm()) return c;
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
  return rotation_from_orthonormal<S>(closest_rotation_matrix(svd));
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
  return Rotation<S>::from_wxyz(symmetric_eigen<S, 4>(n).vectors.col(3));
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
  // a is positive semi-definite (each pair adds w (|s|² I − s sᵀ)); singular
  // when a pivot falls to the rounding level of its largest diagonal entry.
  const S scale = a.diagonal().maxCoeff();
  return cholesky_solve<S, 3>(a, b, u, Tolerances<S>::degenerate_relative() * scale) && u.allFinite();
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
    if (u.norm() <= Tolerances<S>::converged_step()) break;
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
  if (!(ssr > Tolerances<S>::residual_cancellation() * s.total)) {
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
    w = detail::checked_weights(weights, x.cols(), where);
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

}  // namespace rotkit
