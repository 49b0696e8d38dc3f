// Camera geometry: rays, interpretation-plane normals (eq. 20), homogeneous
// vanishing points including points at infinity.

#include <rotkit/legoland/camera.hpp>
#include <rotkit/legoland.hpp>

#include <cmath>
#include <limits>
#include <random>

#include "support/catch.hpp"
#include "synthetic/draws.hpp"
#include "support/matchers.hpp"

using namespace rotkit::legoland;
using rotkit_test::IsMatrixNear;

namespace {
const InteriorOrientation kIo{Eigen::Vector2d(320.5, 240.25), 700};
}

TEST_CASE("a pixel's direction is N(x - x0, y - y0, c)", "[legoland][camera]") {
  CHECK_THAT(direction(kIo.principal_point, kIo), IsMatrixNear(Eigen::Vector3d(0, 0, 1), 0.0));
  const Eigen::Vector3d d = direction(Eigen::Vector2d(1020.5, 240.25), kIo);
  CHECK_THAT(d, IsMatrixNear(Eigen::Vector3d(std::sqrt(0.5), 0, std::sqrt(0.5)), 1e-15));
  // y down: a pixel below the principal point looks down (+y)
  CHECK(direction(Eigen::Vector2d(320.5, 400), kIo).y() > 0);
}

TEST_CASE("a segment's normal is perpendicular to its rays and follows its orientation", "[legoland][camera]") {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0, 640);
  for (int n = 0; n < 1000; ++n) {
    const Segment s{rotkit_synthetic::draw<2>(u, rng), rotkit_synthetic::draw<2>(u, rng)};
    const Eigen::Vector3d m = normal(s, kIo);
    CHECK(std::abs(m.norm() - 1) < 1e-15);
    CHECK(std::abs(m.dot(direction(s.start, kIo))) < 1e-15);
    CHECK(std::abs(m.dot(direction(s.end, kIo))) < 1e-15);
    CHECK_THAT(normal(Segment{s.end, s.start}, kIo), IsMatrixNear(Eigen::Vector3d(-m), 1e-15));
    // every point of the segment lies in the plane
    CHECK(std::abs(m.dot(direction(0.3 * s.start + 0.7 * s.end, kIo))) < 1e-14);
  }
}

TEST_CASE("vanishing points and directions convert both ways, at infinity too", "[legoland][camera]") {
  std::mt19937_64 rng(2);
  std::normal_distribution<double> g;
  for (int n = 0; n < 1000; ++n) {
    Eigen::Vector3d d = rotkit_synthetic::draw<3>(g, rng);
    if (n % 10 == 0) d.z() = 0;  // parallel to the image plane
    d.normalize();
    const Eigen::Vector3d v = vanishing_point_from_direction(d, kIo);
    CHECK(v.z() >= 0);
    const Eigen::Vector3d back = direction_from_vanishing_point(v, kIo);
    const Eigen::Vector3d forward = detail::forward(d);
    CHECK(std::abs(forward.cross(d).norm()) < 1e-15);
    CHECK_THAT(back, IsMatrixNear(forward, 1e-14));
    // scaling a homogeneous point does not change it
    CHECK_THAT(direction_from_vanishing_point(Eigen::Vector3d(-3.5 * v), kIo), IsMatrixNear(forward, 1e-14));
    if (v.z() > 1e-6) {
      // the finite point is the projection of the direction
      const Eigen::Vector2d pixel = v.head<2>() / v.z();
      CHECK_THAT(direction(pixel, kIo), IsMatrixNear(forward, 1e-9));
    }
  }
}

TEST_CASE("camera functions reject malformed input", "[legoland][camera][errors]") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(normal(Segment{Eigen::Vector2d(1, 2), Eigen::Vector2d(1, 2)}, kIo), Catch::Contains("zero length"));
  CHECK_THROWS_WITH(normal(Segment{Eigen::Vector2d(nan, 2), Eigen::Vector2d(1, 2)}, kIo), Catch::Contains("finite"));
  CHECK_THROWS_WITH(direction(Eigen::Vector2d(1, 2), InteriorOrientation{Eigen::Vector2d(0, 0), 0}),
                    Catch::Contains("principal distance must be finite and positive"));
  CHECK_THROWS_AS(direction(Eigen::Vector2d(1, 2), InteriorOrientation{Eigen::Vector2d(0, 0), -5}), rotkit::invalid_input);
  CHECK_THROWS_AS(direction(Eigen::Vector2d(1, 2), InteriorOrientation{Eigen::Vector2d(nan, 0), 5}), rotkit::invalid_input);
  CHECK_THROWS_WITH(direction_from_vanishing_point(Eigen::Vector3d::Zero(), kIo), Catch::Contains("zero vector"));
  CHECK_THROWS_WITH(vanishing_point_from_direction(Eigen::Vector3d::Zero(), kIo), Catch::Contains("zero vector"));
}
