// A camera calibrated by OpenCV as input (opencv.hpp: CameraCalibration,
// read_calibration, undistort_segments, undistort_image): the demo scene
// rendered through a known lens, its segments undistorted point by point
// and covariance by covariance, and the rotation of the pinhole camera
// recovered.

#include "support/catch.hpp"

#include <rotkit/errors.hpp>
#include <rotkit/groups.hpp>
#include <rotkit/legoland/demo_scene.hpp>
#include <rotkit/legoland/grouping.hpp>
#include <rotkit/legoland/opencv.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "legoland/lens.hpp"
#include "synthetic/scene.hpp"

using namespace rotkit::legoland;

namespace {

using rotkit_lens_test::barrel;
using rotkit_lens_test::through_lens;

/// The lens's forward model: where a pinhole pixel is seen.
Eigen::Vector2d distort(const Eigen::Vector2d& p, const CameraCalibration& c) {
  const cv::Matx33d& k = c.camera_matrix;
  const std::vector<cv::Point3d> ray{{(p.x() - k(0, 2)) / k(0, 0), (p.y() - k(1, 2)) / k(0, 0), 1}};
  std::vector<cv::Point2d> image;
  if (c.fisheye) {
    cv::fisheye::projectPoints(ray, image, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, c.distortion_coefficients);
  } else {
    cv::projectPoints(ray, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, c.distortion_coefficients, image);
  }
  return Eigen::Vector2d(image[0].x, image[0].y);
}

std::string calibration_scratch(const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("rotkit-calibration-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

}  // namespace

TEST_CASE("undistort_segments inverts the lens model, for OpenCV's model and the fisheye", "[legoland][calibration]") {
  const demo::DemoScene scene = demo::render_demo_scene();
  for (const bool fisheye : {false, true}) {
    const CameraCalibration c = barrel(scene.io, fisheye);
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> x(10, 630), y(10, 470);
    std::vector<Segment> seen;
    std::vector<Segment> truth;
    for (int i = 0; i < 200; ++i) {
      const Segment s{Eigen::Vector2d(x(rng), y(rng)), Eigen::Vector2d(x(rng), y(rng))};
      truth.push_back(s);
      seen.push_back(Segment{distort(s.start, c), distort(s.end, c)});
    }
    const std::vector<Segment> undistorted = undistort_segments(seen, c);
    REQUIRE(undistorted.size() == truth.size());
    double worst = 0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      worst = std::max({worst, (undistorted[i].start - truth[i].start).norm(), (undistorted[i].end - truth[i].end).norm()});
      CHECK_FALSE(undistorted[i].covariance);  // none given, none made
    }
    CAPTURE(fisheye);
    CHECK(worst < 1e-6);
  }
  // no distortion: the identity
  CameraCalibration none = barrel(scene.io);
  none.distortion_coefficients.assign(5, 0.0);
  Segment s{Eigen::Vector2d(100, 80), Eigen::Vector2d(300, 140)};
  s.covariance = Eigen::Matrix2d{{0.04, 0.01}, {0.01, 0.09}};
  const Segment same = undistort_segments({s}, none)[0];
  CHECK((same.start - s.start).norm() < 1e-9);
  CHECK((same.end - s.end).norm() < 1e-9);
  REQUIRE(same.covariance);
  CHECK((*same.covariance - *s.covariance).norm() < 1e-6);
}

TEST_CASE("a segment's covariance is carried through the undistortion", "[legoland][calibration]") {
  // Monte Carlo: endpoints displaced across the seen segment by draws of its
  // covariance, undistorted; their displacements across the undistorted
  // segment have the covariance undistort_segments gives (within 6 %).
  const demo::DemoScene scene = demo::render_demo_scene();
  const CameraCalibration c = barrel(scene.io);
  Segment s{Eigen::Vector2d(40, 60), Eigen::Vector2d(220, 30)};  // near a corner: bent the most
  const Eigen::Matrix2d covariance{{0.09, 0.03}, {0.03, 0.16}};
  s.covariance = covariance;
  const Segment mean = undistort_segments({s}, c)[0];
  REQUIRE(mean.covariance);
  const Eigen::Vector2d t = (s.end - s.start).normalized(), nu(-t.y(), t.x());
  const Eigen::Vector2d t2 = (mean.end - mean.start).normalized(), nu2(-t2.y(), t2.x());
  const Eigen::Matrix2d root = covariance.llt().matrixL();
  std::mt19937_64 rng(11);
  std::normal_distribution<double> z;
  std::vector<Segment> drawn;
  std::vector<Eigen::Vector2d> draws;
  for (int i = 0; i < 4000; ++i) {
    const Eigen::Vector2d e = root * Eigen::Vector2d(z(rng), z(rng));
    drawn.push_back(Segment{s.start + e(0) * nu, s.end + e(1) * nu});
  }
  const std::vector<Segment> moved = undistort_segments(drawn, c);
  Eigen::Matrix2d sample = Eigen::Matrix2d::Zero();
  for (const Segment& m : moved) {
    const Eigen::Vector2d e((m.start - mean.start).dot(nu2), (m.end - mean.end).dot(nu2));
    sample += e * e.transpose() / double(moved.size());
  }
  CAPTURE(sample, *mean.covariance, covariance);
  CHECK_THAT(sample(0, 0), Catch::Matchers::WithinRel((*mean.covariance)(0, 0), 0.06));
  CHECK_THAT(sample(1, 1), Catch::Matchers::WithinRel((*mean.covariance)(1, 1), 0.06));
  CHECK_THAT(sample(0, 1), Catch::Matchers::WithinAbs((*mean.covariance)(0, 1), 0.1 * std::sqrt(sample(0, 0) * sample(1, 1))));
  // the lens magnifies nothing here as much as it bends: the covariance changed
  CHECK(std::abs((*mean.covariance)(0, 0) - covariance(0, 0)) > 0.05 * covariance(0, 0));
}

TEST_CASE("through a barrel lens, the calibration gives back the pinhole camera's rotation", "[legoland][calibration]") {
  const demo::DemoScene scene = demo::render_demo_scene();
  const CameraCalibration c = barrel(scene.io);
  const cv::Mat seen = through_lens(scene.image, c);
  const std::vector<Segment> segments = detect_segments(seen);
  const ManhattanEstimate bent = estimate_by_grouping(segments, scene.io);
  const ManhattanEstimate straight = estimate_by_grouping(undistort_segments(segments, c), c.interior_orientation());
  const ManhattanEstimate pinhole = estimate_by_grouping(detect_segments(scene.image), scene.io);
  REQUIRE(straight.ok());
  REQUIRE(pinhole.ok());
  const double bent_error = bent.ok() ? rotkit_synthetic::frame_error_deg(bent.rotation, scene.rotation) : 180;
  const double error = rotkit_synthetic::frame_error_deg(straight.rotation, scene.rotation);
  const double pinhole_error = rotkit_synthetic::frame_error_deg(pinhole.rotation, scene.rotation);
  CAPTURE(bent_error, error, pinhole_error);
  CHECK(bent_error > 1.0);  // the lens matters
  CHECK(error < std::max(0.3, 2 * pinhole_error));
  // and its covariance covers the error: NEES of the frame's difference
  const auto reduced = rotkit::FiniteGroup<double>::octahedral().reduce(straight.rotation.inverse() * scene.rotation);
  const rotkit::Rotationd aligned = straight.rotation * reduced.rotation;  // the truth, relabelled
  const Eigen::Vector3d d = (straight.rotation * aligned.inverse()).as_rotation_vector();
  CHECK(d.dot(straight.covariance.ldlt().solve(d)) < 16.3);
  // the canvas of the undistorted segments: the pinhole picture again, away from the borders
  const cv::Mat back = undistort_image(seen, c);
  REQUIRE(back.size() == scene.image.size());
  cv::Mat diff;
  cv::absdiff(back(cv::Rect(80, 60, 480, 360)), scene.image(cv::Rect(80, 60, 480, 360)), diff);
  CHECK(cv::mean(diff)[0] < 6);
}

TEST_CASE("read_calibration takes OpenCV's files, and invalid calibrations are invalid input",
          "[legoland][calibration][errors]") {
  const demo::DemoScene scene = demo::render_demo_scene();
  const CameraCalibration c = barrel(scene.io);
  for (const char* suffix : {".yml", ".json", ".xml"}) {
    const std::string path = calibration_scratch(std::string("camera") + suffix);
    {
      cv::FileStorage fs(path, cv::FileStorage::WRITE);
      fs << "image_width" << 640 << "image_height" << 480;
      fs << "camera_matrix" << cv::Mat(c.camera_matrix);
      fs << "distortion_coefficients" << cv::Mat(c.distortion_coefficients);
    }
    const CameraCalibration read = read_calibration(path);
    CHECK(read.camera_matrix == c.camera_matrix);
    CHECK(read.distortion_coefficients == c.distortion_coefficients);
    CHECK_FALSE(read.fisheye);
    CHECK_THROWS_AS(read_calibration(path, true), rotkit::invalid_input);  // 5 coefficients: no fisheye
  }
  // what OpenCV's files can hold wrong
  CHECK_THROWS_WITH(read_calibration(calibration_scratch("none.yml")), Catch::Matchers::Contains("is not a file"));
  const std::string partial = calibration_scratch("partial.yml");
  {
    cv::FileStorage fs(partial, cv::FileStorage::WRITE);
    fs << "camera_matrix" << cv::Mat(c.camera_matrix);
  }
  CHECK_THROWS_WITH(read_calibration(partial), Catch::Matchers::Contains("no distortion_coefficients"));
  const std::string garbage = calibration_scratch("garbage.yml");
  std::ofstream(garbage) << "camera_matrix: [not, a, matrix\n";
  CHECK_THROWS_AS(read_calibration(garbage), rotkit::invalid_input);
  // and in memory
  const char* where = "test";
  CameraCalibration bad = c;
  bad.distortion_coefficients.resize(6);
  CHECK_THROWS_WITH(bad.validate(where), Catch::Matchers::Contains("4, 5, 8, 12 or 14") && Catch::Matchers::Contains("not 6"));
  bad = c;
  bad.distortion_coefficients[1] = std::nan("");
  CHECK_THROWS_WITH(bad.validate(where), Catch::Matchers::Contains("not finite"));
  bad = c;
  bad.camera_matrix(0, 1) = 0.5;  // skew
  CHECK_THROWS_WITH(bad.validate(where), Catch::Matchers::Contains("camera matrix"));
  bad = c;
  bad.camera_matrix(1, 1) = -1;
  CHECK_THROWS_AS(undistort_segments({}, bad), rotkit::invalid_input);
  CHECK_THROWS_AS(undistort_image(scene.image, bad), rotkit::invalid_input);
  CHECK_THROWS_WITH(undistort_segments({Segment{Eigen::Vector2d(std::nan(""), 0), Eigen::Vector2d(1, 1)}}, c),
                    Catch::Matchers::Contains("not finite"));
  CHECK(undistort_segments({}, c).empty());
}
