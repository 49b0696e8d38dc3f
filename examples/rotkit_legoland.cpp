// rotkit-legoland: a camera's rotation from the straight lines of one image of
// a Manhattan ("legoland") scene — the command line of DESIGN.md.
//
//   rotkit-legoland [IMAGE...] [--segments FILE] [--size WxH]
//                   [--principal-distance C] [--principal-point X,Y]
//                   [--method grouping|sphere] [--min-length PX] [--json]
//                   [--overlay OUT.png] [--jobs N] [--no-exif] [--same-camera] [--demo]
//                   [--detector lsd|edlines] [--no-refine] [--max-working-pixels N]
//
// Segments come from OpenCV's LSD (or EDLines) on the image, refitted on its
// gradient with a covariance each (line_refit.hpp), or from --segments. Without
// --principal-distance it is estimated from the vanishing points
// (self_calibration.hpp), fused with the EXIF focal length of the image as a
// prior (exif_camera.hpp; --no-exif ignores it). Several images: one JSON object per line (JSON
// Lines) with --json, in the order given, estimated --jobs at a time, with a
// progress line per image on stderr as each one ends.
// Exit codes: 0 every estimate found, 1 some image has no estimate (its
// status on stderr), 2 bad usage or unreadable input (a one-line reason).

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <rotkit/constants.hpp>
#include <rotkit/legoland.hpp>
#include <rotkit/legoland/opencv.hpp>

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdarg>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "demo_scene.hpp"
#include "exif_camera.hpp"
#include "segments_file.hpp"

namespace {

using namespace rotkit::legoland;
using json = nlohmann::json;
using rotkit::kDegree;
constexpr int kMaxSide = 16384;                 // pixels, for --size and images
constexpr std::size_t kMaxSegments = 20000;     // the longest are kept
const char* const kProgram = "rotkit-legoland";

/// Bad usage or unreadable input: exit 2 with this reason.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The command line, parsed and checked once.
struct Settings {
  std::vector<std::string> images;
  std::string segments_path, overlay;
  std::optional<ImageSize> size;
  std::optional<Eigen::Vector2d> principal_point;
  std::optional<double> principal_distance;
  Method method = Method::grouping;
  DetectorOptions detector;  // --detector, --min-length, --no-refine
  unsigned jobs = 1;       // images estimated at once
  bool json = false, demo = false;
  bool exif = true;  // use the images' EXIF focal length as a prior of c
  bool same_camera = false;  // one c for all images (else for images of equal EXIF camera)
};

/// The options that are checked or parsed before they become Settings, as
/// CLI11 reads them (it fills the plain fields of Settings directly).
struct OptionText {
  std::string size, principal_point, method = "grouping", detector = "lsd";
  bool no_refine = false;
  double principal_distance = 0;
  bool principal_distance_given = false;
  unsigned jobs = 0;  // 0: every core
};

struct Result {
  CameraEstimate camera;
  double estimation_ms = 0;
};

/// One input: an image and/or segments, and what the run found.
struct Job {
  std::string name;  // the image path, the segments path, or "demo"
  cv::Mat image;     // empty for segments without an image
  int width = 0, height = 0;
  std::vector<Segment> segments;
  std::size_t segments_read = 0;
  std::string segments_source;
  std::vector<std::string> notes;
  double detection_ms = 0;
  std::optional<exif_camera::Camera> exif;        // read unless --no-exif
  std::optional<exif_camera::FocalPrior> focal;   // c from the EXIF, for the image as read
  std::optional<JointDistance> shared;            // the c its camera's images share
  std::string camera;                             // the camera it shares c with ("" none)
  std::optional<Result> alone;                    // its estimate with its own c (first pass)
};

double milliseconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

/// Text for stdout, built with printf formats (a job's summary is built
/// while other jobs run, and printed in input order).
struct Text {
  std::string s;
  __attribute__((format(printf, 2, 3))) void printf(const char* format, ...) {
    char buffer[1024];
    va_list args;
    va_start(args, format);
    const int n = std::vsnprintf(buffer, sizeof buffer, format, args);
    va_end(args);
    if (n < 0) return;
    if (std::size_t(n) < sizeof buffer) {
      s.append(buffer, std::size_t(n));
      return;
    }
    std::string long_text(std::size_t(n) + 1, '\0');
    va_start(args, format);
    std::vsnprintf(long_text.data(), long_text.size(), format, args);
    va_end(args);
    s.append(long_text.data(), std::size_t(n));
  }
};

double parse_number(const std::string& text, const std::string& what) {
  double v = 0;
  if (!segments_file::number(segments_file::trim(text), v) || !std::isfinite(v)) {
    throw UsageError(what + " '" + text + "' is not a finite number");
  }
  return v;
}

ImageSize parse_size(const std::string& text) {
  const std::size_t x = text.find_first_of("xX");
  if (x == std::string::npos) throw UsageError("--size '" + text + "' is not WxH (e.g. 640x480)");
  const double w = parse_number(text.substr(0, x), "--size width"), h = parse_number(text.substr(x + 1), "--size height");
  if (w != std::floor(w) || h != std::floor(h) || w < 1 || h < 1) {
    throw UsageError("--size '" + text + "' needs positive whole numbers of pixels");
  }
  if (w > kMaxSide || h > kMaxSide) {
    throw UsageError("--size '" + text + "' is larger than " + std::to_string(kMaxSide) + " pixels on a side");
  }
  return {int(w), int(h)};
}

Eigen::Vector2d parse_point(const std::string& text) {
  const std::size_t comma = text.find(',');
  if (comma == std::string::npos) throw UsageError("--principal-point '" + text + "' is not X,Y");
  return {parse_number(text.substr(0, comma), "--principal-point x"),
          parse_number(text.substr(comma + 1), "--principal-point y")};
}

/// Checks a path before OpenCV sees it, for a reason better than "empty".
void check_readable_file(const std::string& path, const std::string& what) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw UsageError(what + " '" + path + "' does not exist");
  if (std::filesystem::is_directory(status)) throw UsageError(what + " '" + path + "' is a directory, not a file");
  std::ifstream probe(path, std::ios::binary);
  if (!probe) throw UsageError(what + " '" + path + "' cannot be opened");
  if (std::filesystem::file_size(path, ec) == 0) throw UsageError(what + " '" + path + "' is empty");
}

