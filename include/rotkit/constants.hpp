#pragma once
// rotkit — mathematical constants, written once.

namespace rotkit {

/// π to the precision of S.
template <typename S>
constexpr S pi() {
  return static_cast<S>(3.141592653589793238462643383279502884L);
}

/// One degree in radians, π/180, to the precision of S.
template <typename S>
constexpr S degree() {
  return static_cast<S>(3.141592653589793238462643383279502884L / 180);
}

/// The double values, for the many places that need no other scalar.
inline constexpr double kPi = pi<double>();
inline constexpr double kDegree = degree<double>();

}  // namespace rotkit
