// rotkit.legoland's native part: segment detection (and refit) on a numpy image, the estimate of
// segments or of an image file as the command line computes it, returned as the command line's
// JSON record (legoland/image_record.hpp) for Python to parse, image reading, and the demo scene.

#include <nanobind/stl/array.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/pair.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/vector.h>

#include <rotkit/legoland/camera_estimate.hpp>
#include <rotkit/legoland/demo_scene.hpp>
#include <rotkit/legoland/image_record.hpp>
#include <rotkit/legoland/opencv.hpp>
#include <rotkit/legoland/tracker.hpp>
#include <rotkit/orthonormalize.hpp>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Python.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "py_rotation.hpp"

namespace rotkit_python {

namespace {

namespace ll = rotkit::legoland;
using Uint8In = nb::ndarray<const std::uint8_t, nb::c_contig, nb::device::cpu>;

/// A numpy image, (H, W) or (H, W, C) with C = 1, 3 (RGB) or 4 (RGBA), as a
/// grey cv::Mat (8 bit, or 32-bit float for other dtypes, which LSD's
/// adapter rescales).
cv::Mat grey_image(nb::handle image) {
  const char* expected = "(H, W) or (H, W, C) with C = 1, 3 (RGB) or 4 (RGBA)";
  Uint8In bytes;
  Float64 values;
  std::vector<std::size_t> shape;
  const void* data = nullptr;
  bool eight_bit = nb::try_cast<Uint8In>(image, bytes, false);
  if (eight_bit) {
    for (std::size_t i = 0; i < bytes.ndim(); ++i) shape.push_back(bytes.shape(i));
    data = bytes.data();
  } else {
    values = to_float64(image, "image", expected);
    shape = values.shape();
    data = values.data();
  }
  const bool fits = (shape.size() == 2 || (shape.size() == 3 && (shape[2] == 1 || shape[2] == 3 || shape[2] == 4))) &&
                    shape[0] > 0 && shape[1] > 0;
  if (!fits) throw nb::value_error(("image must have shape " + std::string(expected) + ", got " + shape_text(shape)).c_str());
  if (shape[0] > 16384 || shape[1] > 16384) throw nb::value_error("image is larger than 16384 pixels on a side");
  const int rows = static_cast<int>(shape[0]), cols = static_cast<int>(shape[1]);
  const int channels = shape.size() == 3 ? static_cast<int>(shape[2]) : 1;
  cv::Mat wrapped(rows, cols, CV_MAKETYPE(eight_bit ? CV_8U : CV_64F, channels), const_cast<void*>(data));
  cv::Mat grey;
  if (!eight_bit) wrapped.convertTo(wrapped, CV_MAKETYPE(CV_32F, channels));
  if (channels == 3) {
    cv::cvtColor(wrapped, grey, cv::COLOR_RGB2GRAY);
  } else if (channels == 4) {
    cv::cvtColor(wrapped, grey, cv::COLOR_RGBA2GRAY);
  } else {
    grey = wrapped.clone();  // owns its pixels: the input may go away
  }
  return grey;
}

NumpyArray segments_array(const std::vector<ll::Segment>& segments) {
  double* data = nullptr;
  NumpyArray out = new_array(segments.size(), false, {4}, data);
  for (std::size_t i = 0; i < segments.size(); ++i) {
    data[4 * i + 0] = segments[i].start.x();
    data[4 * i + 1] = segments[i].start.y();
    data[4 * i + 2] = segments[i].end.x();
    data[4 * i + 3] = segments[i].end.y();
  }
  return out;
}

/// The segments' own covariances (N, 2, 2), NaN for a segment without one.
NumpyArray covariances_array(const std::vector<ll::Segment>& segments) {
  double* data = nullptr;
  NumpyArray out = new_array(segments.size(), false, {2, 2}, data);
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const Eigen::Matrix2d c =
        segments[i].covariance ? *segments[i].covariance
                               : Eigen::Matrix2d::Constant(std::numeric_limits<double>::quiet_NaN());
    data[4 * i + 0] = c(0, 0);
    data[4 * i + 1] = c(0, 1);
    data[4 * i + 2] = c(1, 0);
    data[4 * i + 3] = c(1, 1);
  }
  return out;
}

nb::object detect(nb::handle image, double min_length, const std::string& detector, bool refine,
                  bool return_covariance) {
  if (!std::isfinite(min_length) || min_length < 0) throw nb::value_error("min_length must be a non-negative number of pixels");
  ll::DetectorOptions options;
  options.detector = ll::detector_from_string(detector);
  options.min_length = min_length;
  options.refine = refine;
  const cv::Mat grey = grey_image(image);
  std::vector<ll::Segment> segments;
  {
    nb::gil_scoped_release release;
    segments = ll::detect_segments(grey, options);
  }
  if (!return_covariance) return nb::cast(segments_array(segments));
  return nb::make_tuple(segments_array(segments), covariances_array(segments));
}

/// An RGB (H, W, 3) uint8 array of a cv::Mat BGR image.
nb::ndarray<nb::numpy, std::uint8_t> rgb_array(const cv::Mat& bgr) {
  const std::size_t rows = std::size_t(bgr.rows), cols = std::size_t(bgr.cols);
  auto* data = new std::uint8_t[rows * cols * 3];
  nb::capsule owner(data, [](void* p) noexcept { delete[] static_cast<std::uint8_t*>(p); });
  cv::Mat rgb(bgr.rows, bgr.cols, CV_8UC3, data);
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  const std::size_t shape[3] = {rows, cols, 3};
  return nb::ndarray<nb::numpy, std::uint8_t>(data, 3, shape, owner);
}

/// A missing file is Python's FileNotFoundError (legoland::read_image's
/// invalid_input, a ValueError, is for a file that is not an image).
void require_file(const std::string& path, const char* what = "image") {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    PyErr_SetString(PyExc_FileNotFoundError, (std::string(what) + " '" + path + "' is not a file").c_str());
    throw nb::python_error();
  }
}

