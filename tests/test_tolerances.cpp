// Each threshold of tolerances.hpp does what its comment promises, for float
// and double: tested on either side of it, where the library uses it.

#include <rotkit/errors.hpp>
#include <rotkit/representations.hpp>
#include <rotkit/rotation.hpp>
#include <rotkit/tolerances.hpp>

#include <cmath>

#include "support/catch.hpp"

TEMPLATE_TEST_CASE("from_matrix accepts a matrix within matrix_orthonormality and refuses one beyond", "[tolerances]",
                   float, double) {
  using S = TestType;
  using T = rotkit::Tolerances<S>;
  // (1 + δ) I deviates by |(1+δ)² − 1| twice plus |(1+δ)² − (1+δ)| in c0 × c1 − c2: about 5δ.
  const S tol = T::matrix_orthonormality();
  const rotkit::Matrix3<S> inside = (S(1) + tol / S(10)) * rotkit::Matrix3<S>::Identity();
  const rotkit::Matrix3<S> beyond = (S(1) + tol / S(2)) * rotkit::Matrix3<S>::Identity();
  CHECK_NOTHROW(rotkit::Rotation<S>::from_matrix(inside));
  CHECK_THROWS_AS(rotkit::Rotation<S>::from_matrix(beyond), rotkit::invalid_input);
}

TEMPLATE_TEST_CASE("below series_threshold the exp map's series is exact to working precision", "[tolerances]", float,
                   double) {
  using S = TestType;
  using T = rotkit::Tolerances<S>;
  for (const long double fraction : {0.999L, 0.5L, 1e-3L}) {
    const long double theta = std::sqrt(fraction * static_cast<long double>(T::series_threshold()));
    const rotkit::Vector3<S> v(S(theta), S(0), S(0));
    const auto q = rotkit::quaternion_from_rotation_vector<S>(v);
    const long double t = static_cast<long double>(v.x());
    INFO("theta " << static_cast<double>(t));
    CHECK(std::abs(static_cast<long double>(q.w()) - std::cos(t / 2)) <= 2 * T::epsilon());
    CHECK(std::abs(static_cast<long double>(q.x()) - std::sin(t / 2)) <= 2 * T::epsilon() * std::sin(t / 2));
  }
}

TEMPLATE_TEST_CASE("within gimbal_lock the third Euler angle is 0 and the round trip stays exact", "[tolerances]",
                   float, double) {
  using S = TestType;
  using T = rotkit::Tolerances<S>;
  const rotkit::EulerSequence seq = rotkit::EulerSequence::parse("zxz");
  for (const S offset : {S(0), T::gimbal_lock() / S(4), S(-0.5) * T::gimbal_lock()}) {
    const rotkit::Vector3<S> angles(S(0.3), offset, S(0.4));
    const rotkit::Rotation<S> r = rotkit::Rotation<S>::from_euler(seq, angles);
    const rotkit::Vector3<S> back = r.as_euler(seq);
    INFO("offset " << offset);
    CHECK(back.z() == S(0));
    CHECK(rotkit::Rotation<S>::from_euler(seq, back).angle_to(r) <= S(16) * T::epsilon());
  }
  // well outside the band both outer angles are kept
  const rotkit::Vector3<S> open(S(0.3), S(1e3) * T::gimbal_lock(), S(0.4));
  const rotkit::Vector3<S> kept = rotkit::Rotation<S>::from_euler(seq, open).as_euler(seq);
  CHECK(kept.z() != S(0));
}

TEMPLATE_TEST_CASE("is_approx's default_angle separates rotations on either side of it", "[tolerances]", float, double) {
  using S = TestType;
  using T = rotkit::Tolerances<S>;
  const rotkit::Rotation<S> r = rotkit::Rotation<S>::from_rotation_vector(rotkit::Vector3<S>(S(0.3), S(-0.2), S(0.1)));
  const auto turned = [&](S angle) {
    return rotkit::Rotation<S>::from_rotation_vector(rotkit::Vector3<S>(S(0), S(0), angle)) * r;
  };
  CHECK(r.is_approx(turned(T::default_angle() / S(2))));
  CHECK_FALSE(r.is_approx(turned(S(2) * T::default_angle())));
}

TEST_CASE("float tolerances are looser than double tolerances", "[tolerances]") {
  CHECK(double(rotkit::Tolerances<float>::matrix_orthonormality()) > rotkit::Tolerances<double>::matrix_orthonormality());
  CHECK(double(rotkit::Tolerances<float>::gimbal_lock()) > rotkit::Tolerances<double>::gimbal_lock());
}
