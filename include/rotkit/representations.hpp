#pragma once
// rotkit — representations of 3D rotations and the conversions between them
// (Förstner 1999, sec. 2.1, Table 1, eqs. 1–6).
//
// Conventions (normative; the README's "Conventions"):
//  * Rotations are active, y = R x.
//  * Quaternions are (w, x, y, z) = (q0, q1, q2, q3); Eigen::Quaternion's
//    constructor takes them in that order. The canonical sign is w ≥ 0, and for
//    w = 0 (exactly 180°) the first non-zero of x, y, z is positive.
//  * Rotation vector v = r φ (the exp map), axis-angle (r, φ) with φ ∈ [0, π],
//    Rodrigues vector m = 2 r tan(φ/2) (eq. 3), Cayley vector
//    u = r tan(φ/2) (eq. 5). m and u do not exist at φ = π.
//  * Euler angles follow scipy's Rotation.from_euler: a three-letter sequence,
//    upper case intrinsic (axes move with the body), lower case extrinsic
//    (fixed axes); see EulerSequence.
//
// The functions here work on raw Eigen types and assume valid input (unit
// quaternions, rotation matrices); rotkit::Rotation validates and calls them.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>

#include "rotkit/constants.hpp"
#include "rotkit/detail/checks.hpp"
#include "rotkit/errors.hpp"
#include "rotkit/tolerances.hpp"

