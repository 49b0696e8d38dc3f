// The tracker on a rendered sequence of the demo scene (exact truth): a
// camera turning 6° over 30 frames, motion blur, two frames with no building
// (the sky), EDLines with the refit, as a video would be tracked.

#include <rotkit/legoland/demo_scene.hpp>
#include <rotkit/legoland/grouping.hpp>
#include <rotkit/legoland/opencv.hpp>
#include <rotkit/legoland/tracker.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "support/catch.hpp"
#include "synthetic/scene.hpp"
#include "synthetic/sequence.hpp"

using namespace rotkit::legoland;
using rotkit::kDegree;
using rotkit::Rotationd;

namespace {

/// A horizontal motion blur of `length` pixels (a camera panning during
/// the exposure).
cv::Mat motion_blurred(const cv::Mat& image, int length) {
  cv::Mat kernel = cv::Mat::zeros(length, length, CV_32F);
  for (int i = 0; i < length; ++i) kernel.at<float>(length / 2, i) = 1.0f / float(length);
  cv::Mat out;
  cv::filter2D(image, out, -1, kernel);
  return out;
}

double rendered_median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

TEST_CASE("Tracker on a rendered video: every frame within 0.5 degrees after the first frame's error, 0.1 in median, better than each frame alone, sky frames predicted within their covariance, NEES honest", "[legoland][tracker]") {
  constexpr int frames = 30;
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1, 0.2).normalized();
  TrackerOptions options;
  // the render is exactly orthogonal: no building's departure from it
  options.estimator.grouping.refinement.direction_sigma_deg = 0;
  Tracker tracker(options);
  DetectorOptions detector;
  detector.detector = Detector::edlines;
  Rotationd columns, first_error;
  std::vector<double> errors, singles, nees;
  for (int t = 0; t < frames; ++t) {
    INFO("frame " << t);
    const double angle = 6 * kDegree * 0.5 * (1 - std::cos(rotkit::kPi * t / (frames - 1)));
    const demo::DemoScene scene = demo::render_demo_scene(640, 480, 7, Rotationd::from_axis_angle(axis, angle));
    const bool sky = t == 15 || t == 16;
    const cv::Mat image = sky ? cv::Mat(480, 640, CV_8UC3, cv::Scalar(235, 215, 190)) : motion_blurred(scene.image, 5);
    const std::vector<Segment> segments = detect_segments(image, detector);
    const TrackedEstimate e = tracker.track(segments, scene.io);
    if (t == 0) {
      REQUIRE(e.status == TrackStatus::reacquired);
      columns = rotkit_synthetic::columns_of(e.rotation, scene.rotation);
      first_error = e.rotation * (scene.rotation * columns).inverse();
    } else {
      CHECK(e.status == (sky ? TrackStatus::predicted : TrackStatus::tracked));
    }
    // the truth in the first frame's columns, with the first frame's error
    const Rotationd truth = first_error * (scene.rotation * columns);
    const Eigen::Vector3d d = (truth * e.rotation.inverse()).as_rotation_vector();
    const double error = d.norm() / kDegree;
    CHECK(error < 0.5);
    errors.push_back(error);
    // against the absolute truth, as the covariance is
    const Eigen::Vector3d a = ((scene.rotation * columns) * e.rotation.inverse()).as_rotation_vector();
    nees.push_back(a.dot(e.covariance.ldlt().solve(a)));
    if (sky) {
      CHECK(nees.back() < 16.27);
    } else {
      const ManhattanEstimate single = estimate_by_grouping(segments, scene.io, options.estimator.grouping);
      REQUIRE(single.ok());
      singles.push_back(rotkit_synthetic::frame_error_deg(single.rotation, scene.rotation));
    }
  }
  // measured: median 0.040° (each frame alone 0.100°), worst 0.122°; NEES 2.2
  CHECK(rendered_median(errors) < 0.1);
  CHECK(rendered_median(errors) < rendered_median(singles));
  CHECK(rendered_median(nees) > 1.5);
  CHECK(rendered_median(nees) < 3.5);
}
