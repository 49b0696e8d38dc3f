#pragma once
// rotkit::legoland — one image's estimate as one record: the JSON object
// `rotkit-legoland --json` prints for it and Python's Estimate.as_dict()
// returns, key for key, made by estimate_record() alone. And the steps from
// an image file to it that the command line and Python share, so that they
// compute the same thing: its EXIF prior of c (exif.hpp), its segments
// (detect_segments, the kMaxSegments longest kept), the estimate with that
// prior. Target rotkit::image_record (OpenCV, libexif, nlohmann_json).

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <limits>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "rotkit/constants.hpp"
#include "rotkit/legoland/camera_estimate.hpp"
#include "rotkit/legoland/exif.hpp"
#include "rotkit/legoland/horizon.hpp"
#include "rotkit/legoland/opencv.hpp"

namespace rotkit {
namespace legoland {

/// At most this many segments of an image are estimated from: the longest.
/// (20 000 is beyond any real photograph's LSD count at the default minimum
/// length; it bounds the time and memory of a pathological input.)
constexpr std::size_t kMaxSegments = 20000;

/// What a record says of its input beside the estimate.
struct ImageInput {
  std::string name;             ///< the image path, the segments path, or "demo"
  int width = 0, height = 0;    ///< 0: no image (segments alone)
  std::vector<Segment> segments;
  std::size_t segments_read = 0;  ///< before the cap
  std::string segments_source;    ///< the detector and its settings, "file" or "given"
  std::vector<std::string> notes;
  std::optional<exif::Camera> exif;       ///< read unless told not to
  std::optional<exif::FocalPrior> focal;  ///< c from the EXIF, for the image as read
  /// The segments were undistorted by a camera's calibration
  /// (undistort_segments): the estimate is of its pinhole camera.
  bool undistorted = false;
  double decode_ms = 0;  ///< decoding the image file (0: none decoded)
  double detection_ms = 0;

