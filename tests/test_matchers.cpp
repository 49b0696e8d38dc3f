// The test matchers are tested themselves: sign-aware and π-aware, and they
// do fail when they should.

#include <rotkit/constants.hpp>
#include <rotkit/rotation.hpp>

#include "support/catch.hpp"
#include "support/matchers.hpp"

using namespace rotkit_test;

TEST_CASE("QuaternionNear treats q and -q as equal and nothing else", "[matchers]") {
  const Eigen::Quaterniond q(0.5, 0.5, -0.5, 0.5);
  const Eigen::Quaterniond minus(-0.5, -0.5, 0.5, -0.5);
  CHECK(IsQuaternionNear(q, 1e-15).match(minus));
  CHECK(IsQuaternionNear(q, 1e-15).match(q));
  CHECK_FALSE(IsQuaternionNear(q, 1e-3).match(Eigen::Quaterniond(0.5, 0.5, 0.5, 0.5)));
  CHECK_FALSE(IsQuaternionNear(q, 1e-9).match(Eigen::Quaterniond(0.5 + 1e-6, 0.5, -0.5, 0.5)));
}

TEST_CASE("RotationVectorNear knows that v and v - 2 pi v/|v| are one rotation", "[matchers]") {
  const double pi = rotkit::kPi;
  const Eigen::Vector3d v = Eigen::Vector3d(0, 0, 1) * (pi - 1e-12);
  const Eigen::Vector3d twin = Eigen::Vector3d(0, 0, -1) * (pi + 1e-12);
  CHECK(IsRotationVectorNear(v, 1e-14).match(twin));
  CHECK(IsRotationVectorNear(v, 1e-14).match(v));
  // away from π, -v is another rotation
  const Eigen::Vector3d w(0.5, -2.0, 1.0);
  CHECK_FALSE(IsRotationVectorNear(w, 1e-3).match(Eigen::Vector3d(-w)));
  CHECK_FALSE(IsRotationVectorNear(Eigen::Vector3d(0.1, 0, 0), 1e-3).match(Eigen::Vector3d(0.1, 0.01, 0)));
}

TEST_CASE("RotationNear measures the relative angle", "[matchers]") {
  const auto a = rotkit::Rotationd::from_axis_angle(Eigen::Vector3d::UnitX(), 0.3);
  const auto b = rotkit::Rotationd::from_axis_angle(Eigen::Vector3d::UnitX(), 0.3 + 1e-7);
  CHECK(IsRotationNear(a, 2e-7).match(b));
  CHECK_FALSE(IsRotationNear(a, 5e-8).match(b));
}

TEST_CASE("MatrixNear uses the Frobenius norm", "[matchers]") {
  const Eigen::Matrix2d a = Eigen::Matrix2d::Identity();
  Eigen::Matrix2d b = a;
  b(0, 1) = 3e-3;
  b(1, 0) = 4e-3;
  CHECK(IsMatrixNear(a, 5.0001e-3).match(b));
  CHECK_FALSE(IsMatrixNear(a, 4.9999e-3).match(b));
}