namespace rotkit {

template <typename S>
using Vector3 = Eigen::Matrix<S, 3, 1>;
template <typename S>
using Vector4 = Eigen::Matrix<S, 4, 1>;
template <typename S>
using Matrix3 = Eigen::Matrix<S, 3, 3>;
template <typename S>
using Vector2 = Eigen::Matrix<S, 2, 1>;
template <typename S>
using Matrix2 = Eigen::Matrix<S, 2, 2>;
template <typename S>
using Matrix4 = Eigen::Matrix<S, 4, 4>;
template <typename S>
using Quaternion = Eigen::Quaternion<S>;

/// Axis-angle pair (r, φ): unit axis, angle in [0, π] when produced by rotkit.
template <typename S>
struct AxisAngle {
  Vector3<S> axis;
  S angle;
};

/// The skew-symmetric matrix S(v) of the paper's notation: S(a) b = a × b.
template <typename Derived>
Matrix3<typename Derived::Scalar> skew(const Eigen::MatrixBase<Derived>& v) {
  EIGEN_STATIC_ASSERT_VECTOR_SPECIFIC_SIZE(Derived, 3);
  using S = typename Derived::Scalar;
  Matrix3<S> m;
  m << S(0), -v(2), v(1),  //
      v(2), S(0), -v(0),   //
      -v(1), v(0), S(0);
  return m;
}

/// Quaternion with the canonical sign: w ≥ 0; at w = 0 exactly, the first
/// non-zero of x, y, z is made positive (so ±q of a half turn agree too).
template <typename S>
Quaternion<S> canonical(const Quaternion<S>& q) {
  bool flip = q.w() < S(0);
  if (q.w() == S(0)) {
    flip = q.x() < S(0) || (q.x() == S(0) && (q.y() < S(0) || (q.y() == S(0) && q.z() < S(0))));
  }
  return flip ? Quaternion<S>(-q.w(), -q.x(), -q.y(), -q.z()) : q;
}

/// Rotation matrix of a unit quaternion, eq. 2, in the form
/// R = I + 2w S(q) + 2 S(q)² whose diagonal 1 − 2(y² + z²) keeps full
/// relative accuracy near the identity.
// Small and hot: forced inline so that the result stays in registers
// (an out-of-line call returns it through memory, and the next vector load
// of it stalls on store forwarding).
template <typename S>
EIGEN_STRONG_INLINE Matrix3<S> matrix_from_unit_quaternion(const Quaternion<S>& q) {
  const S x2 = q.x() + q.x(), y2 = q.y() + q.y(), z2 = q.z() + q.z();
  const S wx = q.w() * x2, wy = q.w() * y2, wz = q.w() * z2;
  const S xx = q.x() * x2, xy = q.x() * y2, xz = q.x() * z2;
  const S yy = q.y() * y2, yz = q.y() * z2, zz = q.z() * z2;
  Matrix3<S> r;
  r << S(1) - (yy + zz), xy - wz, xz + wy,  //
      xy + wz, S(1) - (xx + zz), yz - wx,   //
      xz - wy, yz + wx, S(1) - (xx + yy);
  return r;
}

/// Quaternion of a rotation matrix (Shepperd 1978): one component is taken
/// from a square root, the other three from the off-diagonal sums and
/// differences divided by it. With 4w² = 1 + tr R and
/// 4q_i² = 1 + 2 r_ii − tr R: when tr R > 0, |w| > 1/2; otherwise the
/// largest diagonal entry gives q_i² ≥ (1 − w²)/3 ≥ 1/4. Either way the divisor
/// is at least 1/2, so the result is accurate at every angle (the textbook
/// w = √(1 + tr R)/2 alone loses all accuracy near 180°, where w → 0).
/// Not normalised; sign not canonical.
template <typename S>
EIGEN_STRONG_INLINE Quaternion<S> quaternion_from_rotation_matrix(const Matrix3<S>& r) {
  using std::sqrt;
  const S r00 = r(0, 0), r11 = r(1, 1), r22 = r(2, 2);
  const S trace = r00 + r11 + r22;
  // Each branch builds the result from four scalars: runtime-indexed writes
  // would go through memory and stall the next vector load of it.
  if (trace > S(0)) {  // |w| > 1/2
    const S t = sqrt(S(1) + trace);
    const S f = S(0.5) / t;
    return Quaternion<S>(S(0.5) * t, (r(2, 1) - r(1, 2)) * f, (r(0, 2) - r(2, 0)) * f, (r(1, 0) - r(0, 1)) * f);
  }
  // Otherwise the largest diagonal entry r_ii gives the largest of |x|, |y|, |z| (≥ 1/2).
  if (r00 >= r11 && r00 >= r22) {
    const S t = sqrt(S(1) + r00 - r11 - r22);
    const S f = S(0.5) / t;
    return Quaternion<S>((r(2, 1) - r(1, 2)) * f, S(0.5) * t, (r(0, 1) + r(1, 0)) * f, (r(0, 2) + r(2, 0)) * f);
  }
  if (r11 >= r22) {
    const S t = sqrt(S(1) - r00 + r11 - r22);
    const S f = S(0.5) / t;
    return Quaternion<S>((r(0, 2) - r(2, 0)) * f, (r(0, 1) + r(1, 0)) * f, S(0.5) * t, (r(1, 2) + r(2, 1)) * f);
  }
  const S t = sqrt(S(1) - r00 - r11 + r22);
  const S f = S(0.5) / t;
  return Quaternion<S>((r(1, 0) - r(0, 1)) * f, (r(0, 2) + r(2, 0)) * f, (r(1, 2) + r(2, 1)) * f, S(0.5) * t);
}

namespace detail {

/// v / |v| for a finite, non-zero v of any magnitude: dividing by the
/// largest component first makes a subnormal or huge v an ordinary one (the
/// slow path; callers check finiteness and zero).
template <typename S, int N>
Eigen::Matrix<S, N, 1> normalized_by_largest(const Eigen::Matrix<S, N, 1>& v) {
  const Eigen::Matrix<S, N, 1> scaled = v / v.cwiseAbs().maxCoeff();
  return scaled / scaled.norm();
}

/// v / |v| for any finite non-zero v, also when |v|² would overflow or
/// underflow (|v| itself may exceed the largest finite number).
template <typename S>
Vector3<S> normalized_robust(const Vector3<S>& v) {
  using std::sqrt;
  const S n2 = v.squaredNorm();
  if (n2 > std::numeric_limits<S>::min() && n2 < std::numeric_limits<S>::max()) return v / sqrt(n2);
  return normalized_by_largest(v);
}

/// q / |q| for any finite non-zero q, also when |q|² would overflow or
/// underflow (norms from 1e-300 to 1e300 are legal input).
template <typename S>
Quaternion<S> normalized_robust(const Quaternion<S>& q, const char* where) {
  using std::sqrt;
  const S n2 = q.coeffs().squaredNorm();
  // Fast path: |q|² is a normal number and not near overflow. NaN and ±inf
  // components make n2 NaN or inf, which fail this test too. A quaternion
  // that is unit to working precision is kept bit for bit: renormalising it
  // would only add a rounding.
  if (n2 > std::numeric_limits<S>::min() && n2 < std::numeric_limits<S>::max()) {
    using std::abs;
    if (abs(n2 - S(1)) <= Tolerances<S>::unit_quaternion_squared_norm()) return q;
    return Quaternion<S>(q.coeffs() / sqrt(n2));
  }
  require_finite(q.coeffs(), where, "quaternion");
  if (q.coeffs().isZero(S(0))) fail(where, "the zero quaternion is not a rotation");
  return Quaternion<S>(normalized_by_largest(Vector4<S>(q.coeffs())));
}

/// q / |q| for a q known to be within √ε of unit norm: one Newton step for
/// 1/√(q·q), q (3 − q·q)/2, leaves |q|² − 1 at about (3/4)(q·q − 1)², i.e.
/// unit to working precision, without a square root or a division. Farther
/// from unit norm it normalises exactly.
template <typename S>
EIGEN_STRONG_INLINE Quaternion<S> renormalized_near_unit(const Quaternion<S>& q) {
  using std::abs;
  using std::sqrt;
  const S n2 = q.coeffs().squaredNorm();
  if (abs(n2 - S(1)) > Tolerances<S>::series_threshold()) {
    return Quaternion<S>(q.coeffs() / sqrt(n2));
  }
  return Quaternion<S>(q.coeffs() * (S(1.5) - S(0.5) * n2));
}

/// |v| without overflow or underflow of |v|² (|v| itself overflows to inf
/// when it exceeds the largest finite number, e.g. for (1e308, 1e308, 1e308)·1.1).
template <typename S>
S norm_robust(const Vector3<S>& v) {
  const S n2 = v.squaredNorm();
  if (n2 > std::numeric_limits<S>::min() && n2 < std::numeric_limits<S>::max()) {
    using std::sqrt;
    return sqrt(n2);
  }
  // Scale by the largest component first (Eigen's stableNorm multiplies by
  // its reciprocal, which overflows for subnormal vectors).
  if (!v.allFinite()) return v.stableNorm();
  const S largest = v.cwiseAbs().maxCoeff();
  if (largest == S(0)) return S(0);
  return largest * (v / largest).norm();
}

}  // namespace detail

/// Quaternion of the rotation by `angle` about the unit vector `axis`
/// (Table 1: q = (cos φ/2, r sin φ/2)).
template <typename S>
EIGEN_STRONG_INLINE Quaternion<S> quaternion_from_axis_angle(const Vector3<S>& unit_axis, S angle) {
  using std::cos;
  using std::sin;
  const S half = S(0.5) * angle;
  const S s = sin(half);
  return Quaternion<S>(cos(half), s * unit_axis.x(), s * unit_axis.y(), s * unit_axis.z());
}

/// Quaternion of the rotation vector v = r φ (exp map). Below
/// Tolerances::series_threshold() in φ² the Taylor series of cos(φ/2) and
/// sin(φ/2)/φ are used: exact to working precision there, and no 0/0 at v = 0.
template <typename S>
EIGEN_STRONG_INLINE Quaternion<S> quaternion_from_rotation_vector(const Vector3<S>& v) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const S theta2 = v.squaredNorm();
  // Hot path: φ² neither below the series threshold nor overflowed (nor
  // NaN), so φ = √(φ²) is accurate and q = (cos φ/2, (sin(φ/2)/φ) v).
  if (EIGEN_PREDICT_TRUE(theta2 >= Tolerances<S>::series_threshold() && theta2 <= std::numeric_limits<S>::max())) {
    const S theta = sqrt(theta2);
    const S half = S(0.5) * theta;
    const S k = sin(half) / theta;
    return Quaternion<S>(cos(half), k * v.x(), k * v.y(), k * v.z());
  }
  if (theta2 < Tolerances<S>::series_threshold()) {
    const S w = S(1) - theta2 / S(8);
    const S k = S(0.5) - theta2 / S(48);
    return Quaternion<S>(w, k * v.x(), k * v.y(), k * v.z());
  }
  // |v|² overflowed (or v is not finite). With h = v/2 (exact: v is not
  // tiny), q = (cos|h|, sin|h| h/|h|); |h| ≤ (√3/2)·max never overflows.
  const Vector3<S> h = S(0.5) * v;
  const S half = detail::norm_robust(h);
  const S k = sin(half) / half;
  return Quaternion<S>(cos(half), k * h.x(), k * h.y(), k * h.z());
}

