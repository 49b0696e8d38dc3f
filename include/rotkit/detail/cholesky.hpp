#pragma once
// rotkit::detail — the Cholesky solution and inverse of a small symmetric
// positive-definite system: the normal equations of legoland's Gauss–Newton
// steps (3×3 and 4×4), of the Cayley steps of align_directions (3×3) and of
// align_points' covariance (7×7).
//
// Written out rather than Eigen's LDLT: LDLT's pivoting and expression
// machinery made it the costliest template a translation unit instantiated
// (about a second of GCC's time per size), for systems that are positive
// definite by construction (Σ Jᵀ W J) or else rejected.

#include <Eigen/Core>

#include <cmath>

namespace rotkit {
namespace detail {

/// The lower-triangular L with a = L Lᵀ, for symmetric a (its lower
/// triangle is read). Returns false when a pivot d_j (the diagonal of the
/// LDLᵀ form, d_j = L_jj²) is not above min_pivot or not finite: a is then
/// not positive definite, or not beyond min_pivot.
template <typename S, int N>
bool cholesky_factor(const Eigen::Matrix<S, N, N>& a, S (&l)[N][N], S min_pivot) {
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
  return true;
}

/// x with L Lᵀ x = b, by forward and back substitution.
template <typename S, int N, typename B, typename X>
void cholesky_substitute(const S (&l)[N][N], const B& b, X& x) {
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
}

/// Solves a x = b for symmetric a by a = L Lᵀ. Returns false, leaving x
/// alone, when a is not positive definite beyond min_pivot (cholesky_factor).
template <typename S, int N>
bool cholesky_solve(const Eigen::Matrix<S, N, N>& a, const Eigen::Matrix<S, N, 1>& b, Eigen::Matrix<S, N, 1>& x,
                    S min_pivot = S(0)) {
  S l[N][N] = {};
  if (!cholesky_factor(a, l, min_pivot)) return false;
  cholesky_substitute(l, b, x);
  return true;
}

/// a⁻¹ for symmetric a by a = L Lᵀ, one column at a time. Returns false,
/// leaving `inverse` alone, when a is not positive definite beyond min_pivot.
template <typename S, int N>
bool cholesky_inverse(const Eigen::Matrix<S, N, N>& a, Eigen::Matrix<S, N, N>& inverse, S min_pivot = S(0)) {
  S l[N][N] = {};
  if (!cholesky_factor(a, l, min_pivot)) return false;
  for (int c = 0; c < N; ++c) {
    auto column = inverse.col(c);
    cholesky_substitute(l, Eigen::Matrix<S, N, 1>::Unit(c), column);
  }
  return true;
}

}  // namespace detail
}  // namespace rotkit
