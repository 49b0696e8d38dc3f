#pragma once
// rotkit::detail — the Cholesky solution of a small symmetric positive-definite
// system, the normal equations of legoland's Gauss–Newton steps (3×3 and 4×4).
//
// Written out rather than Eigen's LDLT: LDLT's pivoting and expression
// machinery made it the costliest template a legoland translation unit
// instantiated (about a second of GCC's time per size), for systems that are
// positive definite by construction (Σ Jᵀ W J) or else rejected.

#include <Eigen/Core>

#include <cmath>

namespace rotkit {
namespace detail {

/// Solves a x = b for symmetric a (its lower triangle is read) by
/// a = L Lᵀ. Returns false, leaving x alone, when a pivot d_j (the diagonal
/// of the LDLᵀ form, d_j = L_jj²) is not above min_pivot or not finite:
/// a is then not positive definite, or not beyond min_pivot.
template <typename S, int N>
bool cholesky_solve(const Eigen::Matrix<S, N, N>& a, const Eigen::Matrix<S, N, 1>& b, Eigen::Matrix<S, N, 1>& x,
                    S min_pivot = S(0)) {
  S l[N][N] = {};
  for (int j = 0; j < N; ++j) {
    S d = a(j, j);
    for (int k = 0; k < j; ++k) d -= l[j][k] * l[j][k];
    if (!(d > min_pivot) || !std::isfinite(d)) return false;
    l[j][j] = std::sqrt(d);
    for (int i = j + 1; i < N; ++i) {
      S s = a(i, j);
      for (int k = 0; k < j; ++k) s -= l[i][k] * l[j][k];
      l[i][j] = s / l[j][j];
    }
  }
  S y[N];
  for (int i = 0; i < N; ++i) {  // L y = b
    S s = b(i);
    for (int k = 0; k < i; ++k) s -= l[i][k] * y[k];
    y[i] = s / l[i][i];
  }
  for (int i = N - 1; i >= 0; --i) {  // Lᵀ x = y
    S s = y[i];
    for (int k = i + 1; k < N; ++k) s -= l[k][i] * x(k);
    x(i) = s / l[i][i];
  }
  return true;
}

}  // namespace detail
}  // namespace rotkit
