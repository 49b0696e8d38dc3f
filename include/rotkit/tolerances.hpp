#pragma once
// rotkit — every numerical threshold of the library, per scalar type.
//
// Algorithms never hard-code a number like 1e-10: they ask Tolerances<S>, so
// float and double each get thresholds scaled to their precision, and each
// threshold is explained once, here.

#include <cmath>
#include <limits>
#include <type_traits>

namespace rotkit {

template <typename S>
struct Tolerances {
  static_assert(std::is_floating_point<S>::value,
                "rotkit: the scalar type must be a floating-point type (float or double)");

  /// Machine epsilon of S.
  static constexpr S epsilon() { return std::numeric_limits<S>::epsilon(); }

  /// Rotation::from_matrix accepts M when the sum of the absolute deviations
  /// of its columns from a right-handed orthonormal frame,
  /// ||c0|² − 1| + ||c1|² − 1| + |c0·c1| + Σ|c0 × c1 − c2|, is at most this
  /// (√ε: 1.5e-8 for double, 3.5e-4 for float). A rotation computed in
  /// S through thousands of products stays far inside; a matrix read from a
  /// file with 6 digits, or a noisy estimate, does not and must go through
  /// orthonormalize() first.
  static S matrix_orthonormality() {
    using std::sqrt;
    return sqrt(epsilon());
  }

  /// Squared angle (rad²) below which the exp/log maps use their Taylor series.
  /// At θ² < √ε the first omitted term (θ⁴/384 for cos(θ/2), θ⁴/5 for atan)
  /// is below ε/2, so the series is exact to working precision, and it avoids
  /// the 0/0 of sin(θ/2)/θ and the underflow of θ² for tiny vectors.
  static S series_threshold() {
    using std::sqrt;
    return sqrt(epsilon());
  }

  /// Euler angles: the middle angle is taken as exactly singular (gimbal lock)
  /// when it is within this many radians of 0 or π (proper) or ±π/2
  /// (Tait–Bryan). Then only the sum or the difference of the outer angles is
  /// determined and the third angle is set to 0. The band is a few ulps wide:
  /// forcing the third angle to 0 there moves the rotation by at most about this
  /// angle, which keeps Euler round trips exact to working precision.
  static constexpr S gimbal_lock() { return S(8) * epsilon(); }

  /// Default angle tolerance (rad) of Rotation::is_approx (Eigen's
  /// dummy_precision: 1e-12 for double, 1e-5 for float).
  static constexpr S default_angle() {
    return std::is_same<S, float>::value ? S(1e-5) : S(1e-12);
  }

  /// Relative size of the smallest eigenvalue of a 3×3 normal matrix below
  /// which an estimation problem is declared degenerate (its solution would be
  /// determined by rounding errors alone).
  static constexpr S degenerate_relative() { return S(64) * epsilon(); }
};

}  // namespace rotkit
