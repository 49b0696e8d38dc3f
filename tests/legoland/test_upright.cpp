// legoland/upright.hpp: the homography of an upright picture, on cameras
// tilted and rolled at random: vertical scene lines come out vertical, the
// horizon level, and the output holds the whole input or only its pixels.

#include <rotkit/constants.hpp>
#include <rotkit/errors.hpp>
#include <rotkit/legoland/upright.hpp>

#include <cmath>
#include <random>

#include "support/catch.hpp"

using namespace rotkit::legoland;

namespace {

/// A camera of a building scene: world x east, y north, z up; level and
/// looking north, then turned by a random yaw and a tilt and roll of up to
/// `tilt` radians.
rotkit::Rotationd random_camera(std::mt19937_64& rng, double tilt) {
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Matrix3d level;
  level << 1, 0, 0,  //
      0, 0, -1,      // world up is the image's −y
      0, 1, 0;       // north is forward
  const rotkit::Rotationd yaw = rotkit::Rotationd::from_rotation_vector(Eigen::Vector3d(0, 0, rotkit::kPi * u(rng)));
  const rotkit::Rotationd turn = rotkit::Rotationd::from_rotation_vector(Eigen::Vector3d(tilt * u(rng), 0, tilt * u(rng)));
  return turn * rotkit::Rotationd::from_matrix(level) * yaw;
}

Eigen::Vector2d apply(const Eigen::Matrix3d& h, const Eigen::Vector2d& p) { return (h * p.homogeneous()).hnormalized(); }

/// The image of the camera-frame point x.
Eigen::Vector2d project(const Eigen::Vector3d& x, const InteriorOrientation& io) {
  return io.principal_point + io.principal_distance * x.head<2>() / x.z();
}

}  // namespace