/// Sends stderr to /dev/null while it lives: the codecs under OpenCV
/// (libpng, libjpeg) print their own complaints about a broken file, and
/// the program's one-line reason should be the only one.
class QuietStderr {
 public:
  QuietStderr() {
    std::fflush(stderr);
    saved_ = ::dup(2);
    const int null = ::open("/dev/null", O_WRONLY);
    if (saved_ >= 0 && null >= 0) ::dup2(null, 2);
    if (null >= 0) ::close(null);
  }
  ~QuietStderr() {
    std::fflush(stderr);
    if (saved_ >= 0) {
      ::dup2(saved_, 2);
      ::close(saved_);
    }
  }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  int saved_ = -1;
};

/// Held while stderr is silenced or written, so that a job decoding an image
/// does not swallow another's progress line.
std::mutex stderr_mutex;

cv::Mat read_image(const std::string& path) {
  check_readable_file(path, "image");
  cv::Mat image;
  try {
    const std::lock_guard<std::mutex> lock(stderr_mutex);
    const QuietStderr quiet;
    image = cv::imread(path, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    throw UsageError("image '" + path + "' cannot be decoded: " + e.msg);
  }
  if (image.empty()) throw UsageError("image '" + path + "' is not an image OpenCV can read");
  if (image.cols > kMaxSide || image.rows > kMaxSide) {
    throw UsageError("image '" + path + "' is larger than " + std::to_string(kMaxSide) + " pixels on a side");
  }
  return image;
}

void read_segments(const std::string& path, Job& job) {
  check_readable_file(path, "segments file");
  std::ifstream in(path);
  segments_file::Contents contents;
  try {
    contents = segments_file::parse(in, kMaxSegments);
  } catch (const segments_file::ParseError& e) {
    throw UsageError("segments file '" + path + "', " + e.what());
  }
  if (contents.read == 0) throw UsageError("segments file '" + path + "' holds no segments");
  job.segments = std::move(contents.segments);
  job.segments_read = contents.read;
  job.segments_source = "file";
  if (contents.capped()) {
    job.notes.push_back("kept the " + std::to_string(kMaxSegments) + " longest of " + std::to_string(contents.read) +
                        " segments");
  }
}

void detect(Job& job, const DetectorOptions& detector) {
  const auto t0 = std::chrono::steady_clock::now();
  job.segments = detect_segments(job.image, detector);
  job.detection_ms = milliseconds_since(t0);
  job.segments_read = job.segments.size();
  std::ostringstream source;
  source << (detector.detector == Detector::lsd ? "LSD" : "EDLines") << " (at least " << detector.min_length << " px"
         << (detector.refine ? ", refitted on the image gradient)" : ")");
  job.segments_source = source.str();
  if (job.segments.size() > kMaxSegments) {
    std::sort(job.segments.begin(), job.segments.end(),
              [](const Segment& a, const Segment& b) { return a.length() > b.length(); });
    job.segments.resize(kMaxSegments);
    job.notes.push_back("kept the " + std::to_string(kMaxSegments) + " longest of " +
                        std::to_string(job.segments_read) + " segments");
  }
}

Result estimate(const Job& job, const Settings& settings) {
  Result result;
  std::optional<ImageSize> size;
  if (job.width > 0) size = ImageSize{job.width, job.height};
  const auto t0 = std::chrono::steady_clock::now();
  CameraPrior prior{settings.principal_point, settings.principal_distance, std::nullopt};
  if (job.focal) {
    prior.distance_prior = DistancePrior{job.focal->principal_distance, exif_camera::kRelativeSigma * job.focal->principal_distance};
  }
  if (job.shared && !settings.principal_distance) {
    // the c of its camera, from all its images, with that c's uncertainty
    prior.principal_distance = job.shared->value;
    prior.principal_distance_sigma = job.shared->sigma;
    result.camera = estimate_camera(job.segments, size, prior, settings.method);
    result.camera.principal_distance_source = DistanceSource::vanishing_points;
    result.camera.principal_distance_note = "shared by the " + std::to_string(job.shared->used) +
                                            " images of " + (job.camera.empty() ? "one camera" : job.camera) +
                                            " whose vanishing points gave c";
  } else {
    result.camera = estimate_camera(job.segments, size, prior, settings.method);
  }
  result.estimation_ms = milliseconds_since(t0);
  return result;
}

json matrix_json(const Eigen::Matrix3d& m) {
  json rows = json::array();
  for (int i = 0; i < 3; ++i) rows.push_back({m(i, 0), m(i, 1), m(i, 2)});
  return rows;
}

std::array<int, 4> label_counts(const ManhattanEstimate& e, std::size_t n) {
  std::array<int, 4> counts{{0, 0, 0, 0}};
  for (std::size_t i = 0; i < n; ++i) ++counts[std::size_t(e.labels.empty() ? 0 : e.labels[i])];
  return counts;
}

json to_json(const Job& job, const Result& r, const Settings& settings) {
  const ManhattanEstimate& e = r.camera.estimate;
  json out;
  out["input"] = job.name;
  out["status"] = to_string(e.status);
  out["message"] = e.message;
  out["method"] = to_string(settings.method);
  if (e.ok()) {
    out["rotation"] = matrix_json(e.rotation.as_matrix());
    out["rotation_covariance"] = matrix_json(e.covariance);
    json vps = json::array();
    for (const Eigen::Vector3d& v : e.vanishing_points) vps.push_back({v.x(), v.y(), v.z()});
    out["vanishing_points"] = vps;
  } else {
    out["rotation"] = nullptr;
    out["rotation_covariance"] = nullptr;
    out["vanishing_points"] = nullptr;
  }
  out["directions_found"] = e.directions_found;
  out["support"] = {e.support[0], e.support[1], e.support[2]};
  out["log10_nfa"] = std::isfinite(e.log10_nfa) ? json(e.log10_nfa) : json(nullptr);
  json direction_nfa = json::array();
  for (double v : e.direction_log10_nfa) direction_nfa.push_back(std::isfinite(v) ? json(v) : json(nullptr));
  out["direction_log10_nfa"] = direction_nfa;
  json others = json::array();
  for (const OtherDirection& d : e.other_directions) {
    others.push_back({{"direction", {d.direction.x(), d.direction.y(), d.direction.z()}},
                      {"vanishing_point", {d.vanishing_point.x(), d.vanishing_point.y(), d.vanishing_point.z()}},
                      {"support", d.segments.size()},
                      {"segments", d.segments},
                      {"log10_nfa", d.log10_nfa},
                      {"angle_to_frame_deg", d.angle_to_frame_deg}});
  }
  out["other_directions"] = others;
  out["image_size"] = job.width > 0 ? json{job.width, job.height} : json(nullptr);
  out["principal_point"] = {r.camera.io.principal_point.x(), r.camera.io.principal_point.y()};
  out["principal_point_source"] = r.camera.principal_point_given ? "given" : "image centre";
  out["principal_distance"] = r.camera.io.principal_distance;
  out["principal_distance_source"] = to_string(r.camera.principal_distance_source);
  out["principal_distance_estimated"] = r.camera.principal_distance_source == DistanceSource::vanishing_points;
  if (!r.camera.principal_distance_note.empty()) out["principal_distance_note"] = r.camera.principal_distance_note;
  out["principal_distance_sigma"] = r.camera.principal_distance_sigma;
  if (job.exif && job.exif->has_exif) {
    const exif_camera::Camera& x = *job.exif;
    auto optional_number = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
    out["exif"] = {{"make", x.make},
                   {"model", x.model},
                   {"orientation", x.orientation},
                   {"focal_length_35mm", optional_number(x.focal_35mm)},
                   {"focal_length_mm", optional_number(x.focal_mm)},
                   {"principal_distance", job.focal ? json(job.focal->principal_distance) : json(nullptr)}};
  } else {
    out["exif"] = nullptr;
  }
  if (e.ok() && job.width > 0) {
    const Horizon h = horizon(e, r.camera.io, job.width, r.camera.principal_distance_sigma);
    out["horizon"] = {h.line.x(), h.line.y(), h.line.z()};
    out["horizon_sigma"] = {std::isfinite(h.sigma[0]) ? json(h.sigma[0]) : json(nullptr),
                            std::isfinite(h.sigma[1]) ? json(h.sigma[1]) : json(nullptr)};
  } else {
    out["horizon"] = nullptr;
    out["horizon_sigma"] = nullptr;
  }
  out["labels"] = e.labels.empty() ? std::vector<int>(job.segments.size(), 0) : e.labels;
  json segs = json::array();
  for (const Segment& s : job.segments) segs.push_back({s.start.x(), s.start.y(), s.end.x(), s.end.y()});
  out["segments"] = segs;
  // Each segment's own covariance (its endpoints' displacements across it,
  // pixels², as [c_ss, c_se, c_ee]), null where it has none.
  json covariances = json::array();
  for (const Segment& s : job.segments) {
    if (s.covariance) {
      covariances.push_back({(*s.covariance)(0, 0), (*s.covariance)(0, 1), (*s.covariance)(1, 1)});
    } else {
      covariances.push_back(nullptr);
    }
  }
  out["segment_covariances"] = covariances;
  const auto counts = label_counts(e, job.segments.size());
  out["segment_counts"] = {{"used", job.segments.size()},   {"read", job.segments_read},
                           {"background", counts[0]},        {"direction_1", counts[1]},
                           {"direction_2", counts[2]},       {"direction_3", counts[3]}};
  out["segments_source"] = job.segments_source;
  out["timings_ms"] = {{"detection", job.detection_ms},
                       {"estimation", r.estimation_ms},
                       {"total", job.detection_ms + r.estimation_ms}};
  out["notes"] = job.notes;
  return out;
}

std::string point_text(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(1);
  if (std::abs(v.z()) < 1e-12 * v.head<2>().norm()) {
    const Eigen::Vector2d d = v.head<2>().normalized();
    out.precision(3);
    out << "at infinity, image direction (" << d.x() << ", " << d.y() << ")";
  } else {
    out << "(" << v.x() / v.z() << ", " << v.y() / v.z() << ")";
  }
  return out.str();
}

/// The human-readable summary of one job.
std::string summary(const Job& job, const Result& r, const Settings& settings) {
  const ManhattanEstimate& e = r.camera.estimate;
  Text out;
  out.printf("%s: %s", kProgram, job.name.c_str());
  if (job.width > 0) out.printf(" (%d×%d)", job.width, job.height);
  out.printf(", %zu segments from %s\n", job.segments.size(), job.segments_source.c_str());
  for (const std::string& note : job.notes) out.printf("  note: %s\n", note.c_str());
  out.printf("  method              %s\n", to_string(settings.method));
  out.printf("  status              %s: %s\n", to_string(e.status), e.message.c_str());
  if (e.ok()) {
    const Eigen::Matrix3d m = e.rotation.as_matrix();
    out.printf("  rotation            [% .6f % .6f % .6f]   columns: the scene directions\n", m(0, 0), m(0, 1), m(0, 2));
    out.printf("                      [% .6f % .6f % .6f]   in the camera frame (x right,\n", m(1, 0), m(1, 1), m(1, 2));
    out.printf("                      [% .6f % .6f % .6f]   y down, z forward)\n", m(2, 0), m(2, 1), m(2, 2));
    const Eigen::Vector3d s = e.covariance.diagonal().cwiseMax(0).cwiseSqrt() / kDegree;
    out.printf("  precision (1σ)      %.3f° %.3f° %.3f° about the camera axes\n", s.x(), s.y(), s.z());
    for (int k = 0; k < 3; ++k) {
      out.printf("  vanishing point %d   %s\n", k + 1, point_text(e.vanishing_points[std::size_t(k)]).c_str());
    }
    for (std::size_t k = 0; k < e.other_directions.size(); ++k) {
      const OtherDirection& d = e.other_directions[k];
      out.printf("  other direction %zu   %s, %zu segments, %.1f° / %.1f° / %.1f° from directions 1 / 2 / 3\n", k + 1,
                  point_text(d.vanishing_point).c_str(), d.segments.size(), d.angle_to_frame_deg[0],
                  d.angle_to_frame_deg[1], d.angle_to_frame_deg[2]);
    }
  }
  if (std::isfinite(e.log10_nfa)) {
    out.printf("  evidence            NFA 10^%.1f (random segments would give a frame this well supported %s)\n",
                e.log10_nfa, e.log10_nfa <= 0 ? "less than once" : "about as often");
  }
  out.printf("  principal point     (%.1f, %.1f), %s\n", r.camera.io.principal_point.x(), r.camera.io.principal_point.y(),
              (r.camera.principal_point_given ? "given" : "image centre"));
  const std::string source = to_string(r.camera.principal_distance_source);
  const std::string distance_text =
      r.camera.principal_distance_note.empty()
          ? source
          : (r.camera.principal_distance_source == DistanceSource::vanishing_points ? r.camera.principal_distance_note
                                                                        : source + ": " + r.camera.principal_distance_note);
  out.printf("  principal distance  %.1f px, %s", r.camera.io.principal_distance, distance_text.c_str());
  if (r.camera.principal_distance_sigma > 0) out.printf(", σ %.1f px", r.camera.principal_distance_sigma);
  out.printf("\n");
  if (job.focal) {
    out.printf("  EXIF prior          %.1f px (%s), σ %.0f %%\n", job.focal->principal_distance, job.focal->tag.c_str(),
               100 * exif_camera::kRelativeSigma);
  }
  if (e.ok() && job.width > 0) {
    const Horizon h = horizon(e, r.camera.io, job.width, r.camera.principal_distance_sigma);
    out.printf("  horizon             y = %.1f and %.1f px at the left and right edges (1σ %.1f and %.1f px)\n",
               line_height(h.line, 0), line_height(h.line, job.width - 1), h.sigma[0], h.sigma[1]);
  }
  const auto counts = label_counts(e, job.segments.size());
  out.printf("  segments            direction 1: %d, direction 2: %d, direction 3: %d, background: %d\n", counts[1],
              counts[2], counts[3], counts[0]);
  out.printf("  timings             detection %.1f ms, estimation %.1f ms\n", job.detection_ms, r.estimation_ms);
  return out.s;
}

std::string overlay_path(const std::string& overlay, const std::string& name, bool several) {
  if (!several) return overlay;
  const std::filesystem::path p(overlay);
  const std::string stem = std::filesystem::path(name).stem().string();
  return (p.parent_path() / (p.stem().string() + "-" + stem + p.extension().string())).string();
}

void write_overlay(const std::string& path, const Job& job, const Result& r) {
  cv::Mat canvas = job.image.empty() ? cv::Mat(job.height, job.width, CV_8UC3, cv::Scalar(255, 255, 255))
                                     : job.image.clone();
  OverlayOptions options;
  options.principal_distance_sigma = r.camera.principal_distance_sigma;
  draw_overlay(canvas, job.segments, r.camera.estimate, r.camera.io, options);
  bool written = false;
  try {
    written = cv::imwrite(path, canvas);
  } catch (const cv::Exception& e) {
    throw UsageError("cannot write the overlay '" + path + "': " + e.msg);
  }
  if (!written) throw UsageError("cannot write the overlay '" + path + "'");
}

/// The demo: a rendered scene of known rotation through the whole pipeline.
int run_demo(const Settings& settings) {
  const demo::DemoScene scene = demo::render_demo_scene();
  Job job;
  job.name = "demo";
  job.image = scene.image;
  job.width = scene.image.cols;
  job.height = scene.image.rows;
  detect(job, settings.detector);
  const Result r = estimate(job, settings);
  const bool ok = r.camera.estimate.ok();
  const double error = ok ? rotkit::FiniteGroup<double>::octahedral().distance(r.camera.estimate.rotation, scene.rotation) / kDegree
                          : 180.0;
  const double c_error = 100 * (r.camera.io.principal_distance / scene.io.principal_distance - 1);
  if (settings.json) {
    json out = to_json(job, r, settings);
    out["truth"] = {{"rotation", matrix_json(scene.rotation.as_matrix())},
                    {"principal_distance", scene.io.principal_distance}};
    out["error_deg"] = ok ? json(error) : json(nullptr);
    std::cout << out.dump() << "\n";
  } else {
    std::printf("Demo: a rendered legoland scene with a known camera (rotation and principal distance %.1f px).\n",
                scene.io.principal_distance);
    std::fputs(summary(job, r, settings).c_str(), stdout);
    const auto reduced = rotkit::FiniteGroup<double>::octahedral().reduce(scene.rotation);
    const Eigen::Matrix3d t = reduced.rotation.as_matrix();
    std::printf("  truth               [% .6f % .6f % .6f]\n", t(0, 0), t(0, 1), t(0, 2));
    std::printf("                      [% .6f % .6f % .6f]\n", t(1, 0), t(1, 1), t(1, 2));
    std::printf("                      [% .6f % .6f % .6f]\n", t(2, 0), t(2, 1), t(2, 2));
    if (ok) {
      std::printf("  error               %.3f° (rotation, modulo the octahedral group); principal distance %+.1f %%\n",
                  error, c_error);
    }
  }
  if (!settings.overlay.empty()) write_overlay(settings.overlay, job, r);
  if (!ok) {
    std::fprintf(stderr, "%s: demo: no estimate: %s\n", kProgram, r.camera.estimate.message.c_str());
    return 1;
  }
  if (!(error < 1.0)) {
    std::fprintf(stderr, "%s: demo: the error %.3f° is not below 1°\n", kProgram, error);
    return 1;
  }
  return 0;
}

/// The inputs of a non-demo run, read and checked before anything runs.
std::vector<Job> read_jobs(const Settings& settings) {
  std::vector<Job> jobs;
  if (settings.images.empty()) {
    Job job;
    job.name = settings.segments_path;
    // The image size serves the default principal point (its centre) and
    // the overlay's canvas; the first guess of c can do without it.
    if (!settings.size && (!settings.principal_point || !settings.overlay.empty())) {
      throw UsageError("--segments without an image needs --size WxH (for the principal point and the overlay)");
    }
    if (settings.size) {
      job.width = settings.size->width;
      job.height = settings.size->height;
    }
    read_segments(settings.segments_path, job);
    jobs.push_back(std::move(job));
    return jobs;
  }
  for (const std::string& path : settings.images) {
    Job job;
    job.name = path;
    jobs.push_back(std::move(job));
  }
  return jobs;
}

/// Loads the image of a job and its segments (detected, or from the file).
void load(Job& job, const Settings& settings) {
  job.image = read_image(job.name);
  job.width = job.image.cols;
  job.height = job.image.rows;
  if (settings.exif) {
    job.exif = exif_camera::read(job.name);
    job.focal = exif_camera::principal_distance_prior(*job.exif, job.width, job.height);
    for (const std::string& note : job.exif->notes) job.notes.push_back(note);
  }
  if (settings.size && (settings.size->width != job.width || settings.size->height != job.height)) {
    throw UsageError("--size " + std::to_string(settings.size->width) + "x" + std::to_string(settings.size->height) +
                     " differs from the image's " + std::to_string(job.width) + "x" + std::to_string(job.height));
  }
  if (!settings.segments_path.empty()) {
    read_segments(settings.segments_path, job);
  } else {
    detect(job, settings.detector);
  }
}

/// What one job of a run leaves: its stdout text, its stderr line (for
/// several jobs), its exit code (0, 1 no estimate, 2 unreadable), or an
/// error that ends the run.
struct Outcome {
  std::string out, progress, reason;
  int code = 0;
  std::exception_ptr error;
};

/// Loads, estimates, prints into text and draws job n of `count`.
Outcome process(Job& job, std::size_t n, std::size_t count, const Settings& settings) {
  Outcome o;
  const bool several = count > 1;
  try {
    try {
      const bool loaded = job.width > 0 && (!job.image.empty() || settings.overlay.empty());
      if (!loaded && !settings.images.empty()) load(job, settings);
    } catch (const UsageError& e) {
      if (!several) throw;
      o.progress = std::string(kProgram) + ": [" + std::to_string(n + 1) + "/" + std::to_string(count) + "] " + e.what();
      if (settings.json) o.out = json{{"input", job.name}, {"status", "unreadable"}, {"message", e.what()}}.dump() + "\n";
      o.code = 2;
      return o;
    }
    // the first pass's estimate serves unless the image takes its camera's shared c
    const Result r = job.alone && !job.shared ? *job.alone : estimate(job, settings);
    if (several) {
      Text line;
      line.printf("%s: [%zu/%zu] %s: %s, %zu segments, %.1f ms", kProgram, n + 1, count, job.name.c_str(),
                  to_string(r.camera.estimate.status), job.segments.size(), job.detection_ms + r.estimation_ms);
      o.progress = line.s;
    }
    o.out = settings.json ? to_json(job, r, settings).dump() + "\n" : summary(job, r, settings);
    if (!settings.overlay.empty()) write_overlay(overlay_path(settings.overlay, job.name, several), job, r);
    if (!r.camera.estimate.ok()) {
      o.reason = std::string(kProgram) + ": " + job.name + ": no estimate: " + r.camera.estimate.message;
      o.code = 1;
    }
  } catch (...) {
    o.error = std::current_exception();
  }
  job.image.release();
  job.segments = {};
  job.alone.reset();
  return o;
}

/// Runs body(n) for n in [0, count) on `threads` threads.
template <class Body>
void parallel_for(std::size_t count, unsigned threads, Body&& body) {
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t n; (n = next++) < count;) body(n);
  };
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < std::min<std::size_t>(threads, count); ++t) pool.emplace_back(work);
  for (std::thread& t : pool) t.join();
}