/// The principal distance and point a caller gave (each optional).
ll::CameraPrior given_prior(std::optional<double> principal_distance,
                            std::optional<std::pair<double, double>> principal_point, std::optional<double> distortion,
                            bool estimate_distortion) {
  ll::CameraPrior prior;
  prior.principal_distance = principal_distance;
  if (principal_point) prior.principal_point = Eigen::Vector2d(principal_point->first, principal_point->second);
  if (distortion && !estimate_distortion) {
    throw nb::value_error("distortion=K gives κ, estimate_distortion=False says κ = 0: give one of them");
  }
  prior.distortion = distortion;
  prior.estimate_distortion = estimate_distortion;
  return prior;
}

nb::ndarray<nb::numpy, std::uint8_t> read_image(const std::string& path) {
  require_file(path);
  cv::Mat image;
  {
    nb::gil_scoped_release release;
    image = ll::read_image(path);  // as the command line decodes it
  }
  return rgb_array(image);
}

/// Segments (N, 4) and, when given, their covariances (N, 2, 2) (a NaN
/// matrix: that segment has none).
std::vector<ll::Segment> segments_of(nb::handle segments, nb::handle covariances) {
  const Batch b = to_batch(segments, "segments", {4});
  if (b.single) throw nb::value_error("segments must have shape (N, 4), got (4,)");
  std::vector<ll::Segment> out(b.count);
  for (std::size_t i = 0; i < b.count; ++i) {
    const double* p = b.item(i);
    out[i] = ll::Segment{Eigen::Vector2d(p[0], p[1]), Eigen::Vector2d(p[2], p[3])};
  }
  if (covariances.is_none()) return out;
  const Batch c = to_batch(covariances, "segment_covariances", {2, 2});
  if (c.single || c.count != b.count) {
    throw nb::value_error(("segment_covariances must have shape (" + std::to_string(b.count) + ", 2, 2), one per segment")
                              .c_str());
  }
  for (std::size_t i = 0; i < c.count; ++i) {
    const double* q = c.item(i);
    if (std::isnan(q[0]) && std::isnan(q[1]) && std::isnan(q[2]) && std::isnan(q[3])) continue;
    Eigen::Matrix2d m;
    m << q[0], q[1], q[2], q[3];
    out[i].covariance = m;
  }
  return out;
}

/// The tracker of rotkit.legoland.Tracker (tracker.hpp): one per sequence,
/// each frame's answer as JSON text.
class PyTracker {
 public:
  PyTracker(const std::string& method, double process_noise_deg, double rate_noise_deg, bool constant_rate,
            int max_predicted, double gate_chi2)
      : tracker_(options(method, process_noise_deg, rate_noise_deg, constant_rate, max_predicted, gate_chi2)) {}

