#pragma once
// rotkit — Rotation<S>: a 3D rotation as a value type holding a unit quaternion.
//
// Every from_* validates its argument and throws rotkit::invalid_input when it
// is malformed; every as_* is accurate to a few ulps at every angle, including
// exactly 0 and exactly π. Composition a * b applies b first (R_a R_b).
//
// Covariances elsewhere in rotkit describe a small rotation error vector δ on
// the left: R̂ = exp([δ]×) R_true (δ in the target frame of y = R x; its
// covariance is also that of R_true = exp([δ]×) R̂). The right-hand error
// R̂ = R_true exp([ε]×) has ε ≈ R̂ᵀ δ and covariance R̂ᵀ Σ R̂.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string_view>

#include "rotkit/detail/checks.hpp"
#include "rotkit/errors.hpp"
#include "rotkit/representations.hpp"
#include "rotkit/tolerances.hpp"

namespace rotkit {

template <typename S>
class Rotation {
  static_assert(std::is_floating_point<S>::value,
                "rotkit::Rotation<S>: S must be a floating-point type (float or double)");

 public:
  using Scalar = S;

  /// The identity.
  Rotation() : q_(S(1), S(0), S(0), S(0)) {}
  static Rotation identity() { return Rotation(); }

  /// From a rotation matrix. Throws invalid_input when M is not finite or
  /// not a rotation: its columns deviate from a right-handed orthonormal
  /// frame by more than Tolerances<S>::matrix_orthonormality() (√ε; see
  /// there; a reflection, det −1, deviates by about 2).
  /// A matrix accepted within that tolerance maps to a rotation within
  /// O(tolerance) of it; for the closest rotation of a noisy matrix use
  /// orthonormalize().
  static Rotation from_matrix(const Matrix3<S>& m) {
    using std::abs;
    // Orthonormal and right-handed ⇔ |c0| = |c1| = 1, c0 ⊥ c1, c0 × c1 = c2
    // for the columns c0, c1, c2.
    const S a0 = m(0, 0), a1 = m(1, 0), a2 = m(2, 0);
    const S b0 = m(0, 1), b1 = m(1, 1), b2 = m(2, 1);
    const S n0 = a0 * a0 + a1 * a1 + a2 * a2 - S(1);
    const S n1 = b0 * b0 + b1 * b1 + b2 * b2 - S(1);
    const S d = a0 * b0 + a1 * b1 + a2 * b2;
    const S e0 = a1 * b2 - a2 * b1 - m(0, 2);
    const S e1 = a2 * b0 - a0 * b2 - m(1, 2);
    const S e2 = a0 * b1 - a1 * b0 - m(2, 2);
    // The sum propagates NaN, so non-finite input fails the test too.
    const S deviation = abs(n0) + abs(n1) + abs(d) + abs(e0) + abs(e1) + abs(e2);
    if (!(deviation <= Tolerances<S>::matrix_orthonormality())) reject_matrix(m);
    // A matrix orthonormal to a few ulps gives a unit quaternion to working
    // precision; only a matrix farther off needs renormalising.
    if (deviation <= Tolerances<S>::matrix_orthonormal_to_rounding()) {
      return Rotation(InPlace{}, [&] { return quaternion_from_rotation_matrix(m); });
    }
    return Rotation(InPlace{}, [&] { return detail::renormalized_near_unit(quaternion_from_rotation_matrix(m)); });
  }

  /// From a matrix known to be a rotation, without the check of from_matrix
  /// (for hot loops; garbage in, garbage out). Costs what Eigen's
  /// Quaternion(Matrix3) costs.
  static Rotation from_matrix_unchecked(const Matrix3<S>& m) {
    return Rotation(InPlace{}, [&] { return quaternion_from_rotation_matrix(m); });
  }

  /// From a quaternion of any non-zero finite norm (normalised, also for
  /// norms such as 1e-300 or 1e300). Throws for zero or non-finite input.
  static Rotation from_quaternion(const Quaternion<S>& q) {
    return Rotation(detail::normalized_robust(q, "Rotation::from_quaternion"));
  }
  /// From quaternion components in rotkit's order w, x, y, z.
  static Rotation from_quaternion(S w, S x, S y, S z) { return from_quaternion(Quaternion<S>(w, x, y, z)); }
  /// From a 4-vector read as (w, x, y, z).
  static Rotation from_wxyz(const Vector4<S>& wxyz) {
    return from_quaternion(Quaternion<S>(wxyz(0), wxyz(1), wxyz(2), wxyz(3)));
  }

