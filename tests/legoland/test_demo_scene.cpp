// legoland/demo_scene.hpp: the rendered scene of `rotkit-legoland --demo`
// (and of Python's demo_scene, the benchmarks and the tests) is a function of
// its size and seed alone, and its truth is a rotation of the scene's axes.

#include "support/catch.hpp"

#include <rotkit/legoland/demo_scene.hpp>

using rotkit::legoland::demo::render_demo_scene;

TEST_CASE("the demo scene is the same for the same seed and differs for another", "[legoland][demo]") {
  const auto a = render_demo_scene(320, 240, 11), b = render_demo_scene(320, 240, 11), c = render_demo_scene(320, 240, 12);
  REQUIRE(a.image.size() == cv::Size(320, 240));
  REQUIRE(a.image.type() == CV_8UC3);
  CHECK(cv::norm(a.image, b.image, cv::NORM_INF) == 0);
  CHECK(a.rotation.angle_to(b.rotation) == 0);
  CHECK(cv::norm(a.image, c.image, cv::NORM_L1) > 0);
}

TEST_CASE("the demo scene's camera is a rotation and a centred interior orientation", "[legoland][demo]") {
  const auto scene = render_demo_scene();
  const Eigen::Matrix3d r = scene.rotation.as_matrix();
  CHECK((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < 1e-12);
  CHECK(r.determinant() == Approx(1.0).margin(1e-12));
  CHECK(scene.io.principal_point.isApprox(Eigen::Vector2d(319.5, 239.5)));
  CHECK(scene.io.principal_distance > 300);
  CHECK(scene.io.principal_distance < 1300);
}

TEST_CASE("the demo scene seen by a turned camera: its truth is the turn times the scene's rotation", "[legoland][demo]") {
  const rotkit::Rotationd turn = rotkit::Rotationd::from_rotation_vector(Eigen::Vector3d(0.01, -0.02, 0.005));
  const auto base = render_demo_scene(320, 240, 11), turned = render_demo_scene(320, 240, 11, turn);
  CHECK(turned.rotation.angle_to(turn * base.rotation) < 1e-12);
  CHECK(cv::norm(base.image, turned.image, cv::NORM_L1) > 0);
  // no turn: the picture of the plain call
  CHECK(cv::norm(base.image, render_demo_scene(320, 240, 11, rotkit::Rotationd::identity()).image, cv::NORM_INF) == 0);
}