/// The first pass of a run whose images share a camera (--same-camera, or
/// equal EXIF make, model and focal length): each image's c from its own
/// vanishing points, then one c per camera from all of them
/// (joint_principal_distance), which the second pass uses for each image.
/// Unreadable images are left for the second pass to report.
void share_principal_distances(std::vector<Job>& jobs, const Settings& settings) {
  if (settings.principal_distance || jobs.size() < 2 || settings.images.empty()) return;
  std::vector<std::optional<DistancePrior>> found(jobs.size());
  parallel_for(jobs.size(), settings.jobs, [&](std::size_t n) {
    Job& job = jobs[n];
    try {
      load(job, settings);
    } catch (const UsageError&) {
      return;
    }
    job.camera = settings.same_camera ? "the run" : (job.exif ? job.exif->key() : "");
    if (settings.overlay.empty()) job.image.release();  // the second pass needs only the segments
    if (job.camera.empty()) return;
    job.alone = estimate(job, settings);
    const Result& r = *job.alone;
    if (r.camera.principal_distance_source == DistanceSource::vanishing_points ||
        r.camera.principal_distance_source == DistanceSource::exif_and_vanishing_points) {
      found[n] = DistancePrior{r.camera.io.principal_distance, r.camera.principal_distance_sigma};
    }
  });
  std::map<std::string, std::vector<DistancePrior>> by_camera;
  for (std::size_t n = 0; n < jobs.size(); ++n) {
    if (found[n]) by_camera[jobs[n].camera].push_back(*found[n]);
  }
  for (Job& job : jobs) {
    const auto it = by_camera.find(job.camera);
    if (job.camera.empty() || it == by_camera.end() || it->second.size() < 2) continue;
    job.shared = joint_principal_distance(it->second);
  }
}

