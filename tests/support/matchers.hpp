#pragma once
// Catch2 matchers for rotations: sign-aware for quaternions (q and −q are the
// same rotation) and π-aware for rotation vectors (v and v − 2π v/|v| are the
// same rotation, which matters at |v| ≈ π).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <sstream>
#include <string>

#include "rotkit/constants.hpp"
#include "rotkit/rotation.hpp"
#include "support/catch.hpp"

namespace rotkit_test {

template <typename Derived>
std::string show(const Eigen::DenseBase<Derived>& m) {
  std::ostringstream out;
  out.precision(17);
  out << "[";
  for (Eigen::Index i = 0; i < m.size(); ++i) out << (i ? ", " : "") << m.derived().coeff(i);
  out << "]";
  return out.str();
}

/// Rotation within `tol` rad of the expected rotation (angle of a⁻¹ b).
template <typename S>
class RotationNear : public Catch::MatcherBase<rotkit::Rotation<S>> {
 public:
  RotationNear(const rotkit::Rotation<S>& expected, double tol) : expected_(expected), tol_(tol) {}
  bool match(const rotkit::Rotation<S>& r) const override {
    return static_cast<double>(r.angle_to(expected_)) <= tol_;
  }
  std::string describe() const override {
    std::ostringstream out;
    out << "is within " << tol_ << " rad of the rotation with quaternion " << show(expected_.as_wxyz());
    return out.str();
  }

 private:
  rotkit::Rotation<S> expected_;
  double tol_;
};

/// Quaternion within `tol` (Euclidean, on the unit sphere) of ±expected.
template <typename S>
class QuaternionNear : public Catch::MatcherBase<Eigen::Quaternion<S>> {
 public:
  QuaternionNear(const Eigen::Quaternion<S>& expected, double tol) : expected_(expected), tol_(tol) {}
  bool match(const Eigen::Quaternion<S>& q) const override {
    const double plus = static_cast<double>((q.coeffs() - expected_.coeffs()).norm());
    const double minus = static_cast<double>((q.coeffs() + expected_.coeffs()).norm());
    return std::min(plus, minus) <= tol_;
  }
  std::string describe() const override {
    std::ostringstream out;
    out << "is within " << tol_ << " of ±(w,x,y,z) = "
        << show(Eigen::Matrix<S, 4, 1>(expected_.w(), expected_.x(), expected_.y(), expected_.z()));
    return out.str();
  }

 private:
  Eigen::Quaternion<S> expected_;
  double tol_;
};

/// Rotation vector within `tol` of the expected one or of its equivalent
/// v − 2π v/|v| (the other representation of the same rotation near |v| = π).
template <typename S>
class RotationVectorNear : public Catch::MatcherBase<Eigen::Matrix<S, 3, 1>> {
 public:
  RotationVectorNear(const Eigen::Matrix<S, 3, 1>& expected, double tol) : expected_(expected), tol_(tol) {}
  bool match(const Eigen::Matrix<S, 3, 1>& v) const override {
    using V = Eigen::Vector3d;
    const V e = expected_.template cast<double>(), got = v.template cast<double>();
    double best = (got - e).norm();
    const double n = e.norm();
    if (n > 0) {
      const V twin = e - (2 * rotkit::kPi / n) * e;
      best = std::min(best, (got - twin).norm());
    }
    return best <= tol_;
  }
  std::string describe() const override {
    std::ostringstream out;
    out << "is within " << tol_ << " of the rotation vector " << show(expected_) << " (or its twin at |v| = π)";
    return out.str();
  }

 private:
  Eigen::Matrix<S, 3, 1> expected_;
  double tol_;
};

/// Matrix within `tol` in the Frobenius norm.
template <typename Derived>
class MatrixNear : public Catch::MatcherBase<Derived> {
 public:
  MatrixNear(const Derived& expected, double tol) : expected_(expected), tol_(tol) {}
  bool match(const Derived& m) const override {
    return static_cast<double>((m - expected_).norm()) <= tol_;
  }
  std::string describe() const override {
    std::ostringstream out;
    out << "is within " << tol_ << " (Frobenius) of " << show(expected_);
    return out.str();
  }

 private:
  Derived expected_;
  double tol_;
};

template <typename Derived>
MatrixNear<Derived> IsMatrixNear(const Derived& expected, double tol) {
  return MatrixNear<Derived>(expected, tol);
}
template <typename S>
RotationNear<S> IsRotationNear(const rotkit::Rotation<S>& expected, double tol) {
  return RotationNear<S>(expected, tol);
}
template <typename S>
QuaternionNear<S> IsQuaternionNear(const Eigen::Quaternion<S>& expected, double tol) {
  return QuaternionNear<S>(expected, tol);
}
template <typename S>
RotationVectorNear<S> IsRotationVectorNear(const Eigen::Matrix<S, 3, 1>& expected, double tol) {
  return RotationVectorNear<S>(expected, tol);
}

}  // namespace rotkit_test
