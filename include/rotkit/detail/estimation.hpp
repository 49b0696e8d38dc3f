#pragma once
// What the estimators share (rotkit/orthonormalize.hpp, means.hpp,
// alignment.hpp, absolute_orientation.hpp): the dynamic-size types of their
// inputs, the checked weights, and the closest rotation from an SVD with
// the determinant fix (docs/paper.md, erratum 2; Umeyama 1991), written once.

#include <Eigen/Core>
#include <Eigen/SVD>

#include <cmath>
#include <sstream>

#include "rotkit/detail/checks.hpp"
#include "rotkit/representations.hpp"
#include "rotkit/rotation.hpp"

namespace rotkit {

template <typename S>
using VectorX = Eigen::Matrix<S, Eigen::Dynamic, 1>;
template <typename S>
using Matrix3X = Eigen::Matrix<S, 3, Eigen::Dynamic>;

namespace detail {

/// The rotation of a matrix that is orthonormal up to the rounding of the
/// computation that produced it (an SVD): Shepperd's quaternion, normalised.
template <typename S>
Rotation<S> rotation_from_orthonormal(const Matrix3<S>& m) {
  return Rotation<S>::from_quaternion(quaternion_from_rotation_matrix(m));
}

/// The signs D = diag(1, 1, det(U Vᵀ)) that make U D Vᵀ a rotation for the
/// SVD A = U Σ Vᵀ: the closest rotation to A (Umeyama 1991; docs/paper.md,
/// erratum 2: U Vᵀ alone can be a reflection).
template <typename S>
Vector3<S> reflection_fix(const Eigen::JacobiSVD<Matrix3<S>>& svd) {
  Vector3<S> d = Vector3<S>::Ones();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < S(0)) d(2) = S(-1);
  return d;
}

/// U D Vᵀ with D = reflection_fix(svd): the rotation matrix closest to A.
template <typename S>
Matrix3<S> closest_rotation_matrix(const Eigen::JacobiSVD<Matrix3<S>>& svd) {
  return svd.matrixU() * reflection_fix(svd).asDiagonal() * svd.matrixV().transpose();
}

template <typename S>
VectorX<S> checked_weights(const VectorX<S>& weights, Eigen::Index n, const char* where) {
  if (weights.size() == 0) return VectorX<S>::Ones(n);
  if (weights.size() != n) {
    std::ostringstream out;
    out << "got " << weights.size() << " weights for " << n << " observations";
    fail(where, out.str());
  }
  S total = S(0);
  for (Eigen::Index i = 0; i < n; ++i) {
    const S w = weights(i);
    if (!(w >= S(0)) || !std::isfinite(w)) {
      std::ostringstream out;
      out << "weight " << i << " is " << w << "; weights must be finite and non-negative";
      fail(where, out.str());
    }
    total += w;
  }
  if (!(total > S(0))) fail(where, "the weights sum to zero");
  if (!std::isfinite(total)) fail(where, "the weights' sum overflows; scale them down (only their ratios matter)");
  return weights;
}

template <typename S>
Eigen::Index count_positive(const VectorX<S>& w) {
  return (w.array() > S(0)).count();
}

}  // namespace detail
}  // namespace rotkit