TEST_CASE("upright (vertical): vertical scene lines come out vertical and the horizon level", "[legoland][upright]") {
  std::mt19937_64 rng(17);
  const InteriorOrientation io{Eigen::Vector2d(330, 235), 560};
  const ImageSize size{640, 480};
  for (int trial = 0; trial < 200; ++trial) {
    const rotkit::Rotationd r = random_camera(rng, 0.5);
    const Eigen::Matrix3d m = r.as_matrix();
    const Upright u = upright_homography(r, io, size, UprightMode::vertical);
    const Eigen::Vector3d up = m.col(2), east = m.col(0), north = m.col(1);
    // a vertical edge in front of the camera, 10 m away
    const Eigen::Vector3d foot = 10 * Eigen::Vector3d(0.1, -0.05, 1).normalized();
    const Eigen::Vector2d a = apply(u.homography, project(foot, io)), b = apply(u.homography, project(foot + up, io));
    CHECK(std::abs(a.x() - b.x()) < 1e-9 * (1 + std::abs(a.y() - b.y())));
    // the horizon: the points at infinity of two horizontal directions at one row
    const Eigen::Vector3d h1 = (east + north).normalized(), h2 = (east - 0.3 * north).normalized();
    const Eigen::Vector3d p1 = u.homography * (Eigen::Matrix3d{{io.principal_distance, 0, io.principal_point.x()},
                                                              {0, io.principal_distance, io.principal_point.y()},
                                                              {0, 0, 1}} *
                                               h1);
    const Eigen::Vector3d p2 = u.homography * (Eigen::Matrix3d{{io.principal_distance, 0, io.principal_point.x()},
                                                              {0, io.principal_distance, io.principal_point.y()},
                                                              {0, 0, 1}} *
                                               h2);
    // rows of homogeneous points: y/w equal, or both at infinity (w = 0) with no y
    CHECK(std::abs(p1.y() * p2.z() - p2.y() * p1.z()) < 1e-9 * (p1.norm() * p2.norm()));
    // the turn is a rotation taking the scene's vertical to the image's
    CHECK((u.turn * u.turn.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
    CHECK(std::abs(std::abs((u.turn * up).y()) - 1) < 1e-12);
  }
}

TEST_CASE("upright (level): a roll only, which levels the horizon", "[legoland][upright]") {
  std::mt19937_64 rng(18);
  const InteriorOrientation io{Eigen::Vector2d(320, 240), 600};
  for (int trial = 0; trial < 200; ++trial) {
    const rotkit::Rotationd r = random_camera(rng, 0.5);
    const Eigen::Matrix3d m = r.as_matrix();
    const Upright u = upright_homography(r, io, ImageSize{640, 480}, UprightMode::level);
    // a roll about the optical axis: z stays
    CHECK((u.turn * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm() < 1e-12);
    // the horizon's line, mapped, is level: its normal has no x
    const Eigen::Vector3d up = m.col(2);
    const Eigen::Matrix3d k{{io.principal_distance, 0, io.principal_point.x()},
                            {0, io.principal_distance, io.principal_point.y()},
                            {0, 0, 1}};
    const Eigen::Vector3d horizon = k.inverse().transpose() * up;  // l with l·x = 0 for x on it
    const Eigen::Vector3d mapped = u.homography.inverse().transpose() * horizon;
    CHECK(std::abs(mapped.x()) < 1e-9 * mapped.head<2>().norm());
  }
}

TEST_CASE("the upright picture keeps the whole input, or only its pixels", "[legoland][upright]") {
  std::mt19937_64 rng(19);
  const InteriorOrientation io{Eigen::Vector2d(319.5, 239.5), 500};
  const ImageSize size{640, 480};
  const std::array<Eigen::Vector2d, 4> corners{{{0, 0}, {639, 0}, {639, 479}, {0, 479}}};
  for (int trial = 0; trial < 100; ++trial) {
    const rotkit::Rotationd r = random_camera(rng, 0.35);
    for (const UprightMode mode : {UprightMode::vertical, UprightMode::level}) {
      const Upright whole = upright_homography(r, io, size, mode, UprightCrop::whole);
      const Upright valid = upright_homography(r, io, size, mode, UprightCrop::valid);
      for (const Eigen::Vector2d& c : corners) {
        const Eigen::Vector2d p = apply(whole.homography, c);
        CHECK(p.x() >= -1e-9);
        CHECK(p.y() >= -1e-9);
        CHECK(p.x() <= whole.size.width - 1 + 1e-9);
        CHECK(p.y() <= whole.size.height - 1 + 1e-9);
        // the valid crop's corners look at input pixels
        const Eigen::Vector2d q(c.x() == 0 ? 0 : valid.size.width - 1, c.y() == 0 ? 0 : valid.size.height - 1);
        const Eigen::Vector2d back = apply(valid.homography.inverse(), q);
        CHECK(back.x() >= -1e-6);
        CHECK(back.y() >= -1e-6);
        CHECK(back.x() <= 639 + 1e-6);
        CHECK(back.y() <= 479 + 1e-6);
      }
      // and it is large: a tilt of up to 20° keeps most of the picture
      CHECK(double(valid.size.width) * valid.size.height > 0.3 * 640 * 480);
      CHECK(whole.size.width <= kUprightMaxGrowth * 640 + 2);
    }
  }
  // a level camera is upright already
  Eigen::Matrix3d level;
  level << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  const Upright same = upright_homography(rotkit::Rotationd::from_matrix(level), io, size, UprightMode::vertical);
  CHECK(same.homography.isIdentity(1e-9));
  CHECK(same.size.width == 640);
  CHECK(same.size.height == 480);
}

TEST_CASE("upright options and inputs out of range are invalid input", "[legoland][upright][errors]") {
  const InteriorOrientation io{Eigen::Vector2d(320, 240), 500};
  CHECK_THROWS_AS(upright_homography(rotkit::Rotationd::identity(), io, ImageSize{0, 480}, UprightMode::vertical),
                  rotkit::invalid_input);
  CHECK_THROWS_AS(upright_homography(rotkit::Rotationd::identity(), InteriorOrientation{Eigen::Vector2d(0, 0), -1},
                                     ImageSize{640, 480}, UprightMode::vertical),
                  rotkit::invalid_input);
  CHECK(upright_mode_from_string("level") == UprightMode::level);
  CHECK(upright_crop_from_string("valid") == UprightCrop::valid);
  CHECK_THROWS_WITH(upright_mode_from_string("tilted"), Catch::Matchers::Contains("vertical or level"));
  CHECK_THROWS_WITH(upright_crop_from_string("some"), Catch::Matchers::Contains("whole or valid"));
  CHECK(std::string(to_string(UprightMode::vertical)) == "vertical");
  CHECK(std::string(to_string(UprightCrop::whole)) == "whole");
}