int run(const Settings& settings) {
  if (settings.demo || (settings.images.empty() && settings.segments_path.empty())) return run_demo(settings);
  std::vector<Job> jobs = read_jobs(settings);
  share_principal_distances(jobs, settings);
  const std::size_t count = jobs.size();
  // Workers take the jobs in input order; the results are printed in that
  // order as soon as each one and all before it are done, the progress
  // lines as the jobs end.
  std::vector<std::optional<Outcome>> outcomes(count);
  std::mutex mutex;
  std::condition_variable done;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  auto work = [&] {
    for (std::size_t n; !stop && (n = next++) < count;) {
      Outcome o = process(jobs[n], n, count, settings);
      if (!o.progress.empty()) {
        const std::lock_guard<std::mutex> lock(stderr_mutex);
        std::fprintf(stderr, "%s\n", o.progress.c_str());
      }
      const std::lock_guard<std::mutex> lock(mutex);
      outcomes[n] = std::move(o);
      done.notify_all();
    }
  };
  std::vector<std::thread> threads;
  for (std::size_t w = 0; w < std::min<std::size_t>(settings.jobs, count); ++w) threads.emplace_back(work);
  int exit_code = 0;
  std::exception_ptr error;
  for (std::size_t n = 0; n < count && !error; ++n) {
    std::unique_lock<std::mutex> lock(mutex);
    done.wait(lock, [&] { return outcomes[n].has_value(); });
    Outcome o = std::move(*outcomes[n]);
    lock.unlock();
    if (o.error) {
      error = o.error;
      stop = true;
      break;
    }
    std::fputs(o.out.c_str(), stdout);
    std::fflush(stdout);
    if (!o.reason.empty()) {
      const std::lock_guard<std::mutex> stderr_lock(stderr_mutex);
      std::fprintf(stderr, "%s\n", o.reason.c_str());
    }
    if (o.code == 2) exit_code = 2;
    if (o.code == 1 && exit_code == 0) exit_code = 1;
  }
  for (std::thread& t : threads) t.join();
  if (error) std::rethrow_exception(error);
  return exit_code;
}

