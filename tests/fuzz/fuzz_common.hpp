#pragma once
// Shared pieces of the libFuzzer targets: reading the fuzzer's bytes as
// numbers, and the property every call must have — either a finite, valid
// rotation (orthonormal to 1e-12, det +1) with a finite covariance, or a
// reported failure (rotkit::invalid_input or a status). A violation aborts
// with a message, which libFuzzer records as a finding.

#include <rotkit/constants.hpp>
#include <rotkit/rotation.hpp>

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace rotkit_fuzz {

/// The fuzzer's input as a stream of values; past the end everything is 0.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  std::size_t left() const { return size_ - pos_; }

  std::uint8_t byte() { return pos_ < size_ ? data_[pos_++] : 0; }

  /// Any double: NaN, ±inf, subnormals, 1e308 all come out of raw bytes.
  double raw_double() {
    std::uint64_t bits = 0;
    for (int k = 0; k < 8; ++k) bits |= std::uint64_t(byte()) << (8 * k);
    double v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }

  /// A double that is mostly ordinary: one selector byte picks a raw double
  /// (any bit pattern) or a small signed number at one of several scales.
  double number() {
    const std::uint8_t kind = byte();
    if (kind < 48) return raw_double();
    const std::uint16_t low = byte();
    const std::uint16_t high = byte();
    const double unit = double(std::int16_t(std::uint16_t(low | (high << 8)))) / 32768.0;
    static const double scales[] = {1.0, 1e-8, 1e-300, 1e6, 1e12, 1e300, rotkit::kPi, 1e-3};
    return unit * scales[kind % 8];
  }

  /// N numbers, read in order. (Vector3d(number(), number(), number()) would
  /// read them in an order the compiler chooses: GCC right to left, clang
  /// left to right, so an input would decode differently under each.)
  template <int N>
  Eigen::Matrix<double, N, 1> numbers() {
    Eigen::Matrix<double, N, 1> v;
    for (int k = 0; k < N; ++k) v(k) = number();
    return v;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

[[noreturn]] inline void finding(const char* what) {
  std::fprintf(stderr, "rotkit fuzz finding: %s\n", what);
  std::abort();
}

template <typename Derived>
void require_finite(const Eigen::MatrixBase<Derived>& m, const char* what) {
  if (!m.allFinite()) finding(what);
}

/// Orthonormal to 1e-12, det +1 (for double; 1e-5 for float).
template <typename S>
void require_valid(const rotkit::Rotation<S>& r, const char* what) {
  const auto m = r.as_matrix();
  require_finite(m, what);
  const double tol = sizeof(S) == sizeof(double) ? 1e-12 : 1e-5;
  const double off = (m.transpose() * m - rotkit::Matrix3<S>::Identity()).template cast<double>().cwiseAbs().maxCoeff();
  const double det_off = std::abs(double(m.determinant()) - 1.0);
  if (!(off <= tol) || !(det_off <= tol)) {
    const auto q = r.as_wxyz();
    std::fprintf(stderr, "|RtR - I| = %.3g, |det - 1| = %.3g, q = (%.17g, %.17g, %.17g, %.17g)\n", off, det_off,
                 double(q(0)), double(q(1)), double(q(2)), double(q(3)));
    finding(what);
  }
}

}  // namespace rotkit_fuzz
