#pragma once
// rotkit::legoland — the OpenCV adapter: segment detection with OpenCV's LSD,
// conversion from cv::Vec4f, and an overlay picture of an estimate. This is
// the only rotkit header that needs OpenCV (target rotkit::opencv).

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "rotkit/detail/checks.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/legoland/horizon.hpp"
#include "rotkit/legoland/refinement.hpp"

namespace rotkit {
namespace legoland {

/// Options of detect_segments: OpenCV's LSD parameters (their defaults are
/// LSD's) and a minimum length.
struct LsdOptions {
  double min_length = 20.0;  ///< pixels; shorter segments are dropped
  double scale = 0.8;        ///< image scale for the Gaussian pyramid
  double sigma_scale = 0.6;  ///< Gaussian σ = sigma_scale / scale
  double quant = 2.0;        ///< bound on the quantisation error of the gradient norm
  double angle_threshold_deg = 22.5;
  double log_eps = 0.0;      ///< detection threshold −log10(NFA)
  double density_threshold = 0.7;
  int bins = 1024;
};

/// The segment of a cv::Vec4f (x1, y1, x2, y2), as LSD returns them.
inline Segment segment_from(const cv::Vec4f& v) {
  return Segment{Eigen::Vector2d(v[0], v[1]), Eigen::Vector2d(v[2], v[3])};
}

inline std::vector<Segment> segments_from(const std::vector<cv::Vec4f>& lines) {
  std::vector<Segment> out;
  out.reserve(lines.size());
  for (const cv::Vec4f& v : lines) out.push_back(segment_from(v));
  return out;
}

/// Straight segments of an image (1, 3 or 4 channels, 8 or 16 bit or float)
/// by OpenCV's Line Segment Detector, at least `min_length` long. Throws
/// invalid_input for an empty image or an unsupported depth.
inline std::vector<Segment> detect_segments(const cv::Mat& image, const LsdOptions& options = LsdOptions()) {
  const char* where = "legoland::detect_segments";
  if (image.empty()) rotkit::detail::fail(where, "the image is empty");
  if (image.channels() != 1 && image.channels() != 3 && image.channels() != 4) {
    rotkit::detail::fail(where, "the image must have 1, 3 or 4 channels, got " + std::to_string(image.channels()));
  }
  cv::Mat gray = image;
  if (image.channels() == 3) cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  if (image.channels() == 4) cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  if (gray.depth() != CV_8U) {
    double lo = 0, hi = 0;
    cv::minMaxLoc(gray, &lo, &hi);
    cv::Mat scaled;
    gray.convertTo(scaled, CV_8U, hi > lo ? 255.0 / (hi - lo) : 1.0, hi > lo ? -lo * 255.0 / (hi - lo) : 0.0);
    gray = scaled;
  }
  const cv::Ptr<cv::LineSegmentDetector> lsd =
      cv::createLineSegmentDetector(cv::LSD_REFINE_STD, options.scale, options.sigma_scale, options.quant,
                                    options.angle_threshold_deg, options.log_eps, options.density_threshold,
                                    options.bins);
  std::vector<cv::Vec4f> lines;
  lsd->detect(gray, lines);
  std::vector<Segment> out;
  out.reserve(lines.size());
  for (const cv::Vec4f& v : lines) {
    const Segment s = segment_from(v);
    if (s.length() >= options.min_length) out.push_back(s);
  }
  return out;
}

namespace detail {

inline cv::Point2d to_cv(const Eigen::Vector2d& p) { return cv::Point2d(p.x(), p.y()); }

/// Clips the homogeneous image line l (l·(x, y, 1) = 0) to the rectangle;
/// false when it misses it.
inline bool clip_line(const Eigen::Vector3d& l, double width, double height, cv::Point2d& a, cv::Point2d& b) {
  std::vector<cv::Point2d> hits;
  auto add = [&](double x, double y) {
    if (x >= -1e-9 && x <= width + 1e-9 && y >= -1e-9 && y <= height + 1e-9) hits.emplace_back(x, y);
  };
  if (std::abs(l.y()) > 1e-12) {
    add(0, -l.z() / l.y());
    add(width, -(l.z() + l.x() * width) / l.y());
  }
  if (std::abs(l.x()) > 1e-12) {
    add(-l.z() / l.x(), 0);
    add(-(l.z() + l.y() * height) / l.x(), height);
  }
  if (hits.size() < 2) return false;
  a = hits[0];
  b = hits[1];
  for (const cv::Point2d& h : hits) {
    if (cv::norm(h - a) > cv::norm(b - a)) b = h;
  }
  return cv::norm(b - a) > 1;
}

}  // namespace detail

/// Options of draw_overlay.
struct OverlayOptions {
  int thickness = 2;
  bool legend = true;
  bool horizon = true;
  bool vanishing_points = true;
  /// σ of the principal distance (pixels) for the horizon's 1σ band; 0: c known.
  double principal_distance_sigma = 0;
};

/// Draws an estimate over `image` (converted to 3-channel BGR if needed):
/// segments coloured by their direction label (1 red, 2 green, 3 blue,
/// background grey; the segments of other directions outside the frame,
/// estimate.other_directions, magenta), the vanishing points that lie in or near the image,
/// the horizon — the vanishing line of the plane ⊥ the direction closest to
/// the image's vertical — where it crosses the image, and a legend. Throws
/// invalid_input when labels and segments differ in number.
inline void draw_overlay(cv::Mat& image, const std::vector<Segment>& segments, const ManhattanEstimate& estimate,
                         const InteriorOrientation& io, const OverlayOptions& options = OverlayOptions()) {
  const char* where = "legoland::draw_overlay";
  if (image.empty()) rotkit::detail::fail(where, "the image is empty");
  if (!estimate.labels.empty() && estimate.labels.size() != segments.size()) {
    rotkit::detail::fail(where, "the estimate has " + std::to_string(estimate.labels.size()) + " labels for " +
                                    std::to_string(segments.size()) + " segments");
  }
  if (image.channels() == 1) cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  if (image.depth() != CV_8U) image.convertTo(image, CV_8U);
  const cv::Scalar colours[4] = {cv::Scalar(150, 150, 150), cv::Scalar(40, 40, 230), cv::Scalar(40, 200, 40),
                                 cv::Scalar(230, 120, 30)};
  const cv::Scalar other_colour(200, 60, 200);
  const double width = image.cols, height = image.rows;
  std::vector<char> other(segments.size(), 0);
  int other_count = 0;
  for (const OtherDirection& d : estimate.other_directions) {
    for (int i : d.segments) {
      if (i >= 0 && std::size_t(i) < segments.size() && !other[std::size_t(i)]) {
        other[std::size_t(i)] = 1;
        ++other_count;
      }
    }
  }
  std::array<int, 4> counts{{0, 0, 0, 0}};
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const int label = estimate.labels.empty() ? 0 : std::clamp(estimate.labels[i], 0, 3);
    const bool is_other = label == 0 && other[i];
    if (!is_other) ++counts[std::size_t(label)];
    cv::line(image, detail::to_cv(segments[i].start), detail::to_cv(segments[i].end),
             is_other ? other_colour : colours[label], label == 0 && !is_other ? 1 : options.thickness, cv::LINE_AA);
  }
  if (estimate.ok()) {
    if (options.horizon) {
      // The horizon (horizon.hpp) and its 1σ band: dashed lines σ above and
      // below it at the left and right edges.
      const Horizon h = horizon(estimate, io, width, options.principal_distance_sigma);
      const cv::Scalar colour(0, 220, 255);
      cv::Point2d a, b;
      if (detail::clip_line(h.line, width - 1, height - 1, a, b)) cv::line(image, a, b, colour, 1, cv::LINE_AA);
      if (std::isfinite(h.sigma[0]) && std::isfinite(h.sigma[1])) {
        for (const double side : {-1.0, 1.0}) {
          const cv::Point2d left(0, line_height(h.line, 0) + side * h.sigma[0]);
          const cv::Point2d right(width - 1, line_height(h.line, width - 1) + side * h.sigma[1]);
          for (int k = 0; k < 40; k += 2) {  // dashed
            cv::line(image, left + (right - left) * (k / 40.0), left + (right - left) * ((k + 1) / 40.0), colour, 1,
                     cv::LINE_AA);
          }
        }
      }
    }
    if (options.vanishing_points) {
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d v = estimate.vanishing_points[std::size_t(k)];
        if (std::abs(v.z()) < 1e-9) continue;
        const Eigen::Vector2d p = v.head<2>() / v.z();
        if (p.x() < -0.25 * width || p.x() > 1.25 * width || p.y() < -0.25 * height || p.y() > 1.25 * height) continue;
        cv::circle(image, detail::to_cv(p), 6, colours[k + 1], 2, cv::LINE_AA);
        cv::drawMarker(image, detail::to_cv(p), colours[k + 1], cv::MARKER_CROSS, 14, 1, cv::LINE_AA);
      }
    }
  }
  if (options.legend) {
    const char* names[5] = {"background", "direction 1", "direction 2", "direction 3", "other directions"};
    const int row = 18, rows = estimate.other_directions.empty() ? 4 : 5;
    cv::rectangle(image, cv::Rect(4, 4, 170, rows * row + 8), cv::Scalar(255, 255, 255), cv::FILLED);
    for (int k = 0; k < rows; ++k) {
      const int y = 4 + row * (k + 1);
      cv::line(image, cv::Point(10, y - 5), cv::Point(30, y - 5), k < 4 ? colours[k] : other_colour, 2, cv::LINE_AA);
      std::ostringstream text;
      text << names[k] << " (" << (k < 4 ? counts[std::size_t(k)] : other_count) << ")";
      cv::putText(image, text.str(), cv::Point(36, y), cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(20, 20, 20), 1,
                  cv::LINE_AA);
    }
  }
}

}  // namespace legoland
}  // namespace rotkit
