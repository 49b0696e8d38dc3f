// orthonormalize (paper 3.1, eq. 15, erratum 2): the closest rotation, never a
// reflection; non-finite and rank-deficient input.

#include <rotkit/constants.hpp>
#include <rotkit/orthonormalize.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "support/catch.hpp"
#include "synthetic/draws.hpp"
#include "support/estimation.hpp"
#include "support/matchers.hpp"
#include "support/reference.hpp"

using namespace rotkit_test;
using namespace rotkit_synthetic;
using namespace rotkit_test::estimation;
using rotkit::AlignMethod;
using rotkit::kDegree;
using rotkit::Rotation;

// ---------------------------------------------------------------------------
// orthonormalize
// ---------------------------------------------------------------------------

TEMPLATE_TEST_CASE("orthonormalize returns the closest rotation, never a reflection", "[estimators][orthonormalize]",
                   double, float) {
  using S = TestType;
  using M = Eigen::Matrix<S, 3, 3>;
  const double eps = double(std::numeric_limits<S>::epsilon());
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 0.05);
  for (int n = 0; n < 500; ++n) {
    const Rotation<S> r = random_rotation<S>(rng);
    CHECK_THAT(rotkit::orthonormalize<S>(r.as_matrix()), IsRotationNear(r, 16 * eps));
    M a = r.as_matrix();
    for (int k = 0; k < 9; ++k) a(k) += S(g(rng));
    const Rotation<S> best = rotkit::orthonormalize<S>(a);
    CHECK_THAT(double(best.as_matrix().determinant()), Catch::Matchers::WithinAbs(1.0, 16 * eps));
    // no nearby rotation is closer to A
    const double d = double((best.as_matrix() - a).norm());
    for (int k = 0; k < 20; ++k) {
      const Rotation<S> other = random_small<S>(rng, 0.01) * best;
      CHECK(double((other.as_matrix() - a).norm()) >= d - 8 * eps);
    }
    // the reflection −R: det(A) < 0 still gives a proper rotation
    const M reflected = -r.as_matrix() + M::Identity() * S(0.01);
    CHECK(rotkit::orthonormalize<S>(reflected).as_matrix().determinant() > S(0));
  }
}

TEST_CASE("orthonormalize rejects non-finite and rank < 2 matrices", "[estimators][orthonormalize][errors]") {
  Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
  a(1, 1) = std::nan("");
  CHECK_THROWS_WITH(rotkit::orthonormalize<double>(a), Catch::Contains("finite"));
  CHECK_THROWS_WITH(rotkit::orthonormalize<double>(Eigen::Matrix3d::Zero()), Catch::Contains("rank < 2"));
  const Eigen::Vector3d v(1, 2, 3);
  CHECK_THROWS_WITH(rotkit::orthonormalize<double>(v * v.transpose()), Catch::Contains("not unique"));
  // rank 2 is fine: the determinant fixes the third axis
  Eigen::Matrix3d rank2 = Eigen::Matrix3d::Identity();
  rank2(2, 2) = 0;
  CHECK_THAT(rotkit::orthonormalize<double>(rank2), IsRotationNear(rotkit::Rotationd::identity(), 1e-15));
}

// ---------------------------------------------------------------------------
// means
// ---------------------------------------------------------------------------