  /// Rotation by `angle` (rad, any finite value) about `axis` (any non-zero
  /// length; normalised). Eq. 1.
  static Rotation from_axis_angle(const Vector3<S>& axis, S angle) {
    using std::abs;
    // Hot path: an axis that is unit to working precision (which also
    // proves it finite and non-zero) is used as is; a non-finite angle shows
    // up as NaN in cos(angle/2). Everything else takes the careful path,
    // which normalises or throws.
    // The sine and cosine come first: the check, after the call, then
    // needs nothing kept across it (cheaper by a tenth than the reverse
    // order, bench_representations).
    using std::cos;
    using std::sin;
    const S half = S(0.5) * angle;
    const S c = cos(half), s = sin(half);
    if (EIGEN_PREDICT_TRUE(abs(axis.squaredNorm() - S(1)) <= Tolerances<S>::unit_squared_norm() && abs(c) <= S(1))) {
      return Rotation(c, s * axis.x(), s * axis.y(), s * axis.z());
    }
    return from_axis_angle_careful(axis, angle);
  }
  static Rotation from_axis_angle(const AxisAngle<S>& aa) { return from_axis_angle(aa.axis, aa.angle); }

  /// From a rotation vector v = r φ (exp map); any finite v.
  static Rotation from_rotation_vector(const Vector3<S>& v) {
    // A finite |v|² proves every component finite (an infinite or NaN one
    // makes it infinite or NaN), so one comparison checks v; only an
    // overflowed |v|² needs the components looked at.
    if (EIGEN_PREDICT_FALSE(!(v.squaredNorm() <= std::numeric_limits<S>::max()))) {
      detail::require_finite(v, "Rotation::from_rotation_vector", "rotation vector");
    }
    return Rotation(InPlace{}, [&] { return quaternion_from_rotation_vector(v); });
  }

  /// From a Rodrigues vector m = 2 r tan(φ/2) (eq. 3, Table 1: q = (1, m/2)).
  static Rotation from_rodrigues(const Vector3<S>& m) {
    const char* where = "Rotation::from_rodrigues";
    detail::require_finite(m, where, "Rodrigues vector");
    return Rotation(detail::normalized_robust(Quaternion<S>(S(1), S(0.5) * m.x(), S(0.5) * m.y(), S(0.5) * m.z()),
                                              where));
  }

  /// From a Cayley vector u = r tan(φ/2) (eq. 5, Table 1: q = (1, u)).
  static Rotation from_cayley(const Vector3<S>& u) {
    const char* where = "Rotation::from_cayley";
    detail::require_finite(u, where, "Cayley vector");
    return Rotation(detail::normalized_robust(Quaternion<S>(S(1), u.x(), u.y(), u.z()), where));
  }

  /// From Euler angles (rad, in the order of the sequence's letters); see
  /// EulerSequence for the conventions. Throws for a bad sequence or
  /// non-finite angles.
  static Rotation from_euler(std::string_view sequence, const Vector3<S>& angles) {
    return from_euler(EulerSequence::parse(sequence), angles);
  }
  static Rotation from_euler(const EulerSequence& sequence, const Vector3<S>& angles) {
    using std::abs;
    Rotation r(InPlace{}, [&] { return quaternion_from_euler(sequence, angles); });
    // A non-finite angle makes sin/cos NaN, and the quaternion product
    // spreads a NaN to every component, so checking w suffices.
    if (!(abs(r.q_.w()) <= S(1))) detail::require_finite(angles, "Rotation::from_euler", "angles");
    return r;
  }