  std::string track(nb::handle segments, std::optional<std::pair<double, double>> image_size, double principal_distance,
                    std::optional<std::pair<double, double>> principal_point, double distortion,
                    nb::handle segment_covariances, std::optional<std::array<double, 3>> gyro, double gyro_sigma_deg,
                    std::optional<std::array<double, 3>> gravity, double gravity_sigma_deg) {
    const std::vector<ll::Segment> s = segments_of(segments, segment_covariances);
    ll::InteriorOrientation io{Eigen::Vector2d::Zero(), principal_distance};
    if (principal_point) {
      io.principal_point = Eigen::Vector2d(principal_point->first, principal_point->second);
    } else if (image_size) {
      io.principal_point = Eigen::Vector2d((image_size->first - 1) / 2, (image_size->second - 1) / 2);
    } else {
      throw nb::value_error("Tracker.track needs the image shape or the principal point");
    }
    if (distortion != 0) {
      if (!image_size) throw nb::value_error("a distortion needs the image shape (its radius is the half-diagonal)");
      io.distortion = distortion;
      io.distortion_radius = 0.5 * std::hypot(image_size->first, image_size->second);
    }
    ll::FramePrior prior;
    if (gyro) {
      if (!(gyro_sigma_deg > 0)) throw nb::value_error("gyro_sigma_deg must be positive");
      prior.gyro = rotkit::Rotationd::from_rotation_vector(Eigen::Vector3d((*gyro)[0], (*gyro)[1], (*gyro)[2]));
      const double sigma = gyro_sigma_deg * rotkit::kDegree;
      prior.gyro_covariance = sigma * sigma * Eigen::Matrix3d::Identity();
    }
    if (gravity) prior.gravity = ll::Gravity{Eigen::Vector3d((*gravity)[0], (*gravity)[1], (*gravity)[2]), gravity_sigma_deg};
    ll::TrackedEstimate t;
    {
      nb::gil_scoped_release release;
      t = tracker_.track(s, io, prior);
    }
    using nlohmann::json;
    json out;
    out["status"] = to_string(t.status);
    out["message"] = t.message;
    out["frame_index"] = t.frame_index;
    out["rotation"] = t.has_rotation() ? ll::detail::matrix_json(t.rotation.as_matrix()) : json(nullptr);
    out["rotation_covariance"] = t.has_rotation() ? ll::detail::matrix_json(t.covariance) : json(nullptr);
    const Eigen::Vector3d rate = t.rate / rotkit::kDegree;
    out["rate_deg"] = {rate.x(), rate.y(), rate.z()};
    out["labels"] = t.labels;
    out["chi2"] = std::isfinite(t.chi2) ? json(t.chi2) : json(nullptr);
    out["predicted_in_a_row"] = t.predicted_in_a_row;
    out["frame_status"] = to_string(t.frame.status);
    out["frame_rotation"] = t.frame.has_rotation() ? ll::detail::matrix_json(t.frame.rotation.as_matrix()) : json(nullptr);
    out["gravity"] = ll::detail::gravity_json(t.gravity);
    return out.dump();
  }

  void reset() { tracker_.reset(); }

 private:
  static ll::TrackerOptions options(const std::string& method, double process_noise_deg, double rate_noise_deg,
                                    bool constant_rate, int max_predicted, double gate_chi2) {
    ll::TrackerOptions o;
    o.estimator.method = ll::method_from_string(method);
    o.process_noise_deg = process_noise_deg;
    o.rate_noise_deg = rate_noise_deg;
    o.constant_rate = constant_rate;
    o.max_predicted = max_predicted;
    o.gate_chi2 = gate_chi2;
    return o;
  }

  ll::Tracker tracker_;
};

