#pragma once
// rotkit::legoland — the OpenCV adapter: segment detection (OpenCV's LSD, or
// EDLines from OpenCV contrib's EdgeDrawing), the sub-pixel refit of the
// segments on the image gradient (line_refit.hpp) with each segment's own
// covariance, conversion from cv::Vec4f, an overlay picture of an
// estimate, the decoding of image files that every rotkit program and
// Python share, and a camera calibrated by OpenCV as input (its segments
// undistorted). The OpenCV component (target rotkit::opencv).

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/edge_drawing.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "rotkit/detail/checks.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/tolerances.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/legoland/horizon.hpp"
#include "rotkit/legoland/line_refit.hpp"
#include "rotkit/legoland/detail/refinement.hpp"
#include "rotkit/legoland/segment_joining.hpp"
#include "rotkit/legoland/upright.hpp"

namespace rotkit {
namespace legoland {

/// OpenCV's LSD parameters (their defaults are LSD's).
struct LsdOptions {
  double scale = 0.8;        ///< image scale for the Gaussian pyramid
  double sigma_scale = 0.6;  ///< Gaussian σ = sigma_scale / scale
  double quant = 2.0;        ///< bound on the quantisation error of the gradient norm
  double angle_threshold_deg = 22.5;
  double log_eps = 0.0;      ///< detection threshold −log10(NFA)
  double density_threshold = 0.7;
  int bins = 1024;
};

/// The segment detectors: OpenCV's Line Segment Detector (von Gioi et al.
/// 2010) or EDLines (Akinlar & Topal 2011, OpenCV contrib's EdgeDrawing).
enum class Detector { lsd, edlines };

inline const char* to_string(Detector d) { return d == Detector::lsd ? "lsd" : "edlines"; }

/// "lsd" or "edlines"; throws invalid_input for anything else.
inline Detector detector_from_string(const std::string& name) {
  if (name == "lsd") return Detector::lsd;
  if (name == "edlines") return Detector::edlines;
  rotkit::detail::fail("legoland::detector_from_string", "unknown detector '" + name + "' (lsd or edlines)");
}

/// The largest side (pixels) of an image rotkit reads.
constexpr int kMaxImageSide = 16384;

/// The image file at `path` as every rotkit program (and Python) decodes it:
/// 8-bit BGR with its EXIF orientation applied (cv::IMREAD_COLOR), so that
/// they all detect the same segments in it. Throws invalid_input when the
/// file is missing, is not an image OpenCV can decode, or is larger than
/// kMaxImageSide on a side.
inline cv::Mat read_image(const std::string& path) {
  const char* where = "legoland::read_image";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) rotkit::detail::fail(where, "image '" + path + "' is not a file");
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    rotkit::detail::fail(where, "image '" + path + "' cannot be decoded: " + e.msg);
  }
  if (image.empty()) rotkit::detail::fail(where, "image '" + path + "' is not an image OpenCV can read");
  if (image.cols > kMaxImageSide || image.rows > kMaxImageSide) {
    rotkit::detail::fail(where, "image '" + path + "' is larger than " + std::to_string(kMaxImageSide) +
                                    " pixels on a side");
  }
  return image;
}

namespace detail {

/// The width and height a JPEG file stores (its frame header, SOFn), or
/// nothing when the file is not a JPEG or its header cannot be read: the
/// markers up to the first frame header, each length checked against the
/// file.
inline std::optional<std::pair<int, int>> jpeg_size(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return std::nullopt;
  std::optional<std::pair<int, int>> size;
  unsigned char b[9];
  if (std::fread(b, 1, 2, f) == 2 && b[0] == 0xFF && b[1] == 0xD8) {
    for (int markers = 0; markers < 10000; ++markers) {
      if (std::fread(b, 1, 4, f) != 4 || b[0] != 0xFF) break;
      const int marker = b[1], length = (b[2] << 8) | b[3];
      if (marker == 0xFF || length < 2) break;  // fill bytes or a broken length: give up
      const bool frame = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
      if (frame) {
        if (length >= 8 && std::fread(b, 1, 5, f) == 5) {
          const int height = (b[1] << 8) | b[2], width = (b[3] << 8) | b[4];
          if (width > 0 && height > 0) size = std::make_pair(width, height);
        }
        break;
      }
      if (marker == 0xDA || std::fseek(f, length - 2, SEEK_CUR) != 0) break;  // scan data before a frame
    }
  }
  std::fclose(f);
  return size;
}

/// How many of the input's pixels along each axis one decoded pixel of a
/// width × height picture may stand for (8, 4, 2 or 1) so that the decoded
/// picture still holds max_working_pixels: detection then reduces it by
/// area to the same working image as from the whole picture.
inline int decoding_reduction(int width, int height, double max_working_pixels) {
  for (int k : {8, 4, 2}) {
    const double w = std::ceil(double(width) / k), h = std::ceil(double(height) / k);
    if (w * h >= max_working_pixels) return k;
  }
  return 1;
}

}  // namespace detail

/// An image file decoded for detection (read_image_for_detection).
struct DecodedImage {
  /// 8-bit BGR, its EXIF orientation applied, reduced by `reduction`.
  cv::Mat image;
  /// The input's pixels per decoded pixel along each axis (1, 2, 4 or 8):
  /// decoded pixel centre x stands for the input's k x + (k − 1)/2.
  int reduction = 1;
  /// The input's size as shown (its EXIF orientation applied), whatever the
  /// reduction.
  int width = 0, height = 0;
};

