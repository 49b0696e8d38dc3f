// rotkit::legoland::refit_segment (line_refit.hpp), through the OpenCV
// adapter's refine_segments: rendered step edges of known sub-pixel position
// and angle, sharp and blurred, with and without noise; the refit's error
// must be within its covariance (Monte Carlo NEES).

#include "support/catch.hpp"

#include <rotkit/errors.hpp>
#include <rotkit/legoland/line_refit.hpp>
#include <rotkit/legoland/opencv.hpp>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

using namespace rotkit::legoland;

namespace {

/// A straight step edge through `centre` along angle `theta`, dark (60) to
/// bright (180), rendered by area averaging over 8 × 8 samples per pixel
/// (only where the edge crosses the pixel: one whose centre is more than
/// 0.75 px from it lies wholly on one side), then blurred by a Gaussian of
/// σ `blur` and given noise of σ `noise` grey levels (8 bit, pixel centres
/// at integers).
cv::Mat render_edge(const Eigen::Vector2d& centre, double theta, double blur, double noise, std::mt19937_64& rng) {
  constexpr int width = 160, height = 120, samples = 8;
  const Eigen::Vector2d nu(-std::sin(theta), std::cos(theta));
  cv::Mat image(height, width, CV_32F);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double distance = (Eigen::Vector2d(x, y) - centre).dot(nu);
      if (std::abs(distance) > 0.75) {
        image.at<float>(y, x) = distance > 0 ? 180.0f : 60.0f;
        continue;
      }
      int bright = 0;
      for (int j = 0; j < samples; ++j) {
        for (int i = 0; i < samples; ++i) {
          const Eigen::Vector2d p(x + (i + 0.5) / samples - 0.5, y + (j + 0.5) / samples - 0.5);
          bright += (p - centre).dot(nu) > 0 ? 1 : 0;
        }
      }
      image.at<float>(y, x) = float(60 + 120.0 * bright / (samples * samples));
    }
  }
  if (blur > 0) cv::GaussianBlur(image, image, cv::Size(0, 0), blur);
  std::normal_distribution<double> draw(0, noise);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) image.at<float>(y, x) += float(draw(rng));
  }
  cv::Mat out;
  image.convertTo(out, CV_8U);
  return out;
}

/// The displacements (across the refitted segment, along its ν) that would
/// put its endpoints on the true line through `centre` with normal `nu`.
Eigen::Vector2d endpoint_errors(const Segment& s, const Eigen::Vector2d& centre, const Eigen::Vector2d& nu) {
  const Eigen::Vector2d t = (s.end - s.start).normalized(), across(-t.y(), t.x());
  return Eigen::Vector2d(-(s.start - centre).dot(nu), -(s.end - centre).dot(nu)) / across.dot(nu);
}

struct MonteCarlo {
  double median_nees = 0, mean_nees = 0, rms_offset = 0;
  int failed = 0;
};

/// Refits a detector-like segment (up to 0.7 px off and 1° turned) on many
/// rendered edges at random sub-pixel positions and angles.
MonteCarlo refit_trials(double blur, double noise, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::vector<double> nees;
  double offsets = 0;
  MonteCarlo mc;
  constexpr int trials = 120;
  for (int k = 0; k < trials; ++k) {
    const Eigen::Vector2d centre(80 + 0.5 * unit(rng), 60 + 0.5 * unit(rng));
    const double theta = 0.6 * unit(rng) + (k % 2) * rotkit::kPi / 2;  // mostly horizontal, mostly vertical
    const cv::Mat image = render_edge(centre, theta, blur, noise, rng);
    const Eigen::Vector2d nu(-std::sin(theta), std::cos(theta));
    const double off = 0.7 * unit(rng), turn = 1.0 * rotkit::kDegree * unit(rng);
    const Eigen::Vector2d t(std::cos(theta + turn), std::sin(theta + turn));
    const Segment detected{centre + off * nu - 35 * t, centre + off * nu + 35 * t};
    const Segment refit = refine_segments(image, {detected})[0];
    if (!refit.covariance) {
      ++mc.failed;
      continue;
    }
    const Eigen::Vector2d e = endpoint_errors(refit, centre, nu);
    nees.push_back(e.dot(refit.covariance->inverse() * e));
    offsets += 0.25 * (e[0] + e[1]) * (e[0] + e[1]);
  }
  std::sort(nees.begin(), nees.end());
  mc.median_nees = nees.empty() ? 0 : nees[nees.size() / 2];
  for (double n : nees) mc.mean_nees += n / double(nees.size());
  mc.rms_offset = nees.empty() ? 0 : std::sqrt(offsets / double(nees.size()));
  return mc;
}

}  // namespace