/// Rotation vector of a unit quaternion, φ ∈ [0, π]. φ = 2 atan2(|q|, |w|)
/// is accurate at every angle (acos(w) loses half the digits near 0 and
/// asin(|q|) near π). For |q|² below the series threshold,
/// 2 atan(s/w)/s = (2/w)(1 − s²/(3w²)), which also survives |q|² underflow.
template <typename S>
Vector3<S> rotation_vector_from_unit_quaternion(const Quaternion<S>& q_in) {
  using std::atan;
  using std::sqrt;
  const Quaternion<S> q = canonical(q_in);
  const Vector3<S> vec = q.vec();
  const S s2 = vec.squaredNorm();
  S factor;
  if (s2 < Tolerances<S>::series_threshold()) {
    // w ≥ 1 − s²/2 here, far from 0.
    factor = S(2) / q.w() * (S(1) - s2 / (S(3) * q.w() * q.w()));
  } else {
    const S s = sqrt(s2), w = q.w();
    // atan2(s, w) for s > 0, w ≥ 0 by atan of the ratio ≤ 1: as accurate
    // (its condition number is ≤ 1 there, and π/2 − atan(w/s) ≥ π/4 does
    // not cancel; π/2 is taken as hi + lo, what S holds of it and the
    // rest, so that near a half turn the result keeps atan2's half ulp),
    // and glibc's atan costs half its atan2.
    constexpr long double half_pi = 1.570796326794896619231321691639751442L;
    constexpr S half_pi_hi = S(half_pi);
    constexpr S half_pi_lo = S(half_pi - static_cast<long double>(half_pi_hi));
    const S half = s <= w ? atan(s / w) : (half_pi_hi - atan(w / s)) + half_pi_lo;
    factor = S(2) * half / s;
  }
  return factor * vec;
}