/// The image file at `path` decoded at the size detection needs: a JPEG
/// larger than the working image (max_working_pixels, as DetectorOptions)
/// is decoded reduced by libjpeg's DCT scaling (cv::IMREAD_REDUCED_COLOR_k,
/// each decoded pixel the mean of a k × k block), by the largest k that
/// keeps at least max_working_pixels; every other image as read_image
/// decodes it. A 4032 × 3024 phone photograph is decoded at 2016 × 1512, in
/// about half the time. detect_segments_counted(image, options, reduction)
/// returns its segments in the input's pixels. Throws as read_image.
inline DecodedImage read_image_for_detection(const std::string& path, double max_working_pixels) {
  const char* where = "legoland::read_image";
  DecodedImage out;
  const std::optional<std::pair<int, int>> stored = detail::jpeg_size(path);
  const int k = stored ? detail::decoding_reduction(stored->first, stored->second, max_working_pixels) : 1;
  if (stored && (stored->first > kMaxImageSide || stored->second > kMaxImageSide)) {
    rotkit::detail::fail(where, "image '" + path + "' is larger than " + std::to_string(kMaxImageSide) +
                                    " pixels on a side");
  }
  if (k > 1) {
    const int flag = k == 8 ? cv::IMREAD_REDUCED_COLOR_8 : k == 4 ? cv::IMREAD_REDUCED_COLOR_4 : cv::IMREAD_REDUCED_COLOR_2;
    try {
      out.image = cv::imread(path, flag);
    } catch (const cv::Exception&) {
      out.image.release();  // the whole decoding below says why
    }
    // the decoded size tells whether the orientation turned the picture
    const int w = (stored->first + k - 1) / k, h = (stored->second + k - 1) / k;
    const bool as_stored = out.image.cols == w && out.image.rows == h;
    const bool turned = out.image.cols == h && out.image.rows == w;
    if (!out.image.empty() && (as_stored || turned)) {
      out.reduction = k;
      out.width = as_stored ? stored->first : stored->second;
      out.height = as_stored ? stored->second : stored->first;
      return out;
    }
  }
  out.image = read_image(path);
  out.reduction = 1;
  out.width = out.image.cols;
  out.height = out.image.rows;
  return out;
}

/// A camera calibrated by OpenCV (cv::calibrateCamera or cv::fisheye::
/// calibrate): its camera matrix K and distortion coefficients. Segments
/// detected on its pictures are undistorted (undistort_segments) onto the
/// pinhole camera that remains, interior_orientation(): the principal point
/// (c_x, c_y) and c = f_x, with square pixels (rows scaled by f_x / f_y).
struct CameraCalibration {
  cv::Matx33d camera_matrix = cv::Matx33d::eye();
  /// OpenCV's 4, 5, 8, 12 or 14 coefficients (k1, k2, p1, p2[, k3[, k4, k5,
  /// k6[, s1, s2, s3, s4[, τx, τy]]]]), or with `fisheye` cv::fisheye's 4
  /// (k1, k2, k3, k4).
  std::vector<double> distortion_coefficients;
  bool fisheye = false;

  /// Throws invalid_input for a camera matrix that is not [f_x 0 c_x; 0 f_y
  /// c_y; 0 0 1] with positive finite f_x, f_y and finite c_x, c_y (OpenCV's
  /// calibration has no skew), or a coefficient
  /// count the model does not have, or a non-finite coefficient.
  void validate(const char* where) const {
    const cv::Matx33d& k = camera_matrix;
    const bool finite = std::isfinite(k(0, 0)) && std::isfinite(k(1, 1)) && std::isfinite(k(0, 2)) &&
                        std::isfinite(k(1, 2)) && std::isfinite(k(0, 1));
    if (!finite || !(k(0, 0) > 0) || !(k(1, 1) > 0) || k(0, 1) != 0 || k(1, 0) != 0 || k(2, 0) != 0 || k(2, 1) != 0 ||
        k(2, 2) != 1) {
      rotkit::detail::fail(where, "the camera matrix is not [fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0");
    }
    const std::size_t n = distortion_coefficients.size();
    const bool count = fisheye ? n == 4 : (n == 4 || n == 5 || n == 8 || n == 12 || n == 14);
    if (!count) {
      rotkit::detail::fail(where, std::string("the ") + (fisheye ? "fisheye model takes 4" : "model takes 4, 5, 8, 12 or 14") +
                                      " distortion coefficients, not " + std::to_string(n));
    }
    for (double d : distortion_coefficients) {
      if (!std::isfinite(d)) rotkit::detail::fail(where, "a distortion coefficient is not finite");
    }
  }

  /// The camera matrix of that pinhole camera: f_x on both axes.
  cv::Matx33d pinhole_matrix() const {
    const cv::Matx33d& k = camera_matrix;
    return cv::Matx33d(k(0, 0), 0, k(0, 2), 0, k(0, 0), k(1, 2), 0, 0, 1);
  }

  /// The pinhole camera of the undistorted segments.
  InteriorOrientation interior_orientation() const {
    return InteriorOrientation{Eigen::Vector2d(camera_matrix(0, 2), camera_matrix(1, 2)), camera_matrix(0, 0)};
  }
};

