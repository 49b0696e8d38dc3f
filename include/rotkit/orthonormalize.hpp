#pragma once
// rotkit — the rotation closest to a matrix (Förstner 1999, sec. 3.1, eq. 15,
// with the determinant fix of docs/paper.md, erratum 2).

#include <Eigen/Core>
#include <Eigen/SVD>

#include <sstream>

#include "rotkit/detail/checks.hpp"
#include "rotkit/detail/estimation.hpp"
#include "rotkit/rotation.hpp"
#include "rotkit/tolerances.hpp"

namespace rotkit {

/// The rotation closest to A in the Frobenius norm, eq. 15 with the
/// determinant fix of docs/paper.md, erratum 2 (Umeyama 1991):
/// R = U diag(1, 1, det(U Vᵀ)) Vᵀ for A = U Σ Vᵀ. A reflection or a noisy
/// matrix gives a proper rotation, never det −1. Throws for non-finite A and
/// for rank < 2 (then the closest rotation is not unique). When σ2 = σ3 and
/// det A < 0 the minimiser is not unique either; one of them is returned.
template <typename S>
Rotation<S> orthonormalize(const Matrix3<S>& a) {
  const char* where = "orthonormalize";
  detail::require_finite(a, where, "matrix");
  const Eigen::JacobiSVD<Matrix3<S>> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vector3<S> sv = svd.singularValues();
  if (!(sv(1) > Tolerances<S>::degenerate_relative() * sv(0))) {
    std::ostringstream out;
    out << "the matrix has rank < 2 (singular values " << sv.transpose()
        << "): its closest rotation is not unique";
    detail::fail(where, out.str());
  }
  return detail::rotation_from_orthonormal<S>(detail::closest_rotation_matrix(svd));
}

}  // namespace rotkit
