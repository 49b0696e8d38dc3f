#pragma once
// Test support for the estimators' tests: seeded draws of rotations and
// directions, the left error and its NEES, and a long-double check of R a = b.

#include <rotkit/alignment.hpp>
#include <rotkit/rotation.hpp>

#include <Eigen/Geometry>

#include <random>

#include "synthetic/draws.hpp"
#include "support/reference.hpp"

namespace rotkit_test {
namespace estimation {

using rotkit::AlignMethod;
using rotkit::Rotation;

/// exp of an isotropic Gaussian rotation vector with `sigma_axis` per axis.
template <typename S>
Rotation<S> random_small(std::mt19937_64& rng, double sigma_axis) {
  std::normal_distribution<double> g(0, sigma_axis);
  return Rotation<S>::from_rotation_vector(rotkit_synthetic::draw<3, S>(g, rng));
}

template <typename S>
rotkit::Matrix3X<S> random_directions(std::mt19937_64& rng, int n) {
  std::normal_distribution<double> g;
  rotkit::Matrix3X<S> x(3, n);
  for (int i = 0; i < n; ++i) x.col(i) = rotkit_synthetic::draw<3, S>(g, rng).normalized();
  return x;
}

/// N(R x_i + noise), isotropic noise of `sigma` per component.
template <typename S>
rotkit::Matrix3X<S> rotate_noisy(std::mt19937_64& rng, const Rotation<S>& r, const rotkit::Matrix3X<S>& x,
                                 double sigma) {
  std::normal_distribution<double> g(0, sigma);
  rotkit::Matrix3X<S> y(3, x.cols());
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    y.col(i) = (r * Eigen::Matrix<S, 3, 1>(x.col(i)) + rotkit_synthetic::draw<3, S>(g, rng)).normalized();
  }
  return y;
}

/// δ with a = exp([δ]×) b.
template <typename S>
Eigen::Matrix<S, 3, 1> left_error(const Rotation<S>& a, const Rotation<S>& b) {
  return (a * b.inverse()).as_rotation_vector();
}

template <typename S>
double nees(const Rotation<S>& truth, const Rotation<S>& estimate, const Eigen::Matrix<S, 3, 3>& cov) {
  const Eigen::Vector3d d = left_error(truth, estimate).template cast<double>();
  return d.dot(cov.template cast<double>().ldlt().solve(d));
}

/// |R a − b̂| with the action of R's quaternion evaluated in long double, so
/// that the rounding of a double-precision R a does not blur how exact R is.
template <typename S>
double exact_miss(const Rotation<S>& r, const Eigen::Matrix<S, 3, 1>& a, const Eigen::Matrix<S, 3, 1>& b) {
  const Eigen::Quaternion<S>& q = r.quaternion();
  const LD w = LD(q.w());
  const Vec3L u(LD(q.x()), LD(q.y()), LD(q.z()));
  const Vec3L v = a.template cast<LD>();
  const Vec3L t = 2 * u.cross(v);
  const Vec3L ra = (v + w * t + u.cross(t)) / (w * w + u.squaredNorm());
  const Vec3L bl = b.template cast<LD>();
  return double((ra - bl / bl.norm()).norm());
}

inline const AlignMethod kMethods[] = {AlignMethod::svd, AlignMethod::quaternion, AlignMethod::cayley};
inline const char* name(AlignMethod m) {
  return m == AlignMethod::svd ? "svd" : m == AlignMethod::quaternion ? "quaternion" : "cayley";
}

}  // namespace estimation
}  // namespace rotkit_test