/// The calibration in an OpenCV FileStorage file (YAML, JSON or XML), under
/// the names OpenCV's calibration sample writes: `camera_matrix` (3 × 3)
/// and `distortion_coefficients` (a row or a column). Throws invalid_input
/// when the file cannot be read, lacks either, or holds an invalid one.
inline CameraCalibration read_calibration(const std::string& path, bool fisheye = false) {
  const char* where = "legoland::read_calibration";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) rotkit::detail::fail(where, "calibration '" + path + "' is not a file");
  cv::Mat k, d;
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ);
    if (!fs.isOpened()) rotkit::detail::fail(where, "calibration '" + path + "' is not a file OpenCV's FileStorage reads");
    fs["camera_matrix"] >> k;
    fs["distortion_coefficients"] >> d;
  } catch (const cv::Exception& e) {
    rotkit::detail::fail(where, "calibration '" + path + "' cannot be read: " + e.msg);
  }
  if (k.empty() || k.rows != 3 || k.cols != 3) {
    rotkit::detail::fail(where, "calibration '" + path + "' has no 3 × 3 camera_matrix");
  }
  if (d.empty() || (d.rows != 1 && d.cols != 1)) {
    rotkit::detail::fail(where, "calibration '" + path + "' has no distortion_coefficients vector");
  }
  CameraCalibration c;
  k.convertTo(k, CV_64F);
  d.convertTo(d, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col) c.camera_matrix(r, col) = k.at<double>(r, col);
  }
  c.distortion_coefficients.assign(d.begin<double>(), d.end<double>());
  c.fisheye = fisheye;
  c.validate(where);
  return c;
}

namespace detail {

/// Image points undistorted by the calibration onto its pinhole camera
/// (CameraCalibration::interior_orientation), by OpenCV's iterative inversion of
/// the model (to 1e-10 of the normalised coordinates, at most 100 rounds).
inline std::vector<cv::Point2d> undistorted_points(const std::vector<cv::Point2d>& points, const CameraCalibration& c) {
  if (points.empty()) return {};
  const cv::Matx33d& k = c.camera_matrix;
  std::vector<cv::Point2d> out;
  if (c.fisheye) {
    cv::fisheye::undistortPoints(points, out, k, c.distortion_coefficients, cv::noArray(), c.pinhole_matrix());
  } else {
    cv::undistortPoints(points, out, k, c.distortion_coefficients, cv::noArray(), c.pinhole_matrix(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-10));
  }
  return out;
}

}  // namespace detail

/// The segments undistorted onto the calibration's pinhole camera
/// (CameraCalibration::interior_orientation): their endpoints mapped by the
/// inverse of the lens model (a straight edge's endpoints then lie on its
/// straight image), and their covariances carried through it. A segment's
/// covariance is of its endpoints' displacements across it (Segment): the
/// undistortion's Jacobian J at an endpoint (central differences of ½ px)
/// turns a displacement e along the normal ν into one of (ν'ᵀ J ν) e along
/// the undistorted segment's normal ν'. Throws invalid_input for an invalid
/// calibration or non-finite segments.
inline std::vector<Segment> undistort_segments(const std::vector<Segment>& segments, const CameraCalibration& calibration) {
  const char* where = "legoland::undistort_segments";
  calibration.validate(where);
  constexpr double h = 0.5;
  // each endpoint with its four neighbours for the Jacobian
  std::vector<cv::Point2d> points;
  points.reserve(segments.size() * 10);
  for (const Segment& s : segments) {
    if (!s.start.allFinite() || !s.end.allFinite()) rotkit::detail::fail(where, "a segment is not finite");
    for (const Eigen::Vector2d& p : {s.start, s.end}) {
      points.emplace_back(p.x(), p.y());
      points.emplace_back(p.x() + h, p.y());
      points.emplace_back(p.x() - h, p.y());
      points.emplace_back(p.x(), p.y() + h);
      points.emplace_back(p.x(), p.y() - h);
    }
  }
  const std::vector<cv::Point2d> u = detail::undistorted_points(points, calibration);
  auto at = [&](std::size_t i) { return Eigen::Vector2d(u[i].x, u[i].y); };
  std::vector<Segment> out(segments.size());
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const Segment& s = segments[i];
    Segment& t = out[i];
    const std::size_t a = 10 * i, b = 10 * i + 5;
    t.start = at(a);
    t.end = at(b);
    Eigen::Matrix2d jacobian[2];
    for (int e = 0; e < 2; ++e) {
      const std::size_t base = e == 0 ? a : b;
      jacobian[e].col(0) = (at(base + 1) - at(base + 2)) / (2 * h);
      jacobian[e].col(1) = (at(base + 3) - at(base + 4)) / (2 * h);
    }
    // beyond the model's reach (not finite): no covariance
    t.covariance = detail::carried_covariance(s, detail::across_stretch(s, t, jacobian[0], jacobian[1]));
  }
  return out;
}

/// The picture as the calibration's pinhole camera would have taken it
/// (CameraCalibration::interior_orientation; the lens's bending undone,
/// the same size): the canvas of undistorted segments. Throws
/// invalid_input for an invalid calibration or an empty image.
inline cv::Mat undistort_image(const cv::Mat& image, const CameraCalibration& calibration) {
  const char* where = "legoland::undistort_image";
  calibration.validate(where);
  if (image.empty()) rotkit::detail::fail(where, "the image is empty");
  const cv::Matx33d& k = calibration.camera_matrix;
  cv::Mat out;
  if (calibration.fisheye) {
    cv::fisheye::undistortImage(image, out, k, calibration.distortion_coefficients, calibration.pinhole_matrix());
  } else {
    cv::undistort(image, out, k, calibration.distortion_coefficients, calibration.pinhole_matrix());
  }
  return out;
}

