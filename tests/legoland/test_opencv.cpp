// rotkit::opencv: LSD detection on drawn pictures, the Vec4f conversions,
// and the overlay (issue #6).

#include <catch2/catch.hpp>

#include <rotkit/errors.hpp>
#include <rotkit/legoland/grouping.hpp>
#include <rotkit/legoland/opencv.hpp>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>

#include "support/scene.hpp"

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
    CHECK(s.length() >= LsdOptions().min_length);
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

  LsdOptions strict;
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
  const rotkit_test::Scene scene = rotkit_test::make_scene(rng);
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
