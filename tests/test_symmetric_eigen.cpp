// The Jacobi eigen-decomposition of small symmetric matrices
// (rotkit/detail/symmetric_eigen.hpp) that the quaternion methods use:
// A V = V Λ and Vᵀ V = I to working precision, ascending eigenvalues, over
// seeded random matrices of every conditioning, and the edge cases (zero,
// diagonal, repeated eigenvalues, rank one, extreme scales, non-finite).

#include <rotkit/detail/symmetric_eigen.hpp>

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <random>

#include "support/catch.hpp"
#include "synthetic/draws.hpp"

using rotkit::detail::symmetric_eigen;

namespace {

/// max |A V − V Λ| / |A| and max |Vᵀ V − I| in units of ε, and whether the
/// eigenvalues ascend.
template <typename S, int N>
void check_decomposition(const Eigen::Matrix<S, N, N>& a, double residual_eps, double orthogonality_eps) {
  const auto e = symmetric_eigen<S, N>(a);
  const S eps = std::numeric_limits<S>::epsilon();
  const S scale = a.norm() > 0 ? a.norm() : S(1);
  const S residual = (a * e.vectors - e.vectors * e.values.asDiagonal()).cwiseAbs().maxCoeff() / scale;
  const S orthogonality = (e.vectors.transpose() * e.vectors - Eigen::Matrix<S, N, N>::Identity()).cwiseAbs().maxCoeff();
  CHECK(residual <= S(residual_eps) * eps);
  CHECK(orthogonality <= S(orthogonality_eps) * eps);
  for (int i = 0; i + 1 < N; ++i) CHECK(e.values(i) <= e.values(i + 1));
}

/// A symmetric matrix Q diag(λ) Qᵀ with eigenvalues spread over `decades`.
template <typename S, int N>
Eigen::Matrix<S, N, N> random_symmetric(std::mt19937_64& rng, double decades) {
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(-decades, 0.0);
  Eigen::Matrix<double, N, N> q;  // orthonormal, by Gram–Schmidt on Gaussian columns
  for (int c = 0; c < N; ++c) {
    Eigen::Matrix<double, N, 1> v = rotkit_synthetic::draw<N>(g, rng);
    for (int k = 0; k < c; ++k) v -= q.col(k).dot(v) * q.col(k);
    for (int k = 0; k < c; ++k) v -= q.col(k).dot(v) * q.col(k);  // twice is enough
    q.col(c) = v.normalized();
  }
  Eigen::Matrix<double, N, 1> lambda;
  for (int i = 0; i < N; ++i) lambda(i) = (i % 2 ? -1.0 : 1.0) * std::pow(10.0, u(rng));
  const Eigen::Matrix<double, N, N> a = q * lambda.asDiagonal() * q.transpose();
  return (0.5 * (a + a.transpose())).template cast<S>();
}

}  // namespace

TEMPLATE_TEST_CASE("symmetric_eigen decomposes seeded random symmetric matrices to working precision",
                   "[detail][eigen]", float, double) {
  std::mt19937_64 rng(20261220);
  for (double decades : {0.0, 3.0, 12.0}) {
    for (int trial = 0; trial < 300; ++trial) {
      check_decomposition<TestType, 4>(random_symmetric<TestType, 4>(rng, decades), 16, 16);
      check_decomposition<TestType, 3>(random_symmetric<TestType, 3>(rng, decades), 16, 16);
    }
  }
}

TEMPLATE_TEST_CASE("symmetric_eigen: zero, diagonal, repeated, rank-one and extreme-scale matrices", "[detail][eigen][edge]",
                   float, double) {
  using M4 = Eigen::Matrix<TestType, 4, 4>;
  using V4 = Eigen::Matrix<TestType, 4, 1>;
  SECTION("zero: eigenvalues 0, eigenvectors the identity") {
    const auto e = symmetric_eigen<TestType, 4>(M4::Zero());
    CHECK(e.values == V4::Zero());
    CHECK(e.vectors == M4::Identity());
  }
  SECTION("diagonal: its entries, sorted, exactly") {
    const auto e = symmetric_eigen<TestType, 4>(V4(3, -1, 2, 0.5).asDiagonal().toDenseMatrix());
    CHECK(e.values == V4(-1, 0.5, 2, 3));
    CHECK(e.vectors.col(0).cwiseAbs() == V4(0, 1, 0, 0));
  }
  SECTION("a repeated eigenvalue: any orthonormal basis of its space") {
    check_decomposition<TestType, 4>(M4::Identity() * TestType(7), 4, 4);
    M4 a = M4::Constant(TestType(1));  // eigenvalues 0, 0, 0, 4
    check_decomposition<TestType, 4>(a, 16, 16);
    const auto e = symmetric_eigen<TestType, 4>(a);
    CHECK(std::abs(e.values(3) - TestType(4)) <= 8 * std::numeric_limits<TestType>::epsilon());
  }
  SECTION("rank one q qᵀ: the eigenvector of the largest eigenvalue is ±q") {
    const V4 q = V4(1, -2, 0.5, 3).normalized();
    const auto e = symmetric_eigen<TestType, 4>(M4(q * q.transpose()));
    CHECK((e.vectors.col(3).cwiseAbs() - q.cwiseAbs()).cwiseAbs().maxCoeff() <=
          8 * std::numeric_limits<TestType>::epsilon());
  }
  SECTION("scales near underflow and overflow") {
    std::mt19937_64 rng(7);
    const TestType tiny = std::numeric_limits<TestType>::min() * TestType(1e6);
    const TestType huge = std::numeric_limits<TestType>::max() / TestType(1e6);
    check_decomposition<TestType, 4>(M4(random_symmetric<TestType, 4>(rng, 0) * tiny), 16, 16);
    check_decomposition<TestType, 4>(M4(random_symmetric<TestType, 4>(rng, 0) * huge), 16, 16);
  }
  SECTION("non-finite input gives non-finite output, without hanging") {
    M4 a = M4::Identity();
    a(2, 1) = a(1, 2) = std::numeric_limits<TestType>::quiet_NaN();
    CHECK_FALSE(symmetric_eigen<TestType, 4>(a).values.allFinite());
  }
}