/// The record of an estimate of segments given as arrays (estimate_record;
/// "input" is `name`), as JSON text.
std::string estimate(nb::handle segments, std::optional<std::pair<double, double>> image_size,
                     std::optional<double> principal_distance, std::optional<std::pair<double, double>> principal_point,
                     std::optional<std::pair<double, double>> principal_distance_prior, const std::string& method,
                     nb::handle segment_covariances, const std::string& name, std::optional<double> distortion,
                     bool estimate_distortion) {
  ll::ImageInput input;
  input.name = name;
  input.segments = segments_of(segments, segment_covariances);
  input.segments_read = input.segments.size();
  input.segments_source = "given";
  if (image_size) {
    const auto [w, h] = *image_size;
    if (!(w >= 1 && h >= 1 && w <= ll::kMaxImageSide && h <= ll::kMaxImageSide) || w != std::floor(w) ||
        h != std::floor(h)) {
      throw nb::value_error("the image size must be whole pixels from 1 to 16384 on a side");
    }
    input.width = int(w);
    input.height = int(h);
  }
  ll::CameraPrior prior = given_prior(principal_distance, principal_point, distortion, estimate_distortion);
  if (principal_distance_prior) {
    prior.distance_prior = ll::DistancePrior{principal_distance_prior->first, principal_distance_prior->second};
  }
  const ll::Method m = ll::method_from_string(method);
  std::string text;
  {
    nb::gil_scoped_release release;
    const auto t0 = std::chrono::steady_clock::now();
    const ll::CameraEstimate r = ll::estimate_camera(input.segments, input.size(), prior, m);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    text = ll::estimate_record(input, r, m, ms).dump();
  }
  return text;
}

/// The record of an image file as `rotkit-legoland --json` makes it
/// (legoland::image_record), as JSON text.
std::string estimate_image(const std::string& path, std::optional<double> principal_distance,
                           std::optional<std::pair<double, double>> principal_point, const std::string& method,
                           bool exif, const std::string& detector, double min_length, bool refine,
                           std::optional<std::string> calibration, bool fisheye, std::optional<double> distortion,
                           bool estimate_distortion) {
  require_file(path);
  if (fisheye && !calibration) throw nb::value_error("fisheye=True says which model the calibration is in: give calibration");
  std::optional<ll::CameraCalibration> camera;
  if (calibration) {
    require_file(*calibration, "calibration");
    camera = ll::read_calibration(*calibration, fisheye);
  }
  if (!std::isfinite(min_length) || min_length < 0) throw nb::value_error("min_length must be a non-negative number of pixels");
  if (calibration && (distortion || !estimate_distortion)) {
    throw nb::value_error("a calibration gives the lens's distortion: give neither distortion nor estimate_distortion=False with it");
  }
  ll::CameraPrior prior = given_prior(principal_distance, principal_point, distortion, estimate_distortion);
  ll::DetectorOptions options;
  options.detector = ll::detector_from_string(detector);
  options.min_length = min_length;
  options.refine = refine;
  const ll::Method m = ll::method_from_string(method);
  std::string text;
  {
    nb::gil_scoped_release release;
    text = ll::image_record(path, prior, m, options, exif, camera).dump();
  }
  return text;
}

/// The upright picture (legoland::upright_image) of an RGB uint8 image for
/// the frame `rotation` (row-major 3 × 3) of an estimate at (x0, y0, c).
nb::ndarray<nb::numpy, std::uint8_t> upright(nb::handle image, const std::vector<double>& rotation,
                                             std::pair<double, double> principal_point, double principal_distance,
                                             double distortion, const std::string& mode, const std::string& crop) {
  Uint8In bytes;
  if (!nb::try_cast<Uint8In>(image, bytes, false) || bytes.ndim() != 3 || bytes.shape(2) != 3 || bytes.shape(0) == 0 ||
      bytes.shape(1) == 0) {
    throw nb::value_error("image must be an RGB (H, W, 3) uint8 array, as read_image returns");
  }
  if (rotation.size() != 9) throw nb::value_error("rotation must be a 3 x 3 matrix");
  const ll::UprightMode m = ll::upright_mode_from_string(mode);
  const ll::UprightCrop c = ll::upright_crop_from_string(crop);
  Eigen::Matrix3d r;
  for (int i = 0; i < 9; ++i) r(i / 3, i % 3) = rotation[std::size_t(i)];
  const rotkit::Rotationd frame = rotkit::orthonormalize<double>(r);
  const int rows = static_cast<int>(bytes.shape(0)), cols = static_cast<int>(bytes.shape(1));
  cv::Mat bgr;
  cv::cvtColor(cv::Mat(rows, cols, CV_8UC3, const_cast<std::uint8_t*>(bytes.data())), bgr, cv::COLOR_RGB2BGR);
  cv::Mat out;
  {
    nb::gil_scoped_release release;
    // κ over the picture's half-diagonal, as the estimate of this picture had it
    const ll::InteriorOrientation io{Eigen::Vector2d(principal_point.first, principal_point.second), principal_distance,
                                     distortion, ll::half_diagonal(ll::ImageSize{cols, rows})};
    out = ll::upright_image(ll::undistort_image(bgr, io), ll::upright_homography(frame, io, ll::ImageSize{cols, rows}, m, c));
  }
  return rgb_array(out);
}