/// Axis and angle of a unit quaternion, angle in [0, π] (eq. 6 / Table 1:
/// φ = 2 atan2(|q|, q0), r = N(q)). At φ = 0 the axis is not defined; rotkit
/// returns (1, 0, 0) there.
template <typename S>
AxisAngle<S> axis_angle_from_unit_quaternion(const Quaternion<S>& q) {
  using std::abs;
  using std::atan2;
  const Vector3<S> vec = q.vec();
  const S s = detail::norm_robust(vec);  // exact axis also for φ ~ 1e-300
  if (s == S(0)) {
    return {Vector3<S>::UnitX(), S(0)};
  }
  // The angle first (nothing but s and w live across atan2's call), then
  // the canonical sign (w ≥ 0; at w = 0 canonical()'s choice) goes into the
  // divisor instead of a negated copy of q: the same bits, less work.
  const S angle = S(2) * atan2(s, abs(q.w()));
  bool flip = q.w() < S(0);
  if (EIGEN_PREDICT_FALSE(q.w() == S(0))) flip = canonical(q).vec() != q.vec();
  return {vec / (flip ? -s : s), angle};
}

/// Rodrigues vector m = 2 q/q0 of a unit quaternion (Table 1). Throws at 180°
/// (q0 = 0), where m does not exist, and where m would overflow.
template <typename S>
Vector3<S> rodrigues_from_unit_quaternion(const Quaternion<S>& q_in) {
  const Quaternion<S> q = canonical(q_in);
  if (q.w() == S(0)) {
    detail::fail("Rotation::as_rodrigues",
                 "a rotation by 180° has no Rodrigues vector (m = 2 r tan(φ/2) is infinite)");
  }
  const Vector3<S> m = (S(2) / q.w()) * q.vec();
  if (!m.allFinite()) {
    detail::fail("Rotation::as_rodrigues",
                 "the rotation is too close to 180° for a finite Rodrigues vector");
  }
  return m;
}

