#pragma once
// rotkit::legoland — legoland's numerical thresholds, per scalar type, each
// with its reason (the core's are rotkit::Tolerances in rotkit/tolerances.hpp;
// the statistical ones are options: RefinementOptions).
//
// Each threshold is a fixed value chosen for double, and never below a
// multiple of S's epsilon, so that float gets one it can reach (a step of
// 1e-13 rad is below float's rounding of a unit vector, 6e-8).

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

namespace rotkit {
namespace legoland {

template <typename S = double>
struct Tolerances {
  static_assert(std::is_floating_point<S>::value,
                "rotkit::legoland: the scalar type must be a floating-point type (float or double)");

  /// Machine epsilon of S.
  static constexpr S epsilon() { return std::numeric_limits<S>::epsilon(); }

  /// Two unit directions whose cross product is shorter than this (1e-9,
  /// at least 1000 ε) are the same (or opposite) direction: three vanishing
  /// points that give them span no frame.
  static constexpr S parallel_directions() { return std::max(S(1e-9), 1000 * epsilon()); }
  /// A homogeneous point whose w is below this fraction of its scale (1e-12,
  /// at least 100 ε) is at infinity: its image position would be rounding.
  static constexpr S at_infinity_relative() { return std::max(S(1e-12), 100 * epsilon()); }
  /// A normal matrix whose smallest pivot (or determinant, per dimension) is
  /// below this fraction of its trace (1e-12, at least 100 ε) is singular:
  /// the frame is not fixed.
  static constexpr S singular_relative() { return std::max(S(1e-12), 100 * epsilon()); }
  /// Gauss–Newton on a frame stops at a step of this (rad): 1e-13, far below
  /// the 1e-3 rad precision of an image's rotation; at least 100 ε (1.2e-5
  /// rad for float), which a float iteration can reach.
  static constexpr S gauss_newton_step() { return std::max(S(1e-13), 100 * epsilon()); }
  /// A unit direction whose |z| is below this (1e-9, at least 1000 ε) is
  /// parallel to the image plane: its vanishing point is at infinity and
  /// does not move with c (self-calibration counts it as not finite).
  static constexpr S finite_vanishing_point() { return std::max(S(1e-9), 1000 * epsilon()); }
  /// An image line (a, b, c) with a² + b² = 1 whose |b| is below this
  /// (1e-12, at least 100 ε) is vertical: its height at a column would be
  /// rounding noise.
  static constexpr S vertical_line() { return std::max(S(1e-12), 100 * epsilon()); }
  /// A great circle of S³ whose points all have |w| below vertical_line()'s
  /// value (ρ² below this square) lies at infinity in the gnomonic
  /// coordinates u = v/w: it draws nothing into a bounded accumulator.
  static constexpr S circle_at_infinity2() { return vertical_line() * vertical_line(); }
  /// The step of the central differences that propagate a covariance
  /// through a smooth map of rotations and c (rad, or relative): truncation
  /// (h²) and rounding (ε/h) balance near ε^(1/3); 1e-6 for double (an error
  /// of ~1e-12 either way), a tenth of ε^(1/3) for float (5e-4).
  static S central_difference_step() {
    using std::cbrt;
    return std::max(S(1e-6), cbrt(epsilon()) / 10);
  }
};

}  // namespace legoland
}  // namespace rotkit
