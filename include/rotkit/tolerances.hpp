#pragma once
// rotkit — every numerical threshold of the core, per scalar type (legoland's
// are rotkit::legoland::Tolerances, in rotkit/legoland/tolerances.hpp).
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

  /// "Unit to working precision", for an axis or a direction: a vector
  /// whose squared norm is within this (4ε) of 1 is used as is. Normalising
  /// a vector in S and summing its squares again rounds to within about 2ε
  /// of 1, so a normalised vector always passes, and keeping it saves a
  /// division that would move it by at most 2ε (relative) anyway.
  static constexpr S unit_squared_norm() { return S(4) * epsilon(); }

  /// The same for a quaternion, tighter (2ε): a rotation's matrix is
  /// quadratic in q, so |q|² = 1 + δ scales it by 1 + δ and its determinant
  /// by 1 + 3δ; with δ ≤ 2ε the determinant stays within the 16ε the tests
  /// demand, with 4ε it would not (tested: orthonormalize's determinant).
  static constexpr S unit_quaternion_squared_norm() { return S(2) * epsilon(); }

  /// A matrix whose orthonormality deviation (see matrix_orthonormality) is
  /// at most this (32ε) is a rotation to rounding: its quaternion comes out
  /// unit to working precision and needs no renormalising.
  static constexpr S matrix_orthonormal_to_rounding() { return S(32) * epsilon(); }

  /// An iteration on rotations has converged when its step is at most this
  /// angle (4ε rad): a smaller step no longer changes the rotation's matrix.
  static constexpr S converged_step() { return S(4) * epsilon(); }

  /// The L1 median's Weiszfeld iteration converges linearly; it stops at a
  /// step of 1e-4 √ε (1.5e-12 rad in double), far below the statistical
  /// precision of any median.
  static S weiszfeld_step() {
    using std::sqrt;
    return S(1e-4) * sqrt(epsilon());
  }

  /// Rotations within this angle (1000ε rad) of the L1 median's current
  /// estimate are skipped in its step: their direction log(R⁻¹ R_i)/θ is
  /// rounding noise.
  static constexpr S coincident_angle() { return S(1000) * epsilon(); }

  /// A cost that rose by at most this fraction (64ε) of itself did not rise:
  /// that is the rounding of a sum of many squared angles.
  static constexpr S cost_rounding() { return S(64) * epsilon(); }

  /// A step-halving line search gives up below this fraction of the full
  /// step (1e-4, after 14 halvings): the direction is then no descent.
  static constexpr S min_step_fraction() { return S(1e-4); }

  /// A weighted sum of squared unit-vector residuals Σ w |r|² computed as
  /// 2 Σw − 2 tr(R Hᵀ) cancels; below this fraction (1024ε) of Σw the
  /// difference is rounding, and the residuals are summed one by one.
  static constexpr S residual_cancellation() { return S(1024) * epsilon(); }

  /// Two rotations closer than this angle (1e-3 rad) are the same element
  /// when a finite group is built from its quaternions (the closest distinct
  /// elements of T, O and I are 72° apart).
  static constexpr S same_group_element() { return S(1e-3); }
};

}  // namespace rotkit