/// The picture as io's pinhole camera would have taken it (the division
/// model's bending undone, camera.hpp; the same size): each pixel u of the
/// result looks at distort_point(u) of the input, bilinear, black where no
/// input pixel falls. The picture itself for κ = 0. Throws invalid_input
/// for a bad interior orientation or an empty image.
inline cv::Mat undistort_image(const cv::Mat& image, const InteriorOrientation& io) {
  const char* where = "legoland::undistort_image";
  detail::check_interior_orientation(io, where);
  if (image.empty()) rotkit::detail::fail(where, "the image is empty");
  if (io.distortion == 0) return image;
  cv::Mat map_x(image.size(), CV_32F), map_y(image.size(), CV_32F);
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      Eigen::Vector2d p = detail::distort_unchecked<double>(Eigen::Vector2d(x, y), io);
      if (!p.allFinite()) p = Eigen::Vector2d(-1, -1);  // outside: black
      map_x.at<float>(y, x) = float(p.x());
      map_y.at<float>(y, x) = float(p.y());
    }
  }
  cv::Mat out;
  cv::remap(image, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return out;
}

/// The input warped by an upright geometry (upright_homography), bilinear,
/// black where no input pixel falls.
inline cv::Mat upright_image(const cv::Mat& image, const Upright& upright) {
  const char* where = "legoland::upright_image";
  if (image.empty()) rotkit::detail::fail(where, "the image is empty");
  cv::Matx33d h;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) h(r, c) = upright.homography(r, c);
  }
  cv::Mat out;
  cv::warpPerspective(image, out, h, cv::Size(upright.size.width, upright.size.height), cv::INTER_LINEAR,
                      cv::BORDER_CONSTANT);
  return out;
}

/// The upright picture of an image whose estimate is `estimate` at `io`
/// (upright.hpp): the verticals vertical and the horizon level (`vertical`),
/// or the horizon level only (`level`); with a calibration, the image is
/// undistorted first (its estimate is of the pinhole camera that remains),
/// and so it is with io's distortion κ ≠ 0 (undistort_image).
/// Throws invalid_input for an estimate that is not ok (an ambiguous one
/// does not say which frame is upright), and as upright_homography.
inline cv::Mat upright_image(const cv::Mat& image, const ManhattanEstimate& estimate, const InteriorOrientation& io,
                             UprightMode mode, UprightCrop crop = UprightCrop::whole,
                             const CameraCalibration* calibration = nullptr) {
  const char* where = "legoland::upright_image";
  if (!estimate.ok()) {
    rotkit::detail::fail(where, std::string("the estimate is ") + to_string(estimate.status) +
                                    ", so no frame says which way is up");
  }
  if (image.empty()) rotkit::detail::fail(where, "the image is empty");
  const cv::Mat pinhole = calibration ? undistort_image(image, *calibration) : undistort_image(image, io);
  return upright_image(pinhole, upright_homography(estimate.rotation, io, ImageSize{image.cols, image.rows}, mode, crop));
}

/// Options of detect_segments.
struct DetectorOptions {
  Detector detector = Detector::lsd;
  /// Pixels of the working image (below); shorter segments are dropped
  /// (before and after the refit).
  double min_length = 20.0;
  /// The largest image (width × height, pixels) detection and refit run on:
  /// a larger one is reduced by area averaging to a working image of this
  /// many pixels, and the segments and their covariances are returned in
  /// the input's pixels. So a photograph gives about the same segments at
  /// any resolution, in bounded time and memory. 1 MP keeps the images
  /// the defaults were measured on as they are (York Urban 0.31 MP, the
  /// Eurasian Cities 0.88 MP: at 0.5 MP their horizon AUC fell from 0.88
  /// to 0.82) and a phone photograph's rotation within 0.55° of its
  /// 640 × 480 version's (six York Urban images upscaled to 12 and 48 MP).
  double max_working_pixels = 1e6;
  /// Refit every segment to sub-pixel precision on the image gradient and
  /// give it its own covariance (line_refit.hpp); a segment the edge does
  /// not support keeps its detector's position and no covariance.
  bool refine = true;
  /// σ (pixels) of the Gaussian that smooths the image before its gradient
  /// is taken for the refit: about one pixel keeps a sharp edge's derivative
  /// peak three pixels wide, which the parabola of the refit needs.
  double gradient_sigma = 1.0;
  /// With refine: join the refitted pieces of one edge into one line and
  /// drop curves (segment_joining.hpp). Off by default: on the training
  /// half of the York Urban Database it changed the median rotation error
  /// by +0.02° (LSD ≥ 20 px) and +0.06° (≥ 30 px), within the noise of 51
  /// images, and the median NEES from 2.55 to 2.62 and 2.12 to 2.50.
  bool join = false;
  LsdOptions lsd;
  RefitOptions refit;
  JoinOptions join_options;

  /// Throws invalid_input for an option outside its range.
  void validate(const char* where) const {
    using rotkit::detail::require_option;
    require_option(min_length >= 0 && std::isfinite(min_length), where, "DetectorOptions::min_length", min_length,
                   "finite and ≥ 0");
    require_option(gradient_sigma > 0 && std::isfinite(gradient_sigma), where, "DetectorOptions::gradient_sigma",
                   gradient_sigma, "finite and positive");
    require_option(max_working_pixels >= 1024 && std::isfinite(max_working_pixels), where,
                   "DetectorOptions::max_working_pixels", max_working_pixels, "finite and at least 1024");
    if (detector != Detector::lsd && detector != Detector::edlines) {
      rotkit::detail::fail(where, "DetectorOptions::detector is neither lsd nor edlines");
    }
    require_option(lsd.scale > 0 && std::isfinite(lsd.scale), where, "LsdOptions::scale", lsd.scale,
                   "finite and positive");
    require_option(lsd.sigma_scale > 0 && std::isfinite(lsd.sigma_scale), where, "LsdOptions::sigma_scale",
                   lsd.sigma_scale, "finite and positive");
    require_option(lsd.quant >= 0 && std::isfinite(lsd.quant), where, "LsdOptions::quant", lsd.quant,
                   "finite and ≥ 0");
    require_option(lsd.angle_threshold_deg > 0 && lsd.angle_threshold_deg < 180, where,
                   "LsdOptions::angle_threshold_deg", lsd.angle_threshold_deg, "in (0, 180)");
    require_option(std::isfinite(lsd.log_eps), where, "LsdOptions::log_eps", lsd.log_eps, "finite");
    require_option(lsd.density_threshold >= 0 && lsd.density_threshold <= 1, where, "LsdOptions::density_threshold",
                   lsd.density_threshold, "in [0, 1]");
    require_option(lsd.bins >= 1, where, "LsdOptions::bins", lsd.bins, "at least 1");
    refit.validate(where);
    join_options.validate(where);
  }
};