TEST_CASE("the refit finds a rendered edge to a few hundredths of a pixel, within its covariance", "[legoland][refit]") {
  // χ²₂: median 1.39, mean 2. The covariance's correlation correction is
  // an approximation (its AR(1) inflation is pessimistic for the sharpest
  // edges: median 0.57), so the bounds are a factor of about three below
  // and two above.
  struct Case {
    double blur, noise, max_rms;
  };
  for (const Case c : {Case{0.0, 2.0, 0.02}, Case{1.0, 2.0, 0.03}, Case{1.0, 8.0, 0.06}, Case{2.0, 8.0, 0.15}}) {
    const MonteCarlo mc = refit_trials(c.blur, c.noise, 4242);
    CAPTURE(c.blur, c.noise, mc.median_nees, mc.mean_nees, mc.rms_offset, mc.failed);
    CHECK(mc.failed == 0);
    CHECK(mc.rms_offset < c.max_rms);
    CHECK(mc.median_nees > 0.45);
    CHECK(mc.median_nees < 2.8);
    CHECK(mc.mean_nees < 4.0);
  }
}

TEST_CASE("the refit's error grows with noise and its covariance with it", "[legoland][refit]") {
  const MonteCarlo quiet = refit_trials(1.0, 1.0, 7), noisy = refit_trials(1.0, 12.0, 7);
  CAPTURE(quiet.rms_offset, noisy.rms_offset);
  CHECK(noisy.rms_offset > 3 * quiet.rms_offset);
  // the covariance grows with the error: honest at both noise levels (χ²₂'s
  // median is 1.39), neither pessimistic nor optimistic beyond the refit's
  // model of a step edge
  CHECK(quiet.median_nees > 0.45);
  CHECK(quiet.median_nees < 2.8);
  CHECK(noisy.median_nees > 0.45);
  CHECK(noisy.median_nees < 2.8);
}

TEST_CASE("the refit moves a segment onto its edge and reports the edge's extent", "[legoland][refit]") {
  std::mt19937_64 rng(11);
  // Horizontal edge at y = 60.3 across the whole picture; the detector's
  // segment is 1 px off and stops 2 px short of where it starts.
  const cv::Mat image = render_edge(Eigen::Vector2d(80, 60.3), 0, 1.0, 1.0, rng);
  const Segment refit = refine_segments(image, {Segment{Eigen::Vector2d(40, 61.3), Eigen::Vector2d(120, 61.3)}})[0];
  REQUIRE(refit.covariance);
  CHECK_THAT(refit.start.y(), Catch::Matchers::WithinAbs(60.3, 0.05));
  CHECK_THAT(refit.end.y(), Catch::Matchers::WithinAbs(60.3, 0.05));
  // the supported extent reaches `extension` (3 px) beyond each end
  CHECK_THAT(refit.start.x(), Catch::Matchers::WithinAbs(37, 1e-9));
  CHECK_THAT(refit.end.x(), Catch::Matchers::WithinAbs(123, 1e-9));
  const Eigen::Matrix2d& c = *refit.covariance;
  CHECK(c(0, 0) > 0);
  CHECK(c(0, 1) * c(0, 1) <= c(0, 0) * c(1, 1));
}

TEST_CASE("a segment where no edge is keeps its position and has no covariance", "[legoland][refit]") {
  const cv::Mat flat(120, 160, CV_8UC1, cv::Scalar(128));
  const Segment s{Eigen::Vector2d(20, 30), Eigen::Vector2d(120, 70)};
  const Segment kept = refine_segments(flat, {s})[0];
  CHECK(kept.start == s.start);
  CHECK(kept.end == s.end);
  CHECK(!kept.covariance);
  // ... and so does one whose edge is further off than the search reaches
  std::mt19937_64 rng(3);
  const cv::Mat edge = render_edge(Eigen::Vector2d(80, 60), 0, 1.0, 1.0, rng);
  CHECK(!refine_segments(edge, {Segment{Eigen::Vector2d(20, 66), Eigen::Vector2d(140, 66)}})[0].covariance);
}

TEST_CASE("refit options out of range are rejected", "[legoland][refit]") {
  const cv::Mat image(40, 40, CV_8UC1, cv::Scalar(0));
  const std::vector<Segment> one{Segment{Eigen::Vector2d(1, 1), Eigen::Vector2d(30, 30)}};
  RefitOptions bad;
  bad.search_halfwidth = 0;
  CHECK_THROWS_WITH(refine_segments(image, one, bad), Catch::Contains("search_halfwidth"));
  bad = RefitOptions();
  bad.min_support = 1.5;
  CHECK_THROWS_WITH(refine_segments(image, one, bad), Catch::Contains("min_support"));
  bad = RefitOptions();
  bad.max_angle_deg = 90;
  CHECK_THROWS_AS(refine_segments(image, one, bad), rotkit::invalid_input);
  CHECK_THROWS_WITH(refine_segments(image, one, RefitOptions(), 0.0), Catch::Contains("gradient_sigma"));
  CHECK_THROWS_AS(refine_segments(cv::Mat(), one), rotkit::invalid_input);
  // refit_segment itself, on a gradient field of its own
  const std::vector<float> zeros(16, 0.0f);
  const GradientView<float> view{zeros.data(), zeros.data(), 4, 4, 4, 1.0};
  bad = RefitOptions();
  bad.min_points = 2;
  CHECK_THROWS_WITH(refit_segment(view, one[0], bad), Catch::Contains("refit_segment") && Catch::Contains("min_points"));
  CHECK_NOTHROW(refit_segment(view, one[0], RefitOptions()));
}
