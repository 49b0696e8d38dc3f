#pragma once
// rotkit — the eigen-decomposition of a small symmetric matrix by cyclic
// Jacobi rotations (Golub & Van Loan, Matrix Computations, 4th ed., 8.5.2).
//
// For the 4 × 4 matrices of the quaternion methods (Horn's N in
// alignment.hpp, Σ w q qᵀ in means.hpp) and the 3 × 3 spread of a point set
// (absolute_orientation.hpp). Eigen's SelfAdjointEigenSolver does
// the same job by Householder tridiagonalisation and implicit QR, which for a
// fixed-size 4 × 4 matrix is the costliest template of a translation unit to
// compile (about 8 s with GCC at -O2, per scalar type); these few loops cost
// a fraction of a second. Jacobi is at least as accurate: each rotation is
// orthogonal to working precision, and it stops when every off-diagonal
// entry is negligible against the matrix's norm.

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <utility>

namespace rotkit {
namespace detail {

template <typename S, int N>
struct SymmetricEigen {
  Eigen::Matrix<S, N, 1> values;   // ascending
  Eigen::Matrix<S, N, N> vectors;  // column k: the unit eigenvector of values(k)
};

/// Sweeps at most: convergence is quadratic, and a 4 × 4 matrix needs 4 to 6
/// in double; the bound only stops non-finite input.
constexpr int kMaxJacobiSweeps = 32;

/// Eigenvalues (ascending) and orthonormal eigenvectors of the symmetric
/// matrix `input` (only its lower triangle is read), of any finite scale.
/// Non-finite input gives NaN throughout.
template <typename S, int N>
SymmetricEigen<S, N> symmetric_eigen(const Eigen::Matrix<S, N, N>& input) {
  using std::abs;
  using std::sqrt;
  using std::frexp;
  using std::ldexp;
  Eigen::Matrix<S, N, N> a = input.template selfadjointView<Eigen::Lower>();
  Eigen::Matrix<S, N, N> v = Eigen::Matrix<S, N, N>::Identity();
  if (!a.allFinite()) {
    return {Eigen::Matrix<S, N, 1>::Constant(std::numeric_limits<S>::quiet_NaN()),
            Eigen::Matrix<S, N, N>::Constant(std::numeric_limits<S>::quiet_NaN())};
  }
  // Scaled by a power of two (exactly) to a largest entry in [0.5, 1), so
  // that neither the squares below underflow nor overflow.
  int exponent = 0;
  const S largest = a.cwiseAbs().maxCoeff();
  if (largest > 0) {
    frexp(largest, &exponent);
    for (int c = 0; c < N; ++c) {
      for (int r = 0; r < N; ++r) a(r, c) = ldexp(a(r, c), -exponent);
    }
  }
  // Stop when the off-diagonal part is below ε of the whole (rotations keep
  // the Frobenius norm): the eigenvalues are then exact to working precision.
  const S norm2 = a.squaredNorm();
  const S eps = std::numeric_limits<S>::epsilon();
  for (int sweep = 0; sweep < kMaxJacobiSweeps; ++sweep) {
    S off2 = 0;
    for (int q = 1; q < N; ++q) {
      for (int p = 0; p < q; ++p) off2 += 2 * a(p, q) * a(p, q);
    }
    if (!(off2 > eps * eps * norm2)) break;
    for (int q = 1; q < N; ++q) {
      for (int p = 0; p < q; ++p) {
        const S apq = a(p, q);
        if (2 * apq * apq * S(N * (N - 1) / 2) <= eps * eps * norm2) continue;  // negligible already
        // The rotation J that zeroes a(p, q): t = tan θ the smaller root of
        // t² + 2τt − 1 = 0, τ = (a_qq − a_pp)/(2 a_pq); for huge τ, t = 1/(2τ).
        const S tau = (a(q, q) - a(p, p)) / (2 * apq);
        const S root = abs(tau) < S(1) / eps ? sqrt(1 + tau * tau) : abs(tau);
        const S t = (tau >= 0 ? S(1) : S(-1)) / (abs(tau) + root);
        const S c = 1 / sqrt(1 + t * t), s = t * c;
        // a ← Jᵀ a J on the symmetric matrix: the diagonal pair by
        // Rutishauser's update (a_pq becomes exactly 0), the other rows once
        a(p, p) -= t * apq;
        a(q, q) += t * apq;
        a(p, q) = a(q, p) = 0;
        for (int k = 0; k < N; ++k) {
          if (k == p || k == q) continue;
          const S akp = a(k, p), akq = a(k, q);
          a(k, p) = a(p, k) = c * akp - s * akq;
          a(k, q) = a(q, k) = s * akp + c * akq;
        }
        for (int k = 0; k < N; ++k) {  // v ← v J
          const S vkp = v(k, p), vkq = v(k, q);
          v(k, p) = c * vkp - s * vkq;
          v(k, q) = s * vkp + c * vkq;
        }
      }
    }
  }
  // Ascending order, by selection (N is tiny).
  SymmetricEigen<S, N> out{a.diagonal(), v};
  for (int i = 0; i < N; ++i) out.values(i) = ldexp(out.values(i), exponent);
  for (int i = 0; i < N - 1; ++i) {
    int smallest = i;
    for (int j = i + 1; j < N; ++j) {
      if (out.values(j) < out.values(smallest)) smallest = j;
    }
    if (smallest != i) {
      std::swap(out.values(i), out.values(smallest));
      out.vectors.col(i).swap(out.vectors.col(smallest));
    }
  }
  return out;
}

}  // namespace detail
}  // namespace rotkit