nb::dict demo_scene(int width, int height, std::uint64_t seed) {
  if (width < 64 || height < 64 || width > 4096 || height > 4096) {
    throw nb::value_error("the demo scene is from 64 to 4096 pixels on a side");
  }
  rotkit::legoland::demo::DemoScene scene;
  {
    nb::gil_scoped_release release;
    scene = rotkit::legoland::demo::render_demo_scene(width, height, seed);
  }
  nb::dict out;
  out["image"] = rgb_array(scene.image);
  out["rotation"] = make_rotation({scene.rotation}, true);
  out["principal_point"] = nb::make_tuple(scene.io.principal_point.x(), scene.io.principal_point.y());
  out["principal_distance"] = scene.io.principal_distance;
  return out;
}

}  // namespace

void bind_legoland(nb::module_& m) {
  using nb::arg;
  // Registered on the module itself (rotkit.legoland re-exports them), so
  // that one stub file describes the whole native module.
  nb::module_& ll_module = m;
  ll_module.def("detect_segments", &detect, arg("image"), arg("min_length") = 20.0, arg("detector") = "lsd",
                arg("refine") = true, arg("return_covariance") = false,
                "Straight segments (N, 4) as x1, y1, x2, y2 (pixels, origin at the top-left pixel's\n"
                "centre) of a numpy image (H, W) or (H, W, C), C = 1, 3 (RGB) or 4 (RGBA), at least\n"
                "min_length long, by detector \"lsd\" (OpenCV's LSD) or \"edlines\" (EDLines). With\n"
                "refine, each is refitted to sub-pixel precision on the image gradient. With\n"
                "return_covariance, also their covariances (N, 2, 2): of the two endpoints'\n"
                "displacements across the segment, in pixels^2, NaN where a segment has none.");
  ll_module.def("read_image", &read_image, arg("path"),
                "The image at path as an RGB (H, W, 3) uint8 array (OpenCV decodes it and applies\n"
                "its EXIF orientation).");
  ll_module.def("_legoland_estimate", &estimate, arg("segments"), arg("image_size").none(), arg("principal_distance").none(),
                arg("principal_point").none(), arg("principal_distance_prior").none(), arg("method"),
                arg("segment_covariances").none(), arg("name"), arg("distortion").none(), arg("estimate_distortion"));
  ll_module.def("_legoland_estimate_image", &estimate_image, arg("path"), arg("principal_distance").none(),
                arg("principal_point").none(), arg("method"), arg("exif"), arg("detector"), arg("min_length"),
                arg("refine"), arg("calibration").none(), arg("fisheye"), arg("distortion").none(),
                arg("estimate_distortion"));
  ll_module.def("_legoland_upright", &upright, arg("image"), arg("rotation"), arg("principal_point"),
                arg("principal_distance"), arg("distortion"), arg("mode"), arg("crop"));
  nb::class_<PyTracker>(ll_module, "_Tracker")
      .def(nb::init<const std::string&, double, double, bool, int, double>(), arg("method"), arg("process_noise_deg"),
           arg("rate_noise_deg"), arg("constant_rate"), arg("max_predicted"), arg("gate_chi2"))
      .def("track", &PyTracker::track, arg("segments"), arg("image_size").none(), arg("principal_distance"),
           arg("principal_point").none(), arg("distortion"), arg("segment_covariances").none(), arg("gyro").none(),
           arg("gyro_sigma_deg"), arg("gravity").none(), arg("gravity_sigma_deg"))
      .def("reset", &PyTracker::reset);
  ll_module.def("demo_scene", &demo_scene, arg("width") = 640, arg("height") = 480, arg("seed") = 7,
                "The rotkit-legoland demo: a rendered Manhattan scene as a dict with 'image' (RGB),\n"
                "'rotation' (the truth), 'principal_point' and 'principal_distance'.");
}

}  // namespace rotkit_python