/// Cayley vector u = q/q0 of a unit quaternion (Table 1, eq. 5). Throws at
/// 180° (q0 = 0), where u does not exist, and where u would overflow.
template <typename S>
Vector3<S> cayley_from_unit_quaternion(const Quaternion<S>& q_in) {
  const Quaternion<S> q = canonical(q_in);
  if (q.w() == S(0)) {
    detail::fail("Rotation::as_cayley",
                 "a rotation by 180° has no Cayley vector (u = r tan(φ/2) is infinite)");
  }
  const Vector3<S> u = q.vec() / q.w();
  if (!u.allFinite()) {
    detail::fail("Rotation::as_cayley", "the rotation is too close to 180° for a finite Cayley vector");
  }
  return u;
}

// ---------------------------------------------------------------------------
// Euler angles
// ---------------------------------------------------------------------------

/// An Euler axis sequence in scipy's notation: three letters from x, y, z,
/// all lower case (extrinsic: rotations about the fixed axes, applied left to
/// right) or all upper case (intrinsic: about the moving axes). Consecutive
/// axes must differ; "xyz"-type sequences are Tait–Bryan, "zxz"-type proper
/// Euler. Photogrammetry's omega-phi-kappa, R = R_x(ω) R_y(φ) R_z(κ), is
/// the intrinsic sequence "XYZ" with angles (ω, φ, κ).
///
/// For angles (a, b, c) and axes (i, j, k):
///   extrinsic "ijk":  R = R_k(c) R_j(b) R_i(a)
///   intrinsic "IJK":  R = R_i(a) R_j(b) R_k(c)
class EulerSequence {
 public:
  /// Parses a sequence; throws invalid_input for anything but 3 letters of
  /// x/y/z in one case with no two equal consecutive axes.
  static EulerSequence parse(std::string_view text) {
    const char* where = "EulerSequence";
    auto bad = [&](const std::string& why) {
      detail::fail(where, "invalid Euler sequence \"" + std::string(text) + "\": " + why +
                              " (expected 3 letters of x/y/z, all lower case = extrinsic or all "
                              "upper case = intrinsic, e.g. \"xyz\", \"ZYX\", \"zxz\")");
    };
    if (text.size() != 3) bad("it must have exactly 3 letters");
    EulerSequence seq;
    int upper = 0;
    for (std::size_t n = 0; n < 3; ++n) {
      const char c = text[n];
      if (c >= 'x' && c <= 'z') {
        seq.axes_[n] = c - 'x';
      } else if (c >= 'X' && c <= 'Z') {
        seq.axes_[n] = c - 'X';
        ++upper;
      } else {
        bad(std::string("'") + c + "' is not an axis");
      }
    }
    if (upper != 0 && upper != 3) bad("mixed upper and lower case");
    if (seq.axes_[0] == seq.axes_[1] || seq.axes_[1] == seq.axes_[2]) bad("two consecutive axes are equal");
    seq.intrinsic_ = upper == 3;
    return seq;
  }

  /// Axis indices (0 = x, 1 = y, 2 = z) in the order written.
  const std::array<int, 3>& axes() const { return axes_; }
  bool intrinsic() const { return intrinsic_; }
  /// Proper Euler (first axis = last axis), as opposed to Tait–Bryan.
  bool proper() const { return axes_[0] == axes_[2]; }