/// What detect_segments found, and how many of them at each step.
struct Detection {
  std::vector<Segment> segments;  ///< in the input's pixels
  double scale = 1;               ///< working image / input (≤ 1)
  int detected = 0;               ///< the detector's segments at least as long as the pieces kept
  int refitted = 0;               ///< of them, refitted on the gradient
  JoinedSegments joining;         ///< with DetectorOptions::join: what joining made of them (its segments moved out)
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

namespace detail {

/// The 8-bit grey image of an image with 1, 3 or 4 channels of any depth:
/// 8-bit is taken as it is; other depths are stretched from their minimum
/// to their maximum onto 0–255.
inline cv::Mat grey_8bit(const cv::Mat& image, const char* where) {
  if (image.empty()) rotkit::detail::fail(where, "the image is empty");
  if (image.channels() != 1 && image.channels() != 3 && image.channels() != 4) {
    rotkit::detail::fail(where, "the image must have 1, 3 or 4 channels, got " + std::to_string(image.channels()));
  }
  cv::Mat grey = image;
  if (image.channels() == 3) cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  if (image.channels() == 4) cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  if (grey.depth() != CV_8U) {
    double lo = 0, hi = 0;
    cv::minMaxLoc(grey, &lo, &hi);
    if (!std::isfinite(lo) || !std::isfinite(hi)) rotkit::detail::fail(where, "the image has non-finite values");
    cv::Mat scaled;
    grey.convertTo(scaled, CV_8U, hi > lo ? 255.0 / (hi - lo) : 1.0, hi > lo ? -lo * 255.0 / (hi - lo) : 0.0);
    grey = scaled;
  }
  return grey;
}

/// The σ of an image's noise (grey levels), after Immerkær (1996): the
/// Laplacian-difference mask M = [1 −2 1; −2 4 −2; 1 −2 1] cancels every
/// locally linear intensity, so M * I is noise of σ 6 σ_n (Σ M² = 36) except
/// at edges and texture, which the median ignores as long as they cover
/// less than half the image: σ_n = median |M * I| / (0.6745 · 6). Read at
/// every other pixel of every other row (a median of a quarter of the
/// pixels is as good, in a quarter of the time), in integers. Never below
/// the quantisation noise of 8 bits, 1/√12. `grey` is 8-bit.
inline double image_noise_sigma(const cv::Mat& grey) {
  constexpr double quantisation = 0.28867513459481287;  // 1/√12: a uniform error of one grey level
  if (grey.rows < 3 || grey.cols < 3) return quantisation;
  std::vector<long long> histogram(16 * 255 + 1, 0);  // |M * I| ≤ 16 · 255
  long long count = 0;
  for (int y = 1; y + 1 < grey.rows; y += 2) {
    const unsigned char* up = grey.ptr<unsigned char>(y - 1);
    const unsigned char* row = grey.ptr<unsigned char>(y);
    const unsigned char* down = grey.ptr<unsigned char>(y + 1);
    for (int x = 1; x + 1 < grey.cols; x += 2) {
      const int v = up[x - 1] - 2 * up[x] + up[x + 1] - 2 * row[x - 1] + 4 * row[x] - 2 * row[x + 1] + down[x - 1] -
                    2 * down[x] + down[x + 1];
      ++histogram[std::size_t(v < 0 ? -v : v)];
      ++count;
    }
  }
  long long seen = 0;
  int median = 0;
  while (median < int(histogram.size()) && 2 * (seen + histogram[std::size_t(median)]) < count) {
    seen += histogram[std::size_t(median++)];
  }
  return std::max(median / (kNormalMedianAbsolute * 6), quantisation);
}

/// The image's gradient for the refit: the x and y derivatives of its
/// Gaussian smoothing of σ, each one separable filter (the derivative of a
/// Gaussian along its axis, the Gaussian across; in grey levels per pixel),
/// and the σ of one derivative sample caused by the image noise: σ_n times
/// the norm of the filter.
struct GradientField {
  cv::Mat gx, gy;  // CV_32F
  double noise_sigma = 0;

