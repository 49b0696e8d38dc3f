#pragma once
// rotkit — mathematical constants, written once.

namespace rotkit {

/// π to the precision of S.
template <typename S>
constexpr S pi() {
  return static_cast<S>(3.141592653589793238462643383279502884L);
}

}  // namespace rotkit
