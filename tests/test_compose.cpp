// The closed forms of eqs. 7–14 against the quaternion product, and the
// erratum of eq. 14.

#include <rotkit/compose.hpp>
#include <rotkit/rotation.hpp>

#include <random>

#include "support/catch.hpp"
#include "support/matchers.hpp"
#include "support/reference.hpp"

using namespace rotkit_test;
using namespace rotkit_synthetic;

TEMPLATE_TEST_CASE("compose_rodrigues and compose_cayley equal the product of rotations", "[compose]", double,
                   float) {
  using S = TestType;
  using R = rotkit::Rotation<S>;
  const double tol = 64 * double(std::numeric_limits<S>::epsilon());
  const std::uint64_t seed = 17;
  CAPTURE(seed);
  std::mt19937_64 rng(seed);
  for (int n = 0; n < 5000; ++n) {
    const Vec4L qa = random_quaternion_ld(rng), qb = random_quaternion_ld(rng);
    const R a = R::from_quaternion(S(qa(0)), S(qa(1)), S(qa(2)), S(qa(3)));
    const R b = R::from_quaternion(S(qb(0)), S(qb(1)), S(qb(2)), S(qb(3)));
    const R ab = a * b;
    if (ab.as_quaternion().w() < S(0.05) || a.as_quaternion().w() < S(0.05) || b.as_quaternion().w() < S(0.05)) {
      continue;  // within ~174° of a half turn the vectors are huge and ill conditioned
    }
    const auto m = rotkit::compose_rodrigues<S>(a.as_rodrigues(), b.as_rodrigues());
    const auto u = rotkit::compose_cayley<S>(a.as_cayley(), b.as_cayley());
    CHECK_THAT(R::from_rodrigues(m), IsRotationNear(ab, tol));
    CHECK_THAT(R::from_cayley(u), IsRotationNear(ab, tol));
    CHECK_THAT(m, IsMatrixNear(Eigen::Matrix<S, 3, 1>(S(2) * u), tol * (1 + double(m.norm()))));
  }
}

TEST_CASE("eq. 14 as printed (v'v'' twice) is wrong, the corrected D is right", "[compose][erratum]") {
  const Eigen::Vector3d u1(0.1, 0.2, 0.3), u2(-0.2, 0.4, 0.5);
  const Eigen::Vector3d want = (rotkit::Rotationd::from_cayley(u1) * rotkit::Rotationd::from_cayley(u2)).as_cayley();
  CHECK_THAT(rotkit::compose_cayley(u1, u2), IsMatrixNear(want, 1e-15));
  const Eigen::Vector3d num = u1 + u2 + u1.cross(u2);
  const double d_printed = 1 - u1(0) * u2(0) - u1(1) * u2(1) - u1(1) * u2(1);
  const Eigen::Vector3d printed = num / d_printed;
  CHECK((printed - want).norm() > 1e-2);
}

TEST_CASE("compositions that give a half turn throw", "[compose][errors]") {
  // Two quarter turns about z make a half turn: D = 1 − u·u = 0 exactly.
  const Eigen::Vector3d u(0, 0, 1);
  CHECK_THROWS_WITH(rotkit::compose_cayley(u, u), Catch::Contains("180°"));
  CHECK_THROWS_WITH(rotkit::compose_rodrigues(Eigen::Vector3d(2 * u), Eigen::Vector3d(2 * u)), Catch::Contains("180°"));
  CHECK_THROWS_AS(rotkit::compose_cayley(Eigen::Vector3d(std::nan(""), 0, 0), u), rotkit::invalid_input);
  // near a half turn: finite, large, right: two turns about z of Cayley
  // length z compose to 2z / (1 − z²), about 1e9 here, against long double
  const Eigen::Vector3d v(0, 0, 1 - 1e-9);
  const Eigen::Vector3d c = rotkit::compose_cayley(v, v);
  const long double z = v.z(), want = 2 * z / (1 - z * z);
  CHECK(c.x() == 0);
  CHECK(c.y() == 0);
  CHECK_THAT(double(c.z()), Catch::Matchers::WithinRel(double(want), 1e-6));
  CHECK(want > 9.9e8L);
}