  std::string str() const {
    std::string s(3, ' ');
    for (std::size_t n = 0; n < 3; ++n) s[n] = static_cast<char>((intrinsic_ ? 'X' : 'x') + axes_[n]);
    return s;
  }

 private:
  EulerSequence() = default;
  std::array<int, 3> axes_{{0, 1, 2}};
  bool intrinsic_ = false;
};

namespace detail {

/// q e_n(θ) with the elementary quaternion e_n(θ) = (cos θ/2, sin θ/2 ê_n).
template <typename S>
Quaternion<S> times_elementary(const Quaternion<S>& q, int axis, S angle) {
  using std::cos;
  using std::sin;
  const S c = cos(S(0.5) * angle), s = sin(S(0.5) * angle);
  const Quaternion<S> e(c, axis == 0 ? s : S(0), axis == 1 ? s : S(0), axis == 2 ? s : S(0));
  return q * e;
}

/// x + y wrapped into [−π, π] for |x|, |y| ≤ π, rounded once: the sum is
/// split exactly (Knuth's TwoSum), and 2π is subtracted in two parts, the
/// nearest S first (exactly, by Sterbenz's lemma, since π < |s| ≤ 2π), then
/// its remainder together with the rounding error of the sum.
template <typename S>
S wrapped_sum(S x, S y) {
  const S s = x + y;
  const S bp = s - x;
  const S err = (x - (s - bp)) + (y - bp);
  const S pi = S(EIGEN_PI);
  const S two_pi_hi = S(2) * pi;  // the S nearest to 2π
  const S two_pi_lo = static_cast<S>(2 * static_cast<long double>(EIGEN_PI) - static_cast<long double>(two_pi_hi));
  if (s > pi) return (s - two_pi_hi) + (err - two_pi_lo);
  if (s < -pi) return (s + two_pi_hi) + (err + two_pi_lo);
  return s + err;
}

/// Wraps an angle into [−π, π].
template <typename S>
S wrap_angle(S a) {
  using std::remainder;
  const S two_pi = S(2) * S(EIGEN_PI);
  if (a >= -S(EIGEN_PI) && a <= S(EIGEN_PI)) return a;
  return remainder(a, two_pi);
}

}  // namespace detail

namespace detail {

/// Adds `value` to the component `axis` of (x, y, z), in registers.
template <typename S>
EIGEN_STRONG_INLINE void add_component(int axis, S value, S& x, S& y, S& z) {
  if (axis == 0) {
    x += value;
  } else if (axis == 1) {
    y += value;
  } else {
    z += value;
  }
}

/// e_a(α) e_b(β) e_c(γ), the product of three elementary quaternions
/// e_n(θ) = (cos θ/2, sin θ/2 ê_n), a ≠ b ≠ c, in closed form: e_a e_b has
/// four terms, since ê_a ê_b = ε_abd ê_d for the third axis d; multiplying by
/// e_c on the right adds w s_γ ê_c + s_γ (v × ê_c). 20 multiplications instead
/// of the 32 of two general products, and fewer roundings.
template <typename S>
EIGEN_STRONG_INLINE Quaternion<S> product_of_elementary(int a, S alpha, int b, S beta, int c, S gamma) {
  using std::cos;
  using std::sin;
  const S ca = cos(S(0.5) * alpha), sa = sin(S(0.5) * alpha);
  const S cb = cos(S(0.5) * beta), sb = sin(S(0.5) * beta);
  const S cg = cos(S(0.5) * gamma), sg = sin(S(0.5) * gamma);
  const int d = 3 - a - b;
  const S eps_ab = ((b - a + 3) % 3 == 1) ? S(1) : S(-1);
  // P = e_a e_b
  const S w = ca * cb;
  S x = S(0), y = S(0), z = S(0);
  add_component(a, sa * cb, x, y, z);
  add_component(b, ca * sb, x, y, z);
  add_component(d, eps_ab * sa * sb, x, y, z);
  // Q = P e_c: scalar w cγ − sγ v_c; vector cγ v + w sγ ê_c + sγ (v × ê_c).
  const S vc = c == 0 ? x : (c == 1 ? y : z);
  S qx = cg * x, qy = cg * y, qz = cg * z;
  add_component(c, w * sg, qx, qy, qz);
  if (c == 0) {  // v × ê_x = (0, v_z, −v_y)
    qy += sg * z;
    qz -= sg * y;
  } else if (c == 1) {  // v × ê_y = (−v_z, 0, v_x)
    qx -= sg * z;
    qz += sg * x;
  } else {  // v × ê_z = (v_y, −v_x, 0)
    qx += sg * y;
    qy -= sg * x;
  }
  return Quaternion<S>(w * cg - sg * vc, qx, qy, qz);
}

}  // namespace detail

