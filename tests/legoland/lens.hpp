#pragma once
// Test helper: a calibrated camera with a barrel lens (OpenCV's model) or a
// fisheye, and what it sees of a pinhole picture.

#include <rotkit/legoland/opencv.hpp>

#include <vector>

namespace rotkit_lens_test {

using rotkit::legoland::CameraCalibration;
using rotkit::legoland::InteriorOrientation;

/// The demo's camera with a barrel lens: k1 −0.28, k2 0.09 and a little
/// decentring (the corners of a 640 × 480 picture at c = 608 move by
/// about 42 px: 1 − 0.28 r² + 0.09 r⁴ = 0.90 at r = 0.66), or a fisheye's
/// mild coefficients.
inline CameraCalibration barrel(const InteriorOrientation& io, bool fisheye = false) {
  CameraCalibration c;
  c.camera_matrix = cv::Matx33d(io.principal_distance, 0, io.principal_point.x(), 0, io.principal_distance,
                                io.principal_point.y(), 0, 0, 1);
  c.distortion_coefficients = fisheye ? std::vector<double>{0.05, -0.02, 0.01, 0}
                                      : std::vector<double>{-0.28, 0.09, 0.001, -0.0005, 0};
  c.fisheye = fisheye;
  return c;
}

/// What the calibrated camera sees of a pinhole picture at its pinhole
/// camera: each pixel looks at its undistorted position.
inline cv::Mat through_lens(const cv::Mat& pinhole, const CameraCalibration& c) {
  std::vector<cv::Point2d> pixels;
  pixels.reserve(std::size_t(pinhole.total()));
  for (int y = 0; y < pinhole.rows; ++y) {
    for (int x = 0; x < pinhole.cols; ++x) pixels.emplace_back(x, y);
  }
  const std::vector<cv::Point2d> at = rotkit::legoland::detail::undistorted_points(pixels, c);
  cv::Mat map_x(pinhole.size(), CV_32F), map_y(pinhole.size(), CV_32F);
  for (int y = 0; y < pinhole.rows; ++y) {
    for (int x = 0; x < pinhole.cols; ++x) {
      const cv::Point2d& p = at[std::size_t(y) * std::size_t(pinhole.cols) + std::size_t(x)];
      map_x.at<float>(y, x) = float(p.x);
      map_y.at<float>(y, x) = float(p.y);
    }
  }
  cv::Mat out;
  cv::remap(pinhole, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out;
}

}  // namespace rotkit_lens_test
