// Rotation and interior orientation from vanishing points (4.1), with the
// sign erratum of 4.1.2 (docs/paper.md, erratum 5) and the degenerate triangles.

#include <rotkit/legoland/vanishing_points.hpp>

#include <random>

#include "support/catch.hpp"
#include "support/matchers.hpp"
#include "synthetic/scene.hpp"

using namespace rotkit::legoland;
using rotkit_test::IsMatrixNear;
using rotkit_test::IsRotationNear;

namespace {

/// A random rotation whose three vanishing points are finite, and the camera.
struct Truth {
  rotkit::Rotationd rotation;
  InteriorOrientation io;
  std::array<Eigen::Vector3d, 3> points;
};

Truth random_truth(std::mt19937_64& rng, bool finite) {
  std::uniform_real_distribution<double> u(0, 1);
  for (;;) {
    Truth t{rotkit_synthetic::random_rotation(rng),
            {Eigen::Vector2d(300, 220) + 40 * rotkit_synthetic::draw<2>(u, rng), 400 + 800 * u(rng)}, {}};
    t.points = vanishing_points_of(t.rotation, t.io);
    bool ok = true;
    for (const auto& v : t.points) ok = ok && (!finite || v.z() > 0.05);
    if (ok) return t;
  }
}

}  // namespace

TEST_CASE("the rotation from three vanishing points has their directions as columns", "[legoland][vp]") {
  std::mt19937_64 rng(3);
  for (int n = 0; n < 500; ++n) {
    const Truth t = random_truth(rng, false);
    const auto r = rotation_from_vanishing_points(t.points[0], t.points[1], t.points[2], t.io);
    const Eigen::Matrix3d m = r.as_matrix(), want = t.rotation.as_matrix();
    for (int k = 0; k < 3; ++k) CHECK(std::abs(std::abs(m.col(k).dot(want.col(k))) - 1) < 1e-12);
    CHECK(m.determinant() > 0);
    // and from two, the third by the cross product
    const auto r2 = rotation_from_vanishing_points(t.points[0], t.points[1], t.io);
    for (int k = 0; k < 2; ++k) CHECK(std::abs(std::abs(r2.as_matrix().col(k).dot(want.col(k))) - 1) < 1e-12);
  }
}

TEST_CASE("interior orientation from three finite vanishing points (4.1.2, erratum 5)", "[legoland][vp]") {
  std::mt19937_64 rng(4);
  for (int n = 0; n < 500; ++n) {
    const Truth t = random_truth(rng, true);
    const InteriorOrientation io = interior_orientation_from_vanishing_points(t.points[0], t.points[1], t.points[2]);
    CHECK_THAT(io.principal_point, IsMatrixNear(t.io.principal_point, 1e-6));
    CHECK(std::abs(io.principal_distance - t.io.principal_distance) < 1e-6);
    // and with the principal point known, the distance from two of them
    const double c = principal_distance_from_vanishing_points(t.points[0], t.points[1], t.io.principal_point);
    CHECK(std::abs(c - t.io.principal_distance) < 1e-6);
  }
}

TEST_CASE("the paper's printed y0 formula has the wrong sign (erratum 5)", "[legoland][vp][erratum]") {
  std::mt19937_64 rng(5);
  const Truth t = random_truth(rng, true);
  Eigen::Vector3d x, y;
  for (int k = 0; k < 3; ++k) {
    x(k) = t.points[std::size_t(k)].x() / t.points[std::size_t(k)].z();
    y(k) = t.points[std::size_t(k)].y() / t.points[std::size_t(k)].z();
  }
  const Eigen::Vector3d c(x(1) * x(2) + y(1) * y(2), x(2) * x(0) + y(2) * y(0), x(0) * x(1) + y(0) * y(1));
  const Eigen::Vector3d ones = Eigen::Vector3d::Ones();
  const Eigen::Vector3d dx = ones.cross(x);
  const double printed = c.dot(dx) / y.dot(dx);
  const double corrected = -c.dot(dx) / y.dot(dx);
  CHECK(std::abs(corrected - t.io.principal_point.y()) < 1e-6);
  CHECK(std::abs(printed - t.io.principal_point.y()) > 1);
}

TEST_CASE("degenerate vanishing points give a clear error", "[legoland][vp][errors]") {
  const InteriorOrientation io{Eigen::Vector2d(320, 240), 500};
  const Eigen::Vector3d a(100, 100, 1), b(600, 100, 1), c(350, 900, 1);
  // collinear
  CHECK_THROWS_WITH(interior_orientation_from_vanishing_points(a, b, Eigen::Vector3d(900, 100, 1)),
                    Catch::Contains("collinear"));
  // a point at infinity where a finite one is needed
  CHECK_THROWS_WITH(interior_orientation_from_vanishing_points(a, b, Eigen::Vector3d(1, 0, 0)),
                    Catch::Contains("vanishing point 3 is at infinity"));
  // an obtuse triangle: no real principal distance
  CHECK_THROWS_WITH(interior_orientation_from_vanishing_points(a, b, Eigen::Vector3d(350, 150, 1)),
                    Catch::Contains("not acute"));
  CHECK_NOTHROW(interior_orientation_from_vanishing_points(a, b, c));
  // two vanishing points with the same direction (a scaled homogeneous point)
  CHECK_THROWS_WITH(rotation_from_vanishing_points(a, Eigen::Vector3d(2 * a), c, io), Catch::Contains("same direction"));
  CHECK_THROWS_WITH(rotation_from_vanishing_points(a, Eigen::Vector3d(-a), io), Catch::Contains("same direction"));
  CHECK_THROWS_WITH(principal_distance_from_vanishing_points(a, Eigen::Vector3d(110, 110, 1), io.principal_point),
                    Catch::Contains("cannot belong to orthogonal directions"));
  CHECK_THROWS_AS(rotation_from_vanishing_points(Eigen::Vector3d(std::nan(""), 0, 1), b, c, io), rotkit::invalid_input);
}