/// Quaternion of Euler angles (angles in the order of the sequence's letters):
/// extrinsic "ijk" is e_k(c) e_j(b) e_i(a), intrinsic "IJK" e_i(a) e_j(b) e_k(c).
template <typename S>
EIGEN_STRONG_INLINE Quaternion<S> quaternion_from_euler(const EulerSequence& seq, const Vector3<S>& angles) {
  const auto& ax = seq.axes();
  if (seq.intrinsic()) return detail::product_of_elementary(ax[0], angles(0), ax[1], angles(1), ax[2], angles(2));
  return detail::product_of_elementary(ax[2], angles(2), ax[1], angles(1), ax[0], angles(0));
}

namespace detail {

/// The outer angles (first, third, extrinsic order) near the gimbal lock of
/// euler_from_unit_quaternion, from its (a, b, c, d) and middle angle: only
/// Σ ± Δ' is well conditioned there, and doubling the half angles would
/// double their errors. So the first angle comes from them, and the third
/// from the residual rotation q e_i(−first) e_j(−middle), which is
/// elementary about the third axis `last`: its error then compensates those
/// of the first two (Eigen's eulerAngles does the same on matrices).
template <typename S>
std::pair<S, S> euler_outer_near_lock(const Quaternion<S>& q, int i, int j, int last, S middle, S a, S b, S c, S d) {
  using std::atan2;
  const S half_sum = atan2(b, a), half_diff = atan2(d, c);
  const S first = wrap_angle(wrapped_sum(half_sum, -half_diff));
  const Quaternion<S> r = times_elementary(times_elementary(q, i, -first), j, -middle);
  const S rw = r.w(), rl = r.vec()(last);
  return {first, atan2(S(2) * rw * rl, rw * rw - rl * rl)};  // 2 atan2(rl, rw) in (−π, π]
}

/// The outer angles at the gimbal lock: only Σ (middle = 0) or Δ (middle =
/// π) is determined. The user's third angle is set to 0: that is the
/// extrinsic third for a lower-case sequence and the extrinsic first for an
/// upper-case one.
template <typename S>
std::pair<S, S> euler_outer_at_lock(bool intrinsic, bool lock_zero, S a, S b, S c, S d) {
  using std::atan2;
  const S sum = S(2) * atan2(b, a), diff = -S(2) * atan2(d, c);  // a + c, a − c
  if (!intrinsic) return {wrap_angle(lock_zero ? sum : diff), S(0)};
  return {S(0), wrap_angle(lock_zero ? sum : -diff)};
}

}  // namespace detail