  /// The rotation matrix (eq. 2).
  Matrix3<S> as_matrix() const { return matrix_from_unit_quaternion(q_); }
  /// The unit quaternion with the canonical sign (w ≥ 0).
  Quaternion<S> as_quaternion() const { return canonical(q_); }
  /// (w, x, y, z) of the canonical quaternion.
  Vector4<S> as_wxyz() const {
    const Quaternion<S> q = canonical(q_);
    return Vector4<S>(q.w(), q.x(), q.y(), q.z());
  }
  /// Unit axis and angle in [0, π]; the axis is (1, 0, 0) for the identity.
  AxisAngle<S> as_axis_angle() const { return axis_angle_from_unit_quaternion(q_); }
  /// Rotation vector r φ, φ ∈ [0, π] (log map).
  Vector3<S> as_rotation_vector() const { return rotation_vector_from_unit_quaternion(q_); }
  /// Rodrigues vector m = 2 r tan(φ/2); throws for a rotation by 180°.
  Vector3<S> as_rodrigues() const { return rodrigues_from_unit_quaternion(q_); }
  /// Cayley vector u = r tan(φ/2); throws for a rotation by 180°.
  Vector3<S> as_cayley() const { return cayley_from_unit_quaternion(q_); }
  /// Euler angles in scipy's canonical ranges; third angle 0 at gimbal lock.
  Vector3<S> as_euler(std::string_view sequence) const { return as_euler(EulerSequence::parse(sequence)); }
  Vector3<S> as_euler(const EulerSequence& sequence) const { return euler_from_unit_quaternion(q_, sequence); }

  /// Composition: (a * b) x = a (b x).
  Rotation operator*(const Rotation& other) const { return Rotation(q_ * other.q_); }
  Rotation& operator*=(const Rotation& other) {
    q_ = q_ * other.q_;
    return *this;
  }
  /// Action on a vector, y = R x.
  Vector3<S> operator*(const Vector3<S>& x) const { return q_ * x; }

  Rotation inverse() const { return Rotation(q_.conjugate()); }

  /// Rotation angle in [0, π], as 2 atan2(|q|, |w|): accurate at both ends.
  S angle() const {
    using std::abs;
    using std::atan2;
    return S(2) * atan2(detail::norm_robust<S>(q_.vec()), abs(q_.w()));
  }
  /// Angle of the relative rotation this⁻¹ · other, in [0, π].
  S angle_to(const Rotation& other) const { return (inverse() * other).angle(); }
  /// True when angle_to(other) ≤ tolerance (rad).
  bool is_approx(const Rotation& other, S tolerance = Tolerances<S>::default_angle()) const {
    return angle_to(other) <= tolerance;
  }

  template <typename T>
  Rotation<T> cast() const {
    return Rotation<T>::from_quaternion(q_.template cast<T>());
  }

  /// The stored unit quaternion (sign as it comes; see as_quaternion()).
  const Quaternion<S>& quaternion() const { return q_; }

 private:
  explicit Rotation(const Quaternion<S>& unit) : q_(unit) {}
  // Built in place from four scalars: copying a local Quaternion assembled
  // by scalar stores into the member costs a store-forwarding stall.
  Rotation(S w, S x, S y, S z) : q_(w, x, y, z) {}
  // The member is initialised by the prvalue that make() returns
  // (guaranteed copy elision): the conversion writes straight into it.
  struct InPlace {};
  template <typename Make>
  Rotation(InPlace, Make&& make) : q_(make()) {}

  // Out of line: the rare path must not crowd the hot one.
  EIGEN_DONT_INLINE static Rotation from_axis_angle_careful(const Vector3<S>& axis, S angle) {
    const char* where = "Rotation::from_axis_angle";
    detail::require_finite(axis, where, "axis");
    detail::require_finite(angle, where, "angle");
    if (axis.isZero(S(0))) detail::fail(where, "the axis is the zero vector");
    return Rotation(quaternion_from_axis_angle<S>(detail::normalized_by_largest(axis), angle));
  }

  [[noreturn]] EIGEN_DONT_INLINE static void reject_matrix(const Matrix3<S>& m) {
    const char* where = "Rotation::from_matrix";
    detail::require_finite(m, where, "matrix");
    const Vector3<S> c0 = m.col(0), c1 = m.col(1);
    const S deviation = std::abs(c0.squaredNorm() - S(1)) + std::abs(c1.squaredNorm() - S(1)) +
                        std::abs(c0.dot(c1)) + (c0.cross(c1) - m.col(2)).cwiseAbs().sum();
    std::ostringstream out;
    out << "the matrix is not a rotation (deviation from an orthonormal right-handed frame " << deviation
        << ", tolerance " << Tolerances<S>::matrix_orthonormality() << ", det " << m.determinant()
        << "); use rotkit::orthonormalize() for the closest rotation";
    detail::fail(where, out.str());
  }
  Quaternion<S> q_;
};

using Rotationd = Rotation<double>;
using Rotationf = Rotation<float>;

}  // namespace rotkit
