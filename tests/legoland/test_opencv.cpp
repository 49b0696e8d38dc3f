// rotkit::opencv: detection (LSD and EDLines, refitted) on drawn pictures
// and on the demo scene at several sizes, the Vec4f conversions, and the
// overlay.

#include "support/catch.hpp"

#include <rotkit/constants.hpp>
#include <rotkit/errors.hpp>
#include <rotkit/groups.hpp>
#include <rotkit/legoland/grouping.hpp>
#include <rotkit/legoland/opencv.hpp>

#include <opencv2/imgproc.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <random>

#include <rotkit/legoland/demo_scene.hpp>
#include "synthetic/scene.hpp"

using namespace rotkit::legoland;

namespace {

/// A white axis-parallel rectangle, corners (60, 50) and (260, 170), on black.
cv::Mat rectangle_picture() {
  cv::Mat image(240, 320, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::rectangle(image, cv::Point(60, 50), cv::Point(260, 170), cv::Scalar(255, 255, 255), cv::FILLED);
  return image;
}

/// Is the segment along one of the rectangle's sides, within `tol` pixels?
bool on_a_side(const Segment& s, double tol) {
  const auto near = [tol](double a, double b) { return std::abs(a - b) < tol; };
  const bool horizontal = near(s.start.y(), s.end.y()) && (near(s.start.y(), 50) || near(s.start.y(), 170));
  const bool vertical = near(s.start.x(), s.end.x()) && (near(s.start.x(), 60) || near(s.start.x(), 260));
  return horizontal || vertical;
}

}  // namespace

TEST_CASE("Vec4f conversions keep the endpoints", "[legoland][opencv]") {
  const Segment s = segment_from(cv::Vec4f(1.5f, 2.25f, -3.0f, 400.0f));
  CHECK(s.start == Eigen::Vector2d(1.5, 2.25));
  CHECK(s.end == Eigen::Vector2d(-3.0, 400.0));
  const std::vector<Segment> all = segments_from({cv::Vec4f(0, 0, 1, 1), cv::Vec4f(2, 3, 4, 5)});
  REQUIRE(all.size() == 2);
  CHECK(all[1].end == Eigen::Vector2d(4, 5));
  CHECK(segments_from({}).empty());
}

TEST_CASE("LSD finds the sides of a rectangle, in any channel layout and depth", "[legoland][opencv]") {
  const cv::Mat colour = rectangle_picture();
  const std::vector<Segment> found = detect_segments(colour);
  REQUIRE(found.size() >= 4);
  double total = 0;
  for (const Segment& s : found) {
    CHECK(on_a_side(s, 2.0));
    CHECK(s.length() >= DetectorOptions().min_length);
    total += s.length();
  }
  // The perimeter is 2 (200 + 120) = 640 px; LSD finds most of it (an edge
  // may come out once or, on both sides of the step, twice).
  CHECK(total > 0.9 * 640);

  cv::Mat gray, bgra, gray16, grayf;
  cv::cvtColor(colour, gray, cv::COLOR_BGR2GRAY);
  cv::cvtColor(colour, bgra, cv::COLOR_BGR2BGRA);
  gray.convertTo(gray16, CV_16U, 257.0);
  gray.convertTo(grayf, CV_32F, 1.0 / 255.0);
  for (const cv::Mat& variant : {gray, bgra, gray16, grayf}) CHECK(detect_segments(variant).size() == found.size());

  DetectorOptions strict;
  strict.min_length = 150;  // only the two long sides remain
  const std::vector<Segment> long_ones = detect_segments(colour, strict);
  REQUIRE(!long_ones.empty());
  for (const Segment& s : long_ones) CHECK(s.length() >= 150);
  CHECK(long_ones.size() < found.size());
}

TEST_CASE("detection of an image without edges is empty, malformed images are rejected", "[legoland][opencv]") {
  CHECK(detect_segments(cv::Mat(100, 100, CV_8UC1, cv::Scalar(128))).empty());
  CHECK(detect_segments(cv::Mat(1, 1, CV_8UC3, cv::Scalar(1, 2, 3))).empty());
  CHECK_THROWS_AS(detect_segments(cv::Mat()), rotkit::invalid_input);
  CHECK_THROWS_WITH(detect_segments(cv::Mat(10, 10, CV_8UC2)), Catch::Contains("1, 3 or 4 channels"));
}

TEST_CASE("the overlay colours segments by label and keeps the picture's size", "[legoland][opencv]") {
  std::mt19937_64 rng(5);
  const rotkit_synthetic::Scene scene = rotkit_synthetic::make_scene(rng);
  const ManhattanEstimate e = estimate_by_grouping(scene.segments, scene.io);
  REQUIRE(e.ok());

  cv::Mat picture(480, 640, CV_8UC1, cv::Scalar(0));
  draw_overlay(picture, scene.segments, e, scene.io);
  CHECK(picture.cols == 640);
  CHECK(picture.rows == 480);
  CHECK(picture.type() == CV_8UC3);
  // Direction 1 is drawn red (BGR 40, 40, 230): look at the midpoint of a
  // segment labelled 1, away from the legend and other segments' ends.
  bool red_seen = false;
  for (std::size_t i = 0; i < scene.segments.size() && !red_seen; ++i) {
    if (e.labels[i] != 1) continue;
    const Eigen::Vector2d m = 0.5 * (scene.segments[i].start + scene.segments[i].end);
    if (m.x() < 180 && m.y() < 90) continue;  // the legend
    const cv::Vec3b px = picture.at<cv::Vec3b>(int(std::lround(m.y())), int(std::lround(m.x())));
    red_seen = px[2] > 150 && px[0] < 120 && px[1] < 120;
  }
  CHECK(red_seen);

  cv::Mat bad(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  std::vector<Segment> fewer(scene.segments.begin(), scene.segments.end() - 1);
  CHECK_THROWS_WITH(draw_overlay(bad, fewer, e, scene.io), Catch::Contains("labels for"));
  cv::Mat empty;
  CHECK_THROWS_AS(draw_overlay(empty, scene.segments, e, scene.io), rotkit::invalid_input);
  // options out of range are invalid input naming the option (OpenCV threw
  // its own exception for a thickness of 0), and the picture is left alone
  OverlayOptions thin;
  thin.thickness = 0;
  cv::Mat untouched(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  CHECK_THROWS_WITH(draw_overlay(untouched, scene.segments, e, scene.io, thin), Catch::Contains("OverlayOptions::thickness"));
  CHECK(cv::countNonZero(untouched.reshape(1)) == 0);
  OverlayOptions band;
  band.principal_distance_sigma = -1;
  CHECK_THROWS_AS(draw_overlay(untouched, scene.segments, e, scene.io, band), rotkit::invalid_input);

  // A horizon given (the command line's, the Atlanta estimate's) is the one
  // drawn: a level line at y = 400, in the horizon's colour (BGR 0, 220, 255).
  OverlayOptions given;
  given.legend = false;
  given.vanishing_points = false;
  given.drawn_horizon = Horizon{};
  given.drawn_horizon->line = Eigen::Vector3d(0, 1, -400);
  ManhattanEstimate bare = e;  // its rotation, none of its segments
  bare.labels.clear();
  bare.other_directions.clear();
  cv::Mat level(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  draw_overlay(level, {}, bare, scene.io, given);
  const cv::Vec3b on = level.at<cv::Vec3b>(400, 320), off = level.at<cv::Vec3b>(300, 320);
  CHECK((on[0] < 60 && on[1] > 150 && on[2] > 200));
  CHECK(off == cv::Vec3b(0, 0, 0));

  // No estimate: the segments are drawn grey (BGR 150, 150, 150) and nothing
  // else fails. The legend alone draws ~40 800 non-zero pixels, so look at
  // the segments' midpoints outside it.
  ManhattanEstimate none;
  cv::Mat grey(480, 640, CV_8UC3, cv::Scalar(0, 0, 0));
  draw_overlay(grey, scene.segments, none, scene.io);
  int looked = 0, grey_midpoints = 0;
  for (const Segment& segment : scene.segments) {
    const Eigen::Vector2d m = 0.5 * (segment.start + segment.end);
    if (m.x() < 180 && m.y() < 90) continue;  // the legend
    const cv::Vec3b px = grey.at<cv::Vec3b>(int(std::lround(m.y())), int(std::lround(m.x())));
    ++looked;
    grey_midpoints += px[0] == px[1] && px[1] == px[2] && px[0] > 60 ? 1 : 0;  // grey, antialiased
  }
  CAPTURE(looked, grey_midpoints);
  REQUIRE(looked > 10);
  CHECK(grey_midpoints >= looked * 9 / 10);
}

namespace {

/// The angle (degrees) between an estimate and the scene's truth, modulo
/// the octahedral ambiguity.
double error_deg(const ManhattanEstimate& e, const rotkit::legoland::demo::DemoScene& scene) {
  return rotkit_synthetic::frame_error_deg(e.rotation, scene.rotation);
}

}  // namespace

TEST_CASE("both detectors, refitted, find the demo scene's rotation", "[legoland][opencv][detectors]") {
  const rotkit::legoland::demo::DemoScene scene = rotkit::legoland::demo::render_demo_scene();
  for (const Detector detector : {Detector::lsd, Detector::edlines}) {
    DetectorOptions options;
    options.detector = detector;
    const Detection found = detect_segments_counted(scene.image, options);
    CAPTURE(to_string(detector), found.detected, found.refitted, found.segments.size());
    CHECK(found.scale == 1);
    CHECK(found.detected > 100);
    // most segments of a rendered scene lie on an edge the refit supports
    CHECK(found.refitted > found.detected * 8 / 10);
    int with_covariance = 0;
    for (const Segment& s : found.segments) {
      CHECK(s.length() >= options.min_length);
      with_covariance += s.covariance ? 1 : 0;
    }
    // a refitted segment is dropped when its supported extent is shorter
    // than min_length; every other one keeps its covariance
    CHECK(with_covariance <= found.refitted);
    CHECK(int(found.segments.size()) - with_covariance == found.detected - found.refitted);
    const ManhattanEstimate e = estimate_by_grouping(found.segments, scene.io);
    REQUIRE(e.ok());
    CHECK(error_deg(e, scene) < 0.5);
  }
  CHECK(detector_from_string("edlines") == Detector::edlines);
  CHECK_THROWS_WITH(detector_from_string("canny"), Catch::Contains("unknown detector 'canny'"));
  DetectorOptions unrefined;
  unrefined.refine = false;
  for (const Segment& s : detect_segments(scene.image, unrefined)) CHECK(!s.covariance);
}

TEST_CASE("the same scene at 0.3 to 7.7 megapixels, sharp or blurred, gives the same rotation within its sigma",
          "[legoland][opencv][scale]") {
  struct Size {
    int width;
    double blur;  // Gaussian σ in the picture's pixels, as an upscaled or soft photograph
  };
  for (const Size size : {Size{640, 0}, Size{1600, 0}, Size{1600, 2.5}, Size{3200, 0}, Size{3200, 5}}) {
    rotkit::legoland::demo::DemoScene scene = rotkit::legoland::demo::render_demo_scene(size.width, size.width * 3 / 4);
    if (size.blur > 0) cv::GaussianBlur(scene.image, scene.image, cv::Size(0, 0), size.blur);
    const Detection found = detect_segments_counted(scene.image);
    const double pixels = double(scene.image.cols) * scene.image.rows;
    CAPTURE(size.width, size.blur, found.scale, found.segments.size());
    CHECK_THAT(found.scale, Catch::Matchers::WithinRel(std::min(1.0, std::sqrt(DetectorOptions().max_working_pixels / pixels)), 1e-12));
    for (const Segment& s : found.segments) {
      // in the input's pixels
      CHECK(s.start.x() >= -1);
      CHECK(s.start.x() <= scene.image.cols);
    }
    const ManhattanEstimate e = estimate_by_grouping(found.segments, scene.io);
    REQUIRE(e.ok());
    const double error = error_deg(e, scene);
    // the covariance's σ of the largest axis, in degrees
    const double sigma = std::sqrt(e.covariance.eigenvalues().real().maxCoeff()) / rotkit::kDegree;
    CAPTURE(error, sigma);
    CHECK(error < 0.5);
    CHECK(error < 4 * sigma);
  }
}

TEST_CASE("detector options out of range are rejected", "[legoland][opencv]") {
  const cv::Mat image = rectangle_picture();
  DetectorOptions bad;
  bad.min_length = -1;
  CHECK_THROWS_WITH(detect_segments(image, bad), Catch::Contains("min_length"));
  bad = DetectorOptions();
  bad.max_working_pixels = 10;
  CHECK_THROWS_WITH(detect_segments(image, bad), Catch::Contains("max_working_pixels"));
  bad = DetectorOptions();
  bad.gradient_sigma = std::nan("");
  CHECK_THROWS_WITH(detect_segments(image, bad), Catch::Contains("gradient_sigma"));
  bad = DetectorOptions();
  bad.refit.min_points = 1;
  CHECK_THROWS_WITH(detect_segments(image, bad), Catch::Contains("min_points"));
  bad = DetectorOptions();
  bad.lsd.scale = 0;
  CHECK_THROWS_WITH(detect_segments(image, bad), Catch::Contains("LsdOptions::scale"));
  bad = DetectorOptions();
  bad.lsd.density_threshold = 2;
  CHECK_THROWS_WITH(detect_segments(image, bad), Catch::Contains("density_threshold"));
}

TEST_CASE("the upright picture of the demo has its verticals vertical, and without an estimate there is none",
          "[legoland][opencv][upright]") {
  const demo::DemoScene scene = demo::render_demo_scene();
  const std::vector<Segment> segments = detect_segments(scene.image);
  const ManhattanEstimate e = estimate_by_grouping(segments, scene.io);
  REQUIRE(e.ok());
  auto vertical_tilts = [](const std::vector<Segment>& segments, double min_length = 30) {
    std::vector<double> tilts;  // degrees from the image's vertical, of the near-vertical segments
    for (const Segment& s : segments) {
      const Eigen::Vector2d d = s.end - s.start;
      const double tilt = std::atan2(std::abs(d.x()), std::abs(d.y())) / rotkit::kDegree;
      if (tilt < 12 && s.length() > min_length) tilts.push_back(tilt);
    }
    std::sort(tilts.begin(), tilts.end());
    return tilts;
  };
  const std::vector<double> before = vertical_tilts(detect_segments(scene.image));
  const cv::Mat upright = upright_image(scene.image, e, scene.io, UprightMode::vertical);
  const std::vector<double> after = vertical_tilts(detect_segments(upright));
  REQUIRE(before.size() > 10);
  REQUIRE(after.size() > 10);
  CAPTURE(before[before.size() / 2], after[after.size() / 2]);
  CHECK(before[before.size() / 2] > 1.5);  // the demo camera is tilted: its verticals converge
  CHECK(after[after.size() / 2] < 0.3);
  // the segments of the estimate's vertical, mapped by the homography: all upright
  const Upright geometry = upright_homography(e.rotation, scene.io, ImageSize{640, 480}, UprightMode::vertical);
  const int vertical = vertical_column(e.rotation.as_matrix());
  std::vector<Segment> mapped;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    if (e.labels[i] != vertical + 1) continue;
    mapped.push_back(Segment{(geometry.homography * segments[i].start.homogeneous()).hnormalized(),
                             (geometry.homography * segments[i].end.homogeneous()).hnormalized()});
  }
  const std::vector<double> labelled = vertical_tilts(mapped), long_ones = vertical_tilts(mapped, 100);
  REQUIRE(labelled.size() > 10);
  REQUIRE(long_ones.size() >= 4);
  CAPTURE(labelled[labelled.size() / 2], long_ones.back());
  CHECK(labelled[labelled.size() / 2] < 0.2);
  // the long ones, whose direction their endpoints fix to a fraction of a
  // degree, all of them (short ones stray by their own noise, up to 3σ)
  CHECK(long_ones.back() < 0.5);
  // level: the same size as the homography says, the picture rolled only
  const Upright level = upright_homography(e.rotation, scene.io, ImageSize{640, 480}, UprightMode::level);
  const cv::Mat rolled = upright_image(scene.image, e, scene.io, UprightMode::level);
  CHECK(rolled.cols == level.size.width);
  CHECK(rolled.rows == level.size.height);
  // an estimate without a frame gives none
  ManhattanEstimate none = e;
  none.status = Status::no_structure;
  CHECK_THROWS_WITH(upright_image(scene.image, none, scene.io, UprightMode::vertical),
                    Catch::Matchers::Contains("no_structure"));
}