  std::optional<ImageSize> size() const {
    if (width > 0) return ImageSize{width, height};
    return std::nullopt;
  }
};

/// The image's EXIF (exif::read) and the prior of c it gives; its notes
/// join the input's.
inline void read_exif(ImageInput& input, const std::string& path) {
  input.exif = exif::read(path);
  input.focal = exif::principal_distance_prior(*input.exif, input.width, input.height);
  for (const std::string& note : input.exif->notes) input.notes.push_back(note);
}

/// Keeps the kMaxSegments longest segments (in their order of length), with
/// a note; none is dropped below the cap.
inline void cap_segments(ImageInput& input) {
  if (input.segments.size() <= kMaxSegments) return;
  std::stable_sort(input.segments.begin(), input.segments.end(),
                   [](const Segment& a, const Segment& b) { return a.length() > b.length(); });
  input.segments.resize(kMaxSegments);
  input.notes.push_back("kept the " + std::to_string(kMaxSegments) + " longest of " +
                        std::to_string(input.segments_read) + " segments");
}

/// The segments of `image` by the detector, capped, with their source text
/// and the time it took.
inline void detect_into(ImageInput& input, const cv::Mat& image, const DetectorOptions& detector, int reduction = 1) {
  const auto t0 = std::chrono::steady_clock::now();
  input.segments = detect_segments_counted(image, detector, reduction).segments;
  input.detection_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  input.segments_read = input.segments.size();
  std::ostringstream source;
  source << (detector.detector == Detector::lsd ? "LSD" : "EDLines") << " (at least " << detector.min_length << " px"
         << (detector.refine ? ", refitted on the image gradient" : "")
         << (detector.refine && detector.join ? ", pieces joined)" : ")");
  input.segments_source = source.str();
  cap_segments(input);
}

/// The input's segments undistorted onto a calibrated camera's pinhole
/// camera (undistort_segments), and said so in its record.
inline void undistort_into(ImageInput& input, const CameraCalibration& calibration) {
  input.segments = undistort_segments(input.segments, calibration);
  input.segments_source += ", undistorted by the calibration";
  input.undistorted = true;
}

/// The principal point and distance of a calibrated camera's pinhole camera
/// in `given`, which must hold neither, nor a distortion (invalid_input): the
/// calibration's lens model undistorts the segments, and no κ is estimated
/// on top of it.
inline CameraPrior calibrated_prior(CameraPrior given, const CameraCalibration& calibration, const char* where) {
  if (given.principal_point || given.principal_distance) {
    rotkit::detail::fail(where, "a calibration gives the principal distance and point: give neither with it");
  }
  if (given.distortion) {
    rotkit::detail::fail(where, "a calibration gives the lens's distortion: give no distortion κ with it");
  }
  const InteriorOrientation io = calibration.interior_orientation();
  given.principal_point = io.principal_point;
  given.principal_distance = io.principal_distance;
  given.estimate_distortion = false;
  return given;
}

/// The prior of an estimate: the one given, with the EXIF's c (σ
/// exif::kRelativeSigma) as the prior of the principal distance.
inline CameraPrior prior_with_exif(const ImageInput& input, CameraPrior given) {
  if (input.focal) {
    given.distance_prior = DistancePrior{input.focal->principal_distance,
                                         exif::kRelativeSigma * input.focal->principal_distance};
  }
  return given;
}

namespace detail {

inline nlohmann::json matrix_json(const Eigen::Matrix3d& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) rows.push_back({m(i, 0), m(i, 1), m(i, 2)});
  return rows;
}

inline nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace detail

/// How many segments carry each label: background, directions 1, 2, 3.
inline std::array<int, 4> label_counts(const ManhattanEstimate& e, std::size_t n) {
  std::array<int, 4> counts{{0, 0, 0, 0}};
  for (std::size_t i = 0; i < n; ++i) ++counts[std::size_t(e.labels.empty() ? 0 : e.labels[i])];
  return counts;
}

namespace detail {

inline nlohmann::json vector_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

/// The Manhattan estimate's keys: rotation, covariance, vanishing points,
/// support, evidence and the directions beyond the frame.
inline void add_manhattan_keys(nlohmann::json& out, const ManhattanEstimate& e) {
  using nlohmann::json;
  out["status"] = to_string(e.status);
  out["message"] = e.message;
  if (e.has_rotation()) {
    out["rotation"] = matrix_json(e.rotation.as_matrix());
    out["rotation_covariance"] = matrix_json(e.covariance);
    json vps = json::array();
    for (const Eigen::Vector3d& v : e.vanishing_points) vps.push_back(vector_json(v));
    out["vanishing_points"] = vps;
  } else {
    out["rotation"] = nullptr;
    out["rotation_covariance"] = nullptr;
    out["vanishing_points"] = nullptr;
  }
  out["directions_found"] = e.directions_found;
  out["support"] = {e.support[0], e.support[1], e.support[2]};
  out["sigma0"] = number_or_null(e.sigma0);
  out["log10_nfa"] = number_or_null(e.log10_nfa);
  json direction_nfa = json::array();
  for (double v : e.direction_log10_nfa) direction_nfa.push_back(number_or_null(v));
  out["direction_log10_nfa"] = direction_nfa;
  json others = json::array();
  for (const OtherDirection& d : e.other_directions) {
    others.push_back({{"direction", vector_json(d.direction)},
                      {"vanishing_point", vector_json(d.vanishing_point)},
                      {"support", d.segments.size()},
                      {"segments", d.segments},
                      {"log10_nfa", number_or_null(d.log10_nfa)},
                      {"angle_to_frame_deg", d.angle_to_frame_deg}});
  }
  out["other_directions"] = others;
  json alternatives = json::array();
  for (const Alternative& a : e.alternatives) {
    alternatives.push_back({{"rotation", matrix_json(a.rotation.as_matrix())},
                            {"rotation_covariance", matrix_json(a.covariance)},
                            {"log10_nfa", number_or_null(a.log10_nfa)},
                            {"log10_ratio", number_or_null(a.log10_ratio)},
                            {"support", a.support}});
  }
  out["alternatives"] = alternatives;
}

/// What a gravity prior did (CameraPrior::gravity, FramePrior::gravity):
/// the rotation's column it was taken for (1-based, as the labels), its χ²,
/// the angle before the fusion and whether it was fused; null without one.
inline nlohmann::json gravity_json(const std::optional<GravityFit>& fit) {
  using nlohmann::json;
  if (!fit) return nullptr;
  return {{"column", fit->column + 1},
          {"chi2", std::isfinite(fit->chi2) ? json(fit->chi2) : json(nullptr)},
          {"angle_deg", fit->angle_deg},
          {"applied", fit->applied}};
}

/// The camera's keys: image size, principal point and distance with their
/// sources, and the EXIF the distance's prior came from.
inline void add_camera_keys(nlohmann::json& out, const ImageInput& input, const CameraEstimate& camera) {
  using nlohmann::json;
  out["image_size"] = input.width > 0 ? json{input.width, input.height} : json(nullptr);
  out["principal_point"] = {camera.io.principal_point.x(), camera.io.principal_point.y()};
  out["principal_point_source"] = camera.principal_point_given ? "given" : "image centre";
  out["principal_distance"] = camera.io.principal_distance;
  out["principal_distance_source"] = to_string(camera.principal_distance_source);
  out["principal_distance_estimated"] = camera.principal_distance_source == DistanceSource::vanishing_points;
  out["principal_distance_note"] = camera.principal_distance_note;
  out["principal_distance_sigma"] = camera.principal_distance_sigma;
  // a calibration undistorted the segments by its own model (no κ); else
  // κ of the division model, given, estimated or none
  out["distortion"] = input.undistorted ? json(nullptr) : json(camera.io.distortion);
  out["distortion_sigma"] = input.undistorted ? json(nullptr) : json(camera.distortion_sigma);
  out["distortion_source"] = input.undistorted ? "calibration" : to_string(camera.distortion_source);
  out["gravity"] = gravity_json(camera.gravity);
  if (input.exif && input.exif->has_exif) {
    const exif::Camera& x = *input.exif;
    auto optional_number = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
    out["exif"] = {{"make", x.make},
                   {"model", x.model},
                   {"orientation", x.orientation},
                   {"focal_length_35mm", optional_number(x.focal_35mm)},
                   {"focal_length_mm", optional_number(x.focal_mm)},
                   {"principal_distance", input.focal ? json(input.focal->principal_distance) : json(nullptr)}};
  } else {
    out["exif"] = nullptr;
  }
}

/// The model the evidence prefers (atlanta.hpp), its directions and the
/// horizon, which is its, from every horizontal direction.
inline void add_atlanta_keys(nlohmann::json& out, const ImageInput& input, const AtlantaEstimate& atlanta) {
  using nlohmann::json;
  out["model"] = to_string(atlanta.model);
  auto scene_direction = [](const SceneDirection& d) {
    return json{{"direction", vector_json(d.direction)},
                {"vanishing_point", vector_json(d.vanishing_point)},
                {"support", d.support},
                {"log10_nfa", number_or_null(d.log10_nfa)}};
  };
  if (atlanta.has_rotation()) {
    out["vertical"] = scene_direction(atlanta.vertical);
    json horizontal = json::array();
    for (const SceneDirection& d : atlanta.horizontal) horizontal.push_back(scene_direction(d));
    out["horizontal"] = horizontal;
    out["atlanta_labels"] = atlanta.labels;
  } else {
    out["vertical"] = nullptr;
    out["horizontal"] = nullptr;
    out["atlanta_labels"] = nullptr;
  }
  if (atlanta.has_rotation() && input.width > 0) {
    const Horizon& h = atlanta.horizon;
    out["horizon"] = vector_json(h.line);
    out["horizon_sigma"] = {number_or_null(h.sigma[0]), number_or_null(h.sigma[1])};
  } else {
    out["horizon"] = nullptr;
    out["horizon_sigma"] = nullptr;
  }
}

/// The segments' keys: each segment, its own covariance (its endpoints'
/// displacements across it, pixels², as [c_ss, c_se, c_ee], null where it
/// has none), its label and the counts.
inline void add_segment_keys(nlohmann::json& out, const ImageInput& input, const ManhattanEstimate& e) {
  using nlohmann::json;
  out["labels"] = e.labels.empty() ? std::vector<int>(input.segments.size(), 0) : e.labels;
  json segments = json::array();
  json covariances = json::array();
  for (const Segment& s : input.segments) {
    segments.push_back({s.start.x(), s.start.y(), s.end.x(), s.end.y()});
    if (s.covariance) {
      covariances.push_back({(*s.covariance)(0, 0), (*s.covariance)(0, 1), (*s.covariance)(1, 1)});
    } else {
      covariances.push_back(nullptr);
    }
  }
  out["segments"] = segments;
  out["segment_covariances"] = covariances;
  const auto counts = label_counts(e, input.segments.size());
  out["segment_counts"] = {{"used", input.segments.size()}, {"read", input.segments_read},
                           {"background", counts[0]},      {"direction_1", counts[1]},
                           {"direction_2", counts[2]},     {"direction_3", counts[3]}};
  out["segments_source"] = input.segments_source;
}

}  // namespace detail

/// The record of one estimate (the README's "JSON output" lists its keys).
/// Non-finite numbers are null.
inline nlohmann::json estimate_record(const ImageInput& input, const CameraEstimate& camera, Method method,
                                      double estimation_ms) {
  nlohmann::json out;
  out["input"] = input.name;
  out["method"] = to_string(method);
  detail::add_manhattan_keys(out, camera.estimate);
  detail::add_camera_keys(out, input, camera);
  detail::add_atlanta_keys(out, input, camera.atlanta);
  detail::add_segment_keys(out, input, camera.estimate);
  out["timings_ms"] = {{"decode", input.decode_ms},
                       {"detection", input.detection_ms},
                       {"estimation", estimation_ms},
                       {"total", input.decode_ms + input.detection_ms + estimation_ms}};
  out["notes"] = input.notes;
  return out;
}

/// The numbers an overlay shows (OverlayOptions::caption): the rotation as
/// Euler angles (extrinsic x, y, z, degrees), c with its source and σ, and
/// the horizon's height at the left and right edges of an image `width`
/// pixels wide (with its 1σ).
inline std::vector<std::string> overlay_caption(const CameraEstimate& camera, int width) {
  std::vector<std::string> lines;
  char buffer[256];
  const ManhattanEstimate& e = camera.estimate;
  if (e.has_rotation()) {
    const Eigen::Vector3d a = e.rotation.as_euler("xyz") / kDegree;
    std::snprintf(buffer, sizeof buffer, "%srotation (Euler xyz): %.2f, %.2f, %.2f deg",
                  e.ok() ? "" : "ambiguous: best ", a.x(), a.y(), a.z());
    lines.emplace_back(buffer);
    for (std::size_t k = 0; k < e.alternatives.size(); ++k) {
      const Alternative& alt = e.alternatives[k];
      const Eigen::Vector3d b = alt.rotation.as_euler("xyz") / kDegree;
      std::snprintf(buffer, sizeof buffer, "  or %.2f, %.2f, %.2f deg (10^%.1f as probable)", b.x(), b.y(), b.z(),
                    alt.log10_ratio);
      lines.emplace_back(buffer);
    }
  } else {
    lines.push_back(std::string("no estimate: ") + to_string(e.status));
  }
  std::snprintf(buffer, sizeof buffer, "c = %.1f px (%s%s", camera.io.principal_distance,
                to_string(camera.principal_distance_source), camera.principal_distance_sigma > 0 ? ", sigma " : ")");
  std::string c_line = buffer;
  if (camera.principal_distance_sigma > 0) {
    std::snprintf(buffer, sizeof buffer, "%.1f px)", camera.principal_distance_sigma);
    c_line += buffer;
  }
  lines.push_back(c_line);
  if (e.has_rotation() && width > 0) {
    // the JSON's horizon: the Atlanta estimate's
    const Horizon h = camera.atlanta.has_rotation() ? camera.atlanta.horizon
                          : horizon(e, camera.io, width, camera.principal_distance_sigma);
    std::snprintf(buffer, sizeof buffer, "horizon: y = %.1f px (left), %.1f px (right), 1 sigma %.1f / %.1f px",
                  line_height(h.line, 0), line_height(h.line, width - 1), h.sigma[0], h.sigma[1]);
    lines.emplace_back(buffer);
  }
  return lines;
}

/// The image file of `input.name` decoded for detection
/// (read_image_for_detection, or whole when `whole`), its size and the
/// decoding's time in `input`.
inline DecodedImage decode_into(ImageInput& input, const DetectorOptions& detector, bool whole = false) {
  const auto t0 = std::chrono::steady_clock::now();
  // no working size is too large for the whole picture: it is decoded unreduced
  const DecodedImage decoded = read_image_for_detection(
      input.name, whole ? std::numeric_limits<double>::infinity() : detector.max_working_pixels);
  input.decode_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  input.width = decoded.width;
  input.height = decoded.height;
  return decoded;
}

/// An image file's record as `rotkit-legoland --json IMAGE` makes it: the
/// image decoded (decode_into: a large JPEG at the size detection needs),
/// its EXIF prior unless `use_exif` is false, its segments detected, the
/// estimate with `given`'s principal point and distance, or with a
/// `calibration` the segments undistorted and its pinhole camera's (then
/// `given` holds neither). Throws invalid_input for an unreadable image or
/// an invalid calibration.
inline nlohmann::json image_record(const std::string& path, const CameraPrior& given, Method method,
                                   const DetectorOptions& detector, bool use_exif,
                                   const std::optional<CameraCalibration>& calibration = std::nullopt) {
  const CameraPrior prior = calibration ? calibrated_prior(given, *calibration, "legoland::image_record") : given;
  ImageInput input;
  input.name = path;
  const DecodedImage decoded = decode_into(input, detector);
  if (use_exif) read_exif(input, path);
  detect_into(input, decoded.image, detector, decoded.reduction);
  if (calibration) undistort_into(input, *calibration);
  const auto t0 = std::chrono::steady_clock::now();
  const CameraEstimate camera = estimate_camera(input.segments, input.size(), prior_with_exif(input, prior), method);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return estimate_record(input, camera, method, ms);
}

}  // namespace legoland
}  // namespace rotkit