/// Euler angles of a unit quaternion, in scipy's canonical ranges: first and
/// third in [−π, π], the middle one in [−π/2, π/2] (Tait–Bryan) or [0, π]
/// (proper Euler). At gimbal lock (middle angle within
/// Tolerances::gimbal_lock() of its singular value) the third angle is 0 and
/// the first carries the whole rotation about the locked axis.
///
/// Method of Bernardes & Viollet (2022, "Quaternion to Euler angles
/// conversion: a direct, general and computationally efficient method"): all
/// angles come from atan2 of quaternion components, so there is no loss of
/// accuracy near the singularities, unlike the asin of the matrix method.
template <typename S>
Vector3<S> euler_from_unit_quaternion(const Quaternion<S>& q, const EulerSequence& seq) {
  using std::atan2;
  // Work on the extrinsic form: intrinsic "IJK" (a, b, c) equals extrinsic
  // "kji" (c, b, a).
  const auto& written = seq.axes();
  const bool intrinsic = seq.intrinsic();
  const int i = intrinsic ? written[2] : written[0];
  const int j = written[1];
  const bool proper = written[0] == written[2];
  const int k = proper ? 3 - i - j : (intrinsic ? written[0] : written[2]);
  // Levi-Civita sign of (i, j, k).
  const S sign = ((j - i + 3) % 3 == 1) ? S(1) : S(-1);

  const S qw = q.w(), qi = q.vec()(i), qj = q.vec()(j), qk = q.vec()(k) * sign;
  // For a proper sequence (i, j, i): w = cos(b/2) cos Σ, q_i = cos(b/2) sin Σ,
  // q_j = sin(b/2) cos Δ, ε q_k = −sin(b/2) sin Δ, Σ = (a+c)/2, Δ = (a−c)/2.
  // A Tait–Bryan sequence is turned into that form by a fixed 90° rotation
  // about j, which shifts the middle angle by π/2.
  S a, b, c, d;
  if (proper) {
    a = qw, b = qi, c = qj, d = qk;
  } else {
    a = qw - qj, b = qi + qk, c = qj + qw, d = qk - qi;
  }
  // |a|, |b|, |c|, |d| ≤ √2, so the squares cannot overflow; when they
  // underflow, hab or hcd is below 1e-150 and only decides the gimbal lock
  // below, as the exact value would: no need for hypot's care (or its cost).
  using std::sqrt;
  const S hab = sqrt(a * a + b * b), hcd = sqrt(c * c + d * d);
  // Middle angle. Proper: 2 atan2(|(c,d)|, |(a,b)|). Tait–Bryan: that minus
  // π/2, computed directly as atan2(sin, cos) with sin = 2(w q_j − q_i q_k),
  // cos = |(a,b)| |(c,d)|, which keeps full absolute accuracy near 0.
  const S middle = proper ? S(2) * atan2(hcd, hab) : atan2(S(2) * (qw * qj - qi * qk), hab * hcd);

  // first/third in the extrinsic order (first = applied first).
  S first, third;
  bool third_is_final = false;  // else a Tait–Bryan third still needs the sign ε
  // Gimbal lock: the B-V middle angle 2 atan2(hcd, hab) is within `lock` of
  // 0 or π, i.e. tan of its half below lock/2.
  const S half_lock = S(0.5) * Tolerances<S>::gimbal_lock();
  const bool lock_zero = hcd <= half_lock * hab;
  const bool lock_pi = hab <= half_lock * hcd;
  if (!lock_zero && !lock_pi) {
    // first = Σ − Δ', third = Σ + Δ' with Σ = atan2(b, a), Δ' = atan2(d, c).
    if (S(4) * hab * hcd >= hab * hab + hcd * hcd) {
      // Well away from the lock (|sin| of the B-V middle angle ≥ 1/2): one
      // atan2 each, by atan2(y1,x1) ∓ atan2(y2,x2) = atan2(y1x2 ∓ x1y2, x1x2 ± y1y2),
      // already in (−π, π]: no rounding of a sum of two angles of size π.
      first = atan2(b * c - a * d, a * c + b * d);
      third = atan2(b * c + a * d, a * c - b * d);
    } else {
      std::tie(first, third) = detail::euler_outer_near_lock(q, i, j, proper ? i : k, middle, a, b, c, d);
      third_is_final = true;
    }
  } else {
    std::tie(first, third) = detail::euler_outer_at_lock(intrinsic, lock_zero, a, b, c, d);
  }
  // Each branch leaves both angles in [−π, π] (an atan2, or wrapped).
  if (!proper && !third_is_final) third *= sign;
  return intrinsic ? Vector3<S>(third, middle, first) : Vector3<S>(first, middle, third);
}

}  // namespace rotkit