  GradientView<float> view() const {
    return GradientView<float>{gx.ptr<float>(), gy.ptr<float>(), gx.cols, gx.rows,
                               std::ptrdiff_t(gx.step1()), noise_sigma};
  }
};

inline GradientField gradient_field(const cv::Mat& grey, double sigma) {
  // Kernels to 3σ (and one more tap): g(k) ∝ exp(−k²/2σ²) with Σ g = 1, and
  // its derivative d(k) = k g(k) / Σ k² g(k), so that a unit ramp has
  // derivative 1 (OpenCV's filters correlate: out(x) = Σ_k d(k) I(x + k)).
  const int radius = int(std::ceil(3 * sigma)) + 1;
  std::vector<double> gauss(std::size_t(2 * radius + 1));
  double sum = 0, moment = 0;
  for (int k = -radius; k <= radius; ++k) {
    const double g = std::exp(-0.5 * k * k / (sigma * sigma));
    gauss[std::size_t(k + radius)] = g;
    sum += g;
    moment += k * k * g;
  }
  cv::Mat smooth(2 * radius + 1, 1, CV_32F), derivative(2 * radius + 1, 1, CV_32F);
  double norm2_smooth = 0, norm2_derivative = 0;
  for (int k = -radius; k <= radius; ++k) {
    const double g = gauss[std::size_t(k + radius)] / sum, d = k * gauss[std::size_t(k + radius)] / moment;
    smooth.at<float>(k + radius) = float(g);
    derivative.at<float>(k + radius) = float(d);
    norm2_smooth += g * g;
    norm2_derivative += d * d;
  }
  GradientField g;
  cv::sepFilter2D(grey, g.gx, CV_32F, derivative, smooth, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
  cv::sepFilter2D(grey, g.gy, CV_32F, smooth, derivative, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
  // white noise of σ_n through a separable filter: σ_n ‖d‖ ‖g‖
  g.noise_sigma = image_noise_sigma(grey) * std::sqrt(norm2_smooth * norm2_derivative);
  return g;
}

/// Each segment refitted on the gradient of `grey` (one the edge does not
/// support is kept as it was, without a covariance, if `keep_unrefitted`),
/// then, with `join`, the pieces of one edge joined and curves dropped
/// (segment_joining.hpp); a refitted one shorter than `min_length` is
/// dropped. The counts of refitted segments and of joining come with them.
inline Detection refit_all(const cv::Mat& grey, const std::vector<Segment>& segments, const RefitOptions& options,
                           double gradient_sigma, double min_length, const JoinOptions* join, bool keep_unrefitted) {
  const GradientField field = gradient_field(grey, gradient_sigma);
  const GradientView<float> view = field.view();
  Detection out;
  out.detected = int(segments.size());
  out.segments.reserve(segments.size());
  std::vector<EdgePiece> pieces;
  for (const Segment& s : segments) {
    const LineFit fit = refit_segment(view, s, options);
    if (!fit.segment) {
      if (keep_unrefitted) out.segments.push_back(Segment{s.start, s.end});
      continue;
    }
    ++out.refitted;
    if (join) {
      pieces.push_back(EdgePiece::of(fit));
    } else {
      out.segments.push_back(*fit.segment);
    }
  }
  if (join) {
    out.joining = join_segments(view, pieces, options, *join);
    for (Segment& s : out.joining.segments) out.segments.push_back(std::move(s));
    out.joining.segments.clear();
  }
  std::vector<Segment>& kept = out.segments;
  kept.erase(std::remove_if(kept.begin(), kept.end(), [&](const Segment& s) { return !(s.length() >= min_length); }),
             kept.end());
  return out;
}

}  // namespace detail

/// Refits segments to sub-pixel precision on an image's gradient
/// (line_refit.hpp), each with its own covariance; a segment the image does
/// not support as a straight edge is returned as it was, without one. The
/// image as for detect_segments; `gradient_sigma` as in DetectorOptions.
inline std::vector<Segment> refine_segments(const cv::Mat& image, const std::vector<Segment>& segments,
                                            const RefitOptions& options = RefitOptions(),
                                            double gradient_sigma = DetectorOptions().gradient_sigma) {
  const char* where = "legoland::refine_segments";
  options.validate(where);
  rotkit::detail::require_option(gradient_sigma > 0 && std::isfinite(gradient_sigma), where, "gradient_sigma",
                                 gradient_sigma, "finite and positive");
  return detail::refit_all(detail::grey_8bit(image, where), segments, options, gradient_sigma, 0, nullptr, true)
      .segments;
}

namespace detail {

/// The chosen detector's raw lines on the 8-bit grey image.
inline std::vector<cv::Vec4f> detector_lines(const cv::Mat& grey, const DetectorOptions& options) {
  std::vector<cv::Vec4f> lines;
  if (options.detector == Detector::lsd) {
    const LsdOptions& l = options.lsd;
    const cv::Ptr<cv::LineSegmentDetector> lsd = cv::createLineSegmentDetector(
        cv::LSD_REFINE_STD, l.scale, l.sigma_scale, l.quant, l.angle_threshold_deg, l.log_eps, l.density_threshold,
        l.bins);
    lsd->detect(grey, lines);
  } else {
    const cv::Ptr<cv::ximgproc::EdgeDrawing> ed = cv::ximgproc::createEdgeDrawing();
    // EDLines' own minimum is in pixels of the edge chain; the length test
    // of detect_segments is the one that counts.
    ed->params.MinLineLength = std::max(10, int(std::floor(options.min_length)));
    ed->detectEdges(grey);
    ed->detectLines(lines);
  }
  return lines;
}

}  // namespace detail

/// detect_segments, with the counts of each step. `image` may be the input
/// already reduced by an integer `reduction` along each axis
/// (read_image_for_detection): the segments are then in the input's pixels
/// all the same.
inline Detection detect_segments_counted(const cv::Mat& image, const DetectorOptions& options = DetectorOptions(),
                                         int reduction = 1) {
  const char* where = "legoland::detect_segments";
  options.validate(where);
  if (image.empty()) rotkit::detail::fail(where, "the image is empty");
  if (reduction < 1) rotkit::detail::fail(where, "the reduction " + std::to_string(reduction) + " is not at least 1");
  Detection result;
  // The working image: reduced (before its grey conversion, which then
  // touches few pixels) when the image is larger than max_working_pixels.
  const double pixels = double(image.cols) * double(image.rows);
  cv::Mat working = image;
  double working_scale = 1;  // working image / image
  if (pixels > options.max_working_pixels) {
    working_scale = std::sqrt(options.max_working_pixels / pixels);
    const cv::Size size(std::max(1, int(std::lround(image.cols * working_scale))),
                        std::max(1, int(std::lround(image.rows * working_scale))));
    cv::resize(image, working, size, 0, 0, cv::INTER_AREA);
  }
  result.scale = working_scale / reduction;
  const cv::Mat grey = detail::grey_8bit(working, where);
  const std::vector<cv::Vec4f> lines = detail::detector_lines(grey, options);
  // Pieces shorter than min_length may still join into a line long enough.
  const bool join = options.refine && options.join;
  const double keep = join ? std::min(options.min_length, options.join_options.min_piece_length) : options.min_length;
  std::vector<Segment> found;
  found.reserve(lines.size());
  for (const cv::Vec4f& v : lines) {
    const Segment s = segment_from(v);
    if (s.length() >= keep) found.push_back(s);
  }
  const double scale = result.scale;
  if (options.refine) {
    result = detail::refit_all(grey, found, options.refit, options.gradient_sigma, options.min_length,
                               join ? &options.join_options : nullptr, /*keep_unrefitted=*/scale == 1);
    result.scale = scale;
  } else {
    result.detected = int(found.size());
    result.segments = std::move(found);
  }
  if (scale < 1) {
    // Back to the input's pixels: a working pixel centre x_w is the input's
    // (x_w + ½)/s − ½ (pixel centres at integers; for the decoder's k × k
    // blocks too); a covariance in pixels² grows by 1/s².
    for (Segment& seg : result.segments) {
      seg.start = (seg.start.array() + 0.5) / scale - 0.5;
      seg.end = (seg.end.array() + 0.5) / scale - 0.5;
      if (seg.covariance) *seg.covariance /= scale * scale;
    }
  }
  return result;
}

/// Straight segments of an image (1, 3 or 4 channels, 8 or 16 bit or float)
/// by the chosen detector, at least `min_length` long, refitted on the image
/// gradient unless `refine` is false, in the input's pixels (detected on a
/// reduced working image when the input has more than max_working_pixels;
/// a segment the refit does not support is then dropped, since its
/// position error is no longer the noise model's). Throws invalid_input for
/// an empty image, an unsupported channel count or an option out of range.
inline std::vector<Segment> detect_segments(const cv::Mat& image, const DetectorOptions& options = DetectorOptions()) {
  return detect_segments_counted(image, options).segments;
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
  if (std::abs(l.y()) > Tolerances<double>::vertical_line()) {
    add(0, -l.z() / l.y());
    add(width, -(l.z() + l.x() * width) / l.y());
  }
  if (std::abs(l.x()) > Tolerances<double>::vertical_line()) {  // nor horizontal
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
  /// The horizon to draw, with its band, when set (the command line draws
  /// the Atlanta estimate's, the JSON's); else the Manhattan estimate's.
  std::optional<Horizon> drawn_horizon;
  /// Lines of text drawn in a box at the bottom left (e.g. overlay_caption
  /// of image_record.hpp: the rotation, c and the horizon in numbers).
  std::vector<std::string> caption;

  /// Throws invalid_input for an option outside its range (OpenCV would
  /// throw its own exception for a line thickness of 0).
  void validate(const char* where) const {
    using rotkit::detail::require_option;
    require_option(thickness >= 1 && thickness <= 100, where, "OverlayOptions::thickness", thickness,
                   "from 1 to 100 pixels");
    require_option(rotkit::detail::finite_non_negative(principal_distance_sigma), where,
                   "OverlayOptions::principal_distance_sigma", principal_distance_sigma, "finite and ≥ 0");
  }
};

namespace detail {

/// The overlay's colours (BGR): background, directions 1–3, other directions.
inline const cv::Scalar& label_colour(int label) {
  static const cv::Scalar colours[5] = {cv::Scalar(150, 150, 150), cv::Scalar(40, 40, 230), cv::Scalar(40, 200, 40),
                                        cv::Scalar(230, 120, 30), cv::Scalar(200, 60, 200)};
  return colours[label];
}
constexpr int kOtherLabel = 4;
/// The legend's box (pixels): its names and counts fit.
constexpr int kLegendWidth = 170;

/// Draws the segments coloured by label (kOtherLabel for the background
/// segments of estimate.other_directions); returns how many of each label.
inline std::array<int, 5> draw_segments(cv::Mat& image, const std::vector<Segment>& segments,
                                        const ManhattanEstimate& estimate, int thickness) {
  std::vector<char> other(segments.size(), 0);
  for (const OtherDirection& d : estimate.other_directions) {
    for (int i : d.segments) {
      if (i >= 0 && std::size_t(i) < segments.size()) other[std::size_t(i)] = 1;
    }
  }
  std::array<int, 5> counts{{0, 0, 0, 0, 0}};
  for (std::size_t i = 0; i < segments.size(); ++i) {
    int label = estimate.labels.empty() ? 0 : std::clamp(estimate.labels[i], 0, 3);
    if (label == 0 && other[i]) label = kOtherLabel;
    ++counts[std::size_t(label)];
    cv::line(image, to_cv(segments[i].start), to_cv(segments[i].end), label_colour(label), label == 0 ? 1 : thickness,
             cv::LINE_AA);
  }
  return counts;
}

/// The horizon where it crosses the image and its 1σ band: dashed lines σ
/// above and below it at the left and right edges.
inline void draw_horizon(cv::Mat& image, const Horizon& h) {
  const double width = image.cols, height = image.rows;
  const cv::Scalar colour(0, 220, 255);
  cv::Point2d a, b;
  if (clip_line(h.line, width - 1, height - 1, a, b)) cv::line(image, a, b, colour, 1, cv::LINE_AA);
  if (!std::isfinite(h.sigma[0]) || !std::isfinite(h.sigma[1])) return;
  constexpr int kDashes = 20;
  for (const double side : {-1.0, 1.0}) {
    const cv::Point2d left(0, line_height(h.line, 0) + side * h.sigma[0]);
    const cv::Point2d right(width - 1, line_height(h.line, width - 1) + side * h.sigma[1]);
    for (int k = 0; k < 2 * kDashes; k += 2) {
      cv::line(image, left + (right - left) * (k / (2.0 * kDashes)), left + (right - left) * ((k + 1) / (2.0 * kDashes)),
               colour, 1, cv::LINE_AA);
    }
  }
}

/// The vanishing points that lie in the image or within a quarter of its
/// size outside it.
inline void draw_vanishing_points(cv::Mat& image, const ManhattanEstimate& estimate) {
  const double width = image.cols, height = image.rows;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d v = estimate.vanishing_points[std::size_t(k)];
    if (std::abs(v.z()) < Tolerances<double>::finite_vanishing_point()) continue;
    const Eigen::Vector2d p = v.head<2>() / v.z();
    if (p.x() < -0.25 * width || p.x() > 1.25 * width || p.y() < -0.25 * height || p.y() > 1.25 * height) continue;
    cv::circle(image, to_cv(p), 6, label_colour(k + 1), 2, cv::LINE_AA);
    cv::drawMarker(image, to_cv(p), label_colour(k + 1), cv::MARKER_CROSS, 14, 1, cv::LINE_AA);
  }
}

/// Lines of text in a white box, one row each, from (left, top): `width`
/// pixels wide, or as wide as the text for 0; with `swatch`, line k starts
/// with a stroke in label k's colour.
inline void draw_text_box(cv::Mat& image, const std::vector<std::string>& lines, int left, int top, int width,
                          bool swatch) {
  constexpr int kRow = 18;
  constexpr double kScale = 0.42;
  int box_width = 0;
  for (const std::string& line : lines) {
    int baseline = 0;
    box_width = std::max(box_width, cv::getTextSize(line, cv::FONT_HERSHEY_SIMPLEX, kScale, 1, &baseline).width);
  }
  const int rows = int(lines.size());
  const int indent = swatch ? 32 : 6;
  cv::rectangle(image, cv::Rect(left, top, width > 0 ? width : box_width + indent + 6, rows * kRow + 8),
                cv::Scalar(255, 255, 255), cv::FILLED);
  for (int k = 0; k < rows; ++k) {
    const int y = top + kRow * (k + 1);
    if (swatch) {
      cv::line(image, cv::Point(left + 6, y - 5), cv::Point(left + 26, y - 5), label_colour(k), 2, cv::LINE_AA);
    }
    cv::putText(image, lines[std::size_t(k)], cv::Point(left + indent, y), cv::FONT_HERSHEY_SIMPLEX, kScale,
                cv::Scalar(20, 20, 20), 1, cv::LINE_AA);
  }
}

}  // namespace detail

/// Draws an estimate over `image` (converted to 3-channel BGR if needed):
/// segments coloured by their direction label (1 red, 2 green, 3 blue,
/// background grey; the segments of other directions outside the frame,
/// estimate.other_directions, magenta), the vanishing points that lie in or near the image,
/// the horizon (options.drawn_horizon, else the vanishing line of the plane ⊥
/// the direction closest to the image's vertical) where it crosses the
/// image, a legend and the caption. Throws invalid_input when labels and
/// segments differ in number.
inline void draw_overlay(cv::Mat& image, const std::vector<Segment>& segments, const ManhattanEstimate& estimate,
                         const InteriorOrientation& io, const OverlayOptions& options = OverlayOptions()) {
  const char* where = "legoland::draw_overlay";
  options.validate(where);
  if (image.empty()) rotkit::detail::fail(where, "the image is empty");
  if (!estimate.labels.empty() && estimate.labels.size() != segments.size()) {
    rotkit::detail::fail(where, "the estimate has " + std::to_string(estimate.labels.size()) + " labels for " +
                                    std::to_string(segments.size()) + " segments");
  }
  if (image.channels() == 1) cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  if (image.depth() != CV_8U) image.convertTo(image, CV_8U);
  const std::array<int, 5> counts = detail::draw_segments(image, segments, estimate, options.thickness);
  if (estimate.has_rotation() && options.horizon) {
    detail::draw_horizon(image, options.drawn_horizon ? *options.drawn_horizon
                                                      : horizon(estimate, io, image.cols, options.principal_distance_sigma));
  }
  if (estimate.has_rotation() && options.vanishing_points) detail::draw_vanishing_points(image, estimate);
  if (options.legend) {
    const char* names[5] = {"background", "direction 1", "direction 2", "direction 3", "other directions"};
    std::vector<std::string> lines;
    for (std::size_t k = 0; k < (estimate.other_directions.empty() ? 4u : 5u); ++k) {
      lines.push_back(std::string(names[k]) + " (" + std::to_string(counts[k]) + ")");
    }
    detail::draw_text_box(image, lines, 4, 4, detail::kLegendWidth, true);
  }
  if (!options.caption.empty()) {
    const int top = std::max(0, image.rows - 4 - int(options.caption.size()) * 18 - 8);
    detail::draw_text_box(image, options.caption, 4, top, 0, false);
  }
}

}  // namespace legoland
}  // namespace rotkit
