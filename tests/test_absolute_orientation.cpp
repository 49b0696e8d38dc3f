// Absolute orientation (align_points): similarity and rigid motions, the
// covariance of the 7 parameters, any units, degenerate input.

#include <rotkit/constants.hpp>
#include <rotkit/absolute_orientation.hpp>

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

TEMPLATE_TEST_CASE("align_points recovers a similarity and a rigid motion", "[estimators][points]", double, float) {
  using S = TestType;
  const double tol = std::is_same<S, double>::value ? 1e-12 : 5e-5;
  std::mt19937_64 rng(19);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 200; ++trial) {
    const auto r = random_rotation<S>(rng);
    const Eigen::Matrix<S, 3, 1> t = rotkit_synthetic::draw<3, S>(g, rng);
    const S s = S(0.5 + (trial % 7));
    const int n = 3 + trial % 10;
    rotkit::Matrix3X<S> x(3, n), y(3, n);
    for (int i = 0; i < n; ++i) {
      x.col(i) = rotkit_synthetic::draw<3, S>(g, rng);
      y.col(i) = s * (r * Eigen::Matrix<S, 3, 1>(x.col(i))) + t;
    }
    const auto a = rotkit::align_points<S>(x, y);
    CHECK_THAT(a.rotation, IsRotationNear(r, tol));
    CHECK(std::abs(double(a.scale - s)) < tol * double(s));
    CHECK(double((a.translation - t).norm()) < tol * 10 * double(s));
    rotkit::Matrix3X<S> rigid(3, n);
    for (int i = 0; i < n; ++i) rigid.col(i) = r * Eigen::Matrix<S, 3, 1>(x.col(i)) + t;
    const auto b = rotkit::align_points<S>(x, rigid, {}, rotkit::PointTransform::rigid);
    CHECK_THAT(b.rotation, IsRotationNear(r, tol));
    CHECK(b.scale == S(1));
    CHECK(b.covariance.row(6).isZero());
  }
}

TEST_CASE("align_points covariance is consistent (NEES of the 7 parameters ~ 7)", "[estimators][points][statistics]") {
  std::mt19937_64 rng(20);
  std::normal_distribution<double> g, noise(0, 0.01);
  double sum = 0;
  const int trials = 1000;
  for (int trial = 0; trial < trials; ++trial) {
    const auto r = random_rotation<double>(rng);
    const Eigen::Vector3d t = rotkit_synthetic::draw<3>(g, rng);
    const double s = 2;
    rotkit::Matrix3X<double> x(3, 30), y(3, 30);
    for (int i = 0; i < 30; ++i) {
      x.col(i) = rotkit_synthetic::draw<3>(g, rng);
      y.col(i) = s * (r * Eigen::Vector3d(x.col(i))) + t + rotkit_synthetic::draw<3>(noise, rng);
    }
    const auto a = rotkit::align_points<double>(x, y);
    Eigen::Matrix<double, 7, 1> e;  // estimate minus truth: R̂ = exp([δ]×) R
    e << left_error(a.rotation, r), a.translation - t, a.scale - s;
    sum += e.dot(a.covariance.ldlt().solve(e));
  }
  // 83 degrees of freedom in the variance factor: E = 7 · 83/81 = 7.17
  CHECK_THAT(sum / trials, Catch::Matchers::WithinAbs(7.17, 0.5));
}

TEST_CASE("align_points in any units: coordinates of 1e-200 and 1e-50, weights of 1e300", "[estimators][points][edge]") {
  // Fuzz finding (fuzz_estimators): sums of squares of coordinates near
  // 1e184 overflowed and the covariance came back NaN beside a valid
  // rotation; here |x|² underflows, which used to read as coincident
  // points. The data are now scaled to unit size first.
  std::mt19937_64 rng(23);
  std::normal_distribution<double> g;
  const auto r = random_rotation<double>(rng);
  const double s = 1e150;
  const Eigen::Vector3d t = 1e-50 * Eigen::Vector3d(1, 2, 3);
  rotkit::Matrix3X<double> x(3, 8), y(3, 8);
  for (int i = 0; i < 8; ++i) {
    x.col(i) = 1e-200 * rotkit_synthetic::draw<3>(g, rng);
    y.col(i) = s * (r * Eigen::Vector3d(x.col(i))) + t;
  }
  const auto a = rotkit::align_points<double>(x, y, Eigen::VectorXd::Constant(8, 1e300));
  CHECK_THAT(a.rotation, IsRotationNear(r, 1e-12));
  CHECK(std::abs(a.scale / s - 1) < 1e-12);
  CHECK((a.translation - t).norm() < 1e-12 * t.norm());
  CHECK(a.covariance.allFinite());
  CHECK(std::isfinite(a.rms));
  // The same rotation from the same points in metres and in nanometres.
  rotkit::Matrix3X<double> xm(3, 8), ym(3, 8);
  for (int i = 0; i < 8; ++i) {
    xm.col(i) = rotkit_synthetic::draw<3>(g, rng);
    ym.col(i) = r * Eigen::Vector3d(xm.col(i)) + rotkit_synthetic::draw<3>(g, rng) * 1e-3;
  }
  const auto m = rotkit::align_points<double>(xm, ym, {}, rotkit::PointTransform::rigid);
  const auto nm = rotkit::align_points<double>(1e9 * xm, 1e9 * ym, {}, rotkit::PointTransform::rigid);
  CHECK(m.rotation.angle_to(nm.rotation) < 1e-13);
  CHECK_THAT(nm.rms, Catch::Matchers::WithinRel(1e9 * m.rms, 1e-9));
  CHECK_THAT(nm.covariance(0, 0), Catch::Matchers::WithinRel(m.covariance(0, 0), 1e-9));
  CHECK_THAT(nm.covariance(3, 3), Catch::Matchers::WithinRel(1e18 * m.covariance(3, 3), 1e-9));
  // A scale beyond the range of double is an error, not an inf.
  CHECK_THROWS_WITH(rotkit::align_points<double>(1e-300 * xm, 1e300 * ym), Catch::Contains("floating-point range"));
  // Weights whose sum overflows.
  CHECK_THROWS_WITH(rotkit::align_points<double>(xm, ym, Eigen::VectorXd::Constant(8, 1e308)),
                    Catch::Contains("overflows"));
}

TEST_CASE("align_points rejects collinear and too few points", "[estimators][points][errors]") {
  rotkit::Matrix3X<double> x(3, 4);
  x << 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3;
  CHECK_THROWS_WITH(rotkit::align_points<double>(x, x), Catch::Contains("collinear"));
  CHECK_THROWS_WITH(rotkit::align_points<double>(rotkit::Matrix3X<double>(x.leftCols(2)), rotkit::Matrix3X<double>(x.leftCols(2))),
                    Catch::Contains("at least three"));
  rotkit::Matrix3X<double> bad = rotkit::Matrix3X<double>::Random(3, 5);
  bad(0, 0) = std::nan("");
  CHECK_THROWS_AS(rotkit::align_points<double>(bad, bad), rotkit::invalid_input);
}