/// Checks the options and completes the Settings CLI11 filled.
void complete_settings(Settings& s, const OptionText& text) {
  if (!std::isfinite(s.detector.min_length) || s.detector.min_length < 0) {
    throw UsageError("--min-length must be a non-negative number of pixels");
  }
  if (text.detector != "lsd" && text.detector != "edlines") {
    throw UsageError("unknown detector '" + text.detector + "': use lsd or edlines");
  }
  if (!std::isfinite(s.detector.max_working_pixels) || s.detector.max_working_pixels < 1024) {
    throw UsageError("--max-working-pixels must be a number of pixels of at least 1024");
  }
  s.detector.detector = detector_from_string(text.detector);
  s.detector.refine = !text.no_refine;
  if (text.method == "grouping") {
    s.method = Method::grouping;
  } else if (text.method == "sphere") {
    s.method = Method::sphere;
  } else {
    throw UsageError("unknown method '" + text.method + "': use grouping or sphere");
  }
  if (text.principal_distance_given) {
    if (!std::isfinite(text.principal_distance) || !(text.principal_distance > 0)) {
      throw UsageError("--principal-distance must be a positive finite number of pixels");
    }
    s.principal_distance = text.principal_distance;
  }
  if (!text.size.empty()) s.size = parse_size(text.size);
  if (!text.principal_point.empty()) s.principal_point = parse_point(text.principal_point);
  if (!s.segments_path.empty() && s.images.size() > 1) {
    throw UsageError("--segments goes with at most one image (it replaces that image's detected segments)");
  }
  s.jobs = text.jobs > 0 ? text.jobs : std::max(1u, std::thread::hardware_concurrency());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rotkit-legoland: a camera's rotation from the straight lines of one image of a Manhattan scene.\n"
               "Without IMAGE and --segments it runs --demo. Exit codes: 0 estimate found, 1 no estimate,\n"
               "2 bad usage or unreadable input."};
  Settings settings;
  OptionText text;
  app.add_option("IMAGE", settings.images, "image file(s); several give JSON Lines with --json");
  app.add_option("--segments", settings.segments_path, "read segments x1,y1,x2,y2 per line instead of detecting them");
  app.add_option("--size", text.size,
                 "image size WxH; with --segments and no image, needed for the default principal point or --overlay");
  auto* c_option = app.add_option("--principal-distance", text.principal_distance,
                                  "principal distance in pixels (default: estimated from the vanishing points)");
  app.add_option("--principal-point", text.principal_point, "principal point X,Y in pixels (default: image centre)");
  app.add_option("--method", text.method, "grouping (default) or sphere");
  app.add_option("--min-length", settings.detector.min_length, "the detector's minimum segment length in pixels (default 20)");
  app.add_option("--detector", text.detector, "lsd (default) or edlines");
  app.add_option("--max-working-pixels", settings.detector.max_working_pixels,
                 "detect on the image reduced to at most this many pixels (default 1000000); segments are reported in "
                 "the image's own pixels");
  app.add_flag("--no-refine", text.no_refine,
               "take the detector's segments as they are (default: refit each on the image gradient, with its own "
               "covariance)");
  app.add_flag("--json", settings.json, "print one JSON object per input");
  app.add_option("--overlay", settings.overlay, "write a picture of the estimate (PNG)");
  app.add_option("--jobs", text.jobs, "images estimated at once (default: every core); results stay in input order");
  app.add_flag("--demo", settings.demo, "run the built-in synthetic scene and check the error");
  bool no_exif = false;
  app.add_flag("--no-exif", no_exif, "ignore the images' EXIF focal length (a prior of the principal distance)");
  app.add_flag("--same-camera", settings.same_camera,
               "the images share one camera: one principal distance from all of them (images of equal EXIF camera "
               "and focal length share it anyway)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) {
      std::cout << app.help();
      return 0;
    }
    std::fprintf(stderr, "%s: %s (see --help)\n", kProgram, e.what());
    return 2;
  }
  try {
    text.principal_distance_given = c_option->count() > 0;
    settings.exif = !no_exif;
    complete_settings(settings, text);
    return run(settings);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "%s: %s\n", kProgram, e.what());
    return 2;
  } catch (const rotkit::invalid_input& e) {
    std::fprintf(stderr, "%s: invalid input: %s\n", kProgram, e.what());
    return 2;
  } catch (const cv::Exception& e) {
    std::fprintf(stderr, "%s: OpenCV: %s\n", kProgram, e.msg.c_str());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "%s: out of memory\n", kProgram);
    return 2;
  }
}
