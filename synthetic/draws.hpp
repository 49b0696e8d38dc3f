#pragma once
// Seeded random vectors drawn in a fixed order.
//
// The order in which a call's arguments are evaluated is unspecified: GCC
// evaluates Eigen::Vector3d(g(rng), g(rng), g(rng)) right to left, clang
// left to right, so the same seed gives different vectors, scenes and test
// verdicts under the two compilers. draw() takes one component per
// statement, so a seed means the same data everywhere.

#include <rotkit/rotation.hpp>

#include <Eigen/Core>

#include <random>

namespace rotkit_synthetic {

/// N independent draws from `dist` in index order, as a column vector of S.
template <int N, typename S = double, typename Dist, typename Rng>
Eigen::Matrix<S, N, 1> draw(Dist& dist, Rng& rng) {
  Eigen::Matrix<S, N, 1> v;
  for (int i = 0; i < N; ++i) v(i) = static_cast<S>(dist(rng));
  return v;
}

/// A uniformly distributed random rotation (a normalised Gaussian quaternion).
inline rotkit::Rotationd random_rotation(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  const Eigen::Vector4d q = draw<4>(g, rng);
  return rotkit::Rotationd::from_quaternion(q(0), q(1), q(2), q(3));
}

}  // namespace rotkit_synthetic
