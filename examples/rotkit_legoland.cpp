// rotkit-legoland: a camera's rotation from the straight lines of one image of
// a Manhattan ("legoland") scene — the command line the README documents.
//
//   rotkit-legoland [IMAGE...] [--segments FILE] [--size WxH]
//                   [--principal-distance C] [--principal-point X,Y]
//                   [--method grouping|sphere] [--min-length PX] [--json]
//                   [--overlay OUT.png] [--jobs N] [--no-exif] [--same-camera] [--demo]
//                   [--detector lsd|edlines] [--no-refine] [--max-working-pixels N]
//                   [--calibration FILE [--fisheye] | --distortion K | --no-distortion]
//
// Segments come from OpenCV's LSD (or EDLines) on the image, refitted on its
// gradient with a covariance each (line_refit.hpp), or from --segments. Without
// --principal-distance it is estimated from the vanishing points
// (self_calibration.hpp), fused with the EXIF focal length of the image as a
// prior (legoland/exif.hpp; --no-exif ignores it). A folder means the images in it. Several
// images: one JSON object per line (JSON Lines) with --json, in the order given, estimated
// --jobs at a time, with a progress line per image on stderr as each one ends. Each image
// estimates its own c unless --same-camera says they share one. The JSON object is
// legoland::estimate_record's (legoland/image_record.hpp), which Python returns too.
// Exit codes: 0 every estimate found, 1 some image has no estimate (its
// status on stderr), 2 bad usage or unreadable input (a one-line reason).

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/videoio.hpp>
#include <rotkit/constants.hpp>
#include <rotkit/legoland.hpp>
#include <rotkit/legoland/opencv.hpp>

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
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

#include <rotkit/legoland/demo_scene.hpp>
#include <rotkit/legoland/exif.hpp>
#include <rotkit/legoland/image_record.hpp>
#include <rotkit/legoland/segments_file.hpp>

namespace {

using namespace rotkit::legoland;
using json = nlohmann::json;
using rotkit::kDegree;
constexpr int kMaxSide = kMaxImageSide;  // pixels, for --size and images
const char* const kProgram = "rotkit-legoland";

/// Bad usage or unreadable input: exit 2 with this reason.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The command line, parsed and checked once.
struct Settings {
  std::vector<std::string> images;
  std::string segments_path, overlay;
  std::string upright;  // --upright OUT: the upright picture
  UprightMode upright_mode = UprightMode::vertical;
  UprightCrop upright_crop = UprightCrop::whole;
  std::optional<ImageSize> size;
  std::optional<Eigen::Vector2d> principal_point;
  std::optional<double> principal_distance;
  Method method = Method::grouping;
  DetectorOptions detector;  // --detector, --min-length, --no-refine
  unsigned jobs = 1;       // images estimated at once
  bool json = false, demo = false;
  bool exif = true;  // use the images' EXIF focal length as a prior of c
  bool same_camera = false;  // one c for all images (else each image its own)
  std::optional<CameraCalibration> calibration;  // --calibration: segments undistorted, K's c and principal point
  std::optional<double> distortion;              // --distortion K (κ given)
  bool estimate_distortion = true;               // false: --no-distortion (a pinhole)
  std::optional<rotkit::legoland::Gravity> gravity;  // --gravity: the vertical in the camera frame
  std::string sequence;                              // --sequence VIDEO|FOLDER: track through its frames
  std::string imu;                                   // --imu FILE: per-frame gyro and gravity
};

/// The options that are checked or parsed before they become Settings, as
/// CLI11 reads them (it fills the plain fields of Settings directly).
struct OptionText {
  std::string size, principal_point, method = "grouping", detector = "lsd";
  bool no_refine = false;
  bool join = false;
  double principal_distance = 0;
  bool principal_distance_given = false;
  std::string calibration;
  bool fisheye = false;
  double distortion = 0;
  bool distortion_given = false, no_distortion = false;
  std::string gravity;
  std::string upright_mode = "vertical", upright_crop = "whole";
  unsigned jobs = 0;
  bool jobs_given = false;  // else every core
};

struct Result {
  CameraEstimate camera;
  double estimation_ms = 0;
};

/// One input (an image and/or segments: what its record says of it) and
/// what the run found.
struct Job : ImageInput {
  cv::Mat image;                        // empty for segments without an image
  std::optional<JointDistance> shared;  // the c the run's images share (--same-camera)
  std::optional<Result> alone;          // its estimate with its own c (first pass)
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
  if (!rotkit::legoland::segments_file::number(rotkit::legoland::segments_file::trim(text), v) || !std::isfinite(v)) {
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

/// --gravity GX,GY,GZ[,SIGMA_DEG]: a non-zero vector, σ 1° by default.
rotkit::legoland::Gravity parse_gravity(const std::string& text) {
  std::vector<double> v;
  for (const std::string& field : rotkit::legoland::segments_file::detail::split(text)) {
    v.push_back(parse_number(field, "--gravity component"));
  }
  if (v.size() != 3 && v.size() != 4) throw UsageError("--gravity '" + text + "' is not GX,GY,GZ or GX,GY,GZ,SIGMA_DEG");
  rotkit::legoland::Gravity g{Eigen::Vector3d(v[0], v[1], v[2]), v.size() == 4 ? v[3] : 1.0};
  if (!(g.direction.norm() > 0)) throw UsageError("--gravity '" + text + "' is the zero vector: it has no direction");
  if (!(g.sigma_deg > 0)) throw UsageError("--gravity's SIGMA_DEG must be positive, got '" + text + "'");
  return g;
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

/// Bad input a library function refused, as a usage error: its reason
/// without the function's name.
UsageError usage_error(const rotkit::invalid_input& e, const std::string& where) {
  const std::string what = e.what(), prefix = where + ": ";
  return UsageError(what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what);
}

/// Whether the run draws on the pictures (--overlay, --upright): then they
/// are decoded whole and kept until the job is done.
bool needs_picture(const Settings& settings) { return !settings.overlay.empty() || !settings.upright.empty(); }

/// The job's image as every rotkit program decodes it (decode_into: a
/// large JPEG at the size detection needs, unless `whole`), the codecs' own
/// complaints silenced.
DecodedImage load_image(Job& job, const DetectorOptions& detector, bool whole) {
  check_readable_file(job.name, "image");
  try {
    const std::lock_guard<std::mutex> lock(stderr_mutex);
    const QuietStderr quiet;
    return decode_into(job, detector, whole);
  } catch (const rotkit::invalid_input& e) {
    throw usage_error(e, "legoland::read_image");
  }
}

/// With --calibration, the job's segments undistorted onto the
/// calibration's pinhole camera, points and covariances.
void undistort(Job& job, const Settings& settings) {
  if (settings.calibration) undistort_into(job, *settings.calibration);
}

void read_segments(const std::string& path, Job& job) {
  check_readable_file(path, "segments file");
  std::ifstream in(path);
  rotkit::legoland::segments_file::Contents contents;
  try {
    contents = rotkit::legoland::segments_file::parse(in, kMaxSegments);
  } catch (const rotkit::legoland::segments_file::ParseError& e) {
    throw UsageError("segments file '" + path + "', " + e.what());
  }
  if (contents.read == 0) throw UsageError("segments file '" + path + "' holds no segments");
  // (asked before the segments move out: capped() compares their count with the file's)
  if (contents.capped()) {
    job.notes.push_back("kept the " + std::to_string(kMaxSegments) + " longest of " + std::to_string(contents.read) +
                        " segments");
  }
  job.segments = std::move(contents.segments);
  job.segments_read = contents.read;
  job.segments_source = "file";
}

Result estimate(const Job& job, const Settings& settings) {
  Result result;
  std::optional<ImageSize> size;
  if (job.width > 0) size = ImageSize{job.width, job.height};
  const auto t0 = std::chrono::steady_clock::now();
  CameraPrior given;
  given.principal_point = settings.principal_point;
  given.principal_distance = settings.principal_distance;
  given.distortion = settings.distortion;
  given.estimate_distortion = settings.estimate_distortion && !settings.calibration;
  given.gravity = settings.gravity;
  CameraPrior prior = prior_with_exif(job, given);
  if (job.shared && !settings.principal_distance) {
    // the c of the run's camera, from all its images, with that c's uncertainty
    prior.principal_distance = job.shared->value;
    prior.principal_distance_sigma = job.shared->sigma;
    result.camera = estimate_camera(job.segments, size, prior, settings.method);
    result.camera.principal_distance_source = DistanceSource::vanishing_points;
    result.camera.principal_distance_note = "shared by the " + std::to_string(job.shared->used) +
                                            " images of the run (--same-camera) whose vanishing points gave c";
  } else {
    result.camera = estimate_camera(job.segments, size, prior, settings.method);
  }
  result.estimation_ms = milliseconds_since(t0);
  return result;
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

/// The summary's distortion line: the calibration's, or κ with its source.
std::string distortion_text(const Job& job, const CameraEstimate& camera) {
  if (job.undistorted) return "undone by the calibration";
  char buffer[256];
  switch (camera.distortion_source) {
    case DistortionSource::given:
      std::snprintf(buffer, sizeof buffer, "kappa %.4f, given", camera.io.distortion);
      break;
    case DistortionSource::estimated:
      if (!camera.distortion.estimated) {
        std::snprintf(buffer, sizeof buffer, "none assumed: %s", camera.distortion.message.c_str());
      } else if (camera.distortion.significant) {
        std::snprintf(buffer, sizeof buffer, "kappa %.4f ± %.4f, estimated from the lines", camera.io.distortion,
                      camera.distortion_sigma);
      } else if (std::isfinite(camera.distortion.evidence_z)) {
        std::snprintf(buffer, sizeof buffer, "none: kappa %.4f ± %.4f from the lines, but their evidence is against it (z %.2f)",
                      camera.distortion.value, camera.distortion_sigma, camera.distortion.evidence_z);
      } else {
        std::snprintf(buffer, sizeof buffer, "none: kappa %.4f ± %.4f from the lines is not significant",
                      camera.distortion.value, camera.distortion_sigma);
      }
      break;
    case DistortionSource::none:
      std::snprintf(buffer, sizeof buffer, "none (a pinhole camera)");
      break;
  }
  return buffer;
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
  if (e.has_rotation()) {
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
    for (std::size_t k = 0; k < e.alternatives.size(); ++k) {
      const Alternative& a = e.alternatives[k];
      const Eigen::Matrix3d m = a.rotation.as_matrix();
      const Eigen::Vector3d s = a.covariance.diagonal().cwiseMax(0).cwiseSqrt() / kDegree;
      out.printf("  alternative %zu       [% .6f % .6f % .6f]   NFA 10^%.1f, 10^%.2f as probable as the best,\n", k + 1,
                 m(0, 0), m(0, 1), m(0, 2), a.log10_nfa, a.log10_ratio);
      out.printf("                      [% .6f % .6f % .6f]   %d / %d / %d segments, 1σ %.3f° %.3f° %.3f°\n", m(1, 0),
                 m(1, 1), m(1, 2), a.support[0], a.support[1], a.support[2], s.x(), s.y(), s.z());
      out.printf("                      [% .6f % .6f % .6f]\n", m(2, 0), m(2, 1), m(2, 2));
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
  out.printf("  distortion          %s\n", distortion_text(job, r.camera).c_str());
  if (r.camera.gravity) {
    const rotkit::legoland::GravityFit& g = *r.camera.gravity;
    out.printf("  gravity             column %d, %.2f deg from it, chi2 %.2f: %s\n", g.column + 1, g.angle_deg, g.chi2,
               g.applied ? "fused" : "not used (beyond 13.8, the 99.9 % quantile)");
  }
  if (job.focal) {
    out.printf("  EXIF prior          %.1f px (%s), σ %.0f %%\n", job.focal->principal_distance, job.focal->tag.c_str(),
               100 * rotkit::legoland::exif::kRelativeSigma);
  }
  if (e.has_rotation() && job.width > 0) {
    const Horizon h = horizon(e, r.camera.io, job.width, r.camera.principal_distance_sigma);
    out.printf("  horizon             y = %.1f and %.1f px at the left and right edges (1σ %.1f and %.1f px)\n",
               line_height(h.line, 0), line_height(h.line, job.width - 1), h.sigma[0], h.sigma[1]);
  }
  const auto counts = label_counts(e, job.segments.size());
  out.printf("  segments            direction 1: %d, direction 2: %d, direction 3: %d, background: %d\n", counts[1],
              counts[2], counts[3], counts[0]);
  out.printf("  timings             ");
  if (job.decode_ms > 0) out.printf("decode %.1f ms, ", job.decode_ms);  // an image file was decoded
  out.printf("detection %.1f ms, estimation %.1f ms\n", job.detection_ms, r.estimation_ms);
  return out.s;
}

std::string overlay_path(const std::string& overlay, const std::string& name, bool several) {
  if (!several) return overlay;
  const std::filesystem::path p(overlay);
  const std::string stem = std::filesystem::path(name).stem().string();
  return (p.parent_path() / (p.stem().string() + "-" + stem + p.extension().string())).string();
}

void write_overlay(const std::string& path, const Job& job, const Result& r) {
  // (with --calibration, job.image is the undistorted picture, as its segments are: load)
  cv::Mat canvas = job.image.empty() ? cv::Mat(job.height, job.width, CV_8UC3, cv::Scalar(255, 255, 255))
                                     : job.image.clone();
  OverlayOptions options;
  options.principal_distance_sigma = r.camera.principal_distance_sigma;
  options.caption = overlay_caption(r.camera, job.width);
  if (r.camera.atlanta.has_rotation()) options.drawn_horizon = r.camera.atlanta.horizon;  // the JSON's and the caption's
  // with a κ found or given: drawn on the undistorted picture, where the
  // vanishing points and the horizon are, with the segments undistorted
  InteriorOrientation pinhole = r.camera.io;
  pinhole.distortion = 0;
  const bool bent = r.camera.io.distortion != 0;
  if (bent && !job.image.empty()) canvas = undistort_image(canvas, r.camera.io);
  draw_overlay(canvas, bent ? undistort_segments(job.segments, r.camera.io) : job.segments, r.camera.estimate, pinhole,
               options);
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
  if (settings.calibration) {
    throw UsageError("the demo renders its own pinhole camera: --calibration goes with an image or --segments");
  }
  const rotkit::legoland::demo::DemoScene scene = rotkit::legoland::demo::render_demo_scene();
  Job job;
  job.name = "demo";
  job.image = scene.image;
  job.width = scene.image.cols;
  job.height = scene.image.rows;
  detect_into(job, job.image, settings.detector);
  const Result r = estimate(job, settings);
  const bool ok = r.camera.estimate.ok();
  const double error = ok ? rotkit::FiniteGroup<double>::octahedral().distance(r.camera.estimate.rotation, scene.rotation) / kDegree
                          : 180.0;
  const double c_error = 100 * (r.camera.io.principal_distance / scene.io.principal_distance - 1);
  if (settings.json) {
    json out = estimate_record(job, r.camera, settings.method, r.estimation_ms);
    out["truth"] = {{"rotation", rotkit::legoland::detail::matrix_json(scene.rotation.as_matrix())},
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
    undistort(job, settings);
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

/// What --upright made of a job: the JSON's `upright` (null when none was
/// written), the picture's path, or the note that says why there is none.
struct UprightOutcome {
  json record = nullptr;
  std::string path, note;
};

/// The upright picture of a job (upright_image; with --calibration of the
/// undistorted picture), when the run asks for one and the estimate is ok.
UprightOutcome write_upright(const Job& job, const Result& r, const Settings& settings, bool several) {
  UprightOutcome out;
  if (settings.upright.empty()) return out;
  const ManhattanEstimate& e = r.camera.estimate;
  if (!e.ok()) {
    out.note = std::string("no upright picture: the estimate is ") + to_string(e.status) +
               ", so no frame says which way is up";
    return out;
  }
  const Upright geometry = upright_homography(e.rotation, r.camera.io, ImageSize{job.width, job.height},
                                              settings.upright_mode, settings.upright_crop);
  out.path = overlay_path(settings.upright, job.name, several);
  bool written = false;
  try {
    // undistorted with --calibration (load), and here by the κ found
    written = cv::imwrite(out.path, upright_image(undistort_image(job.image, r.camera.io), geometry));
  } catch (const cv::Exception& ex) {
    throw UsageError("cannot write the upright picture '" + out.path + "': " + ex.msg);
  }
  if (!written) throw UsageError("cannot write the upright picture '" + out.path + "'");
  json h = json::array();
  for (int i = 0; i < 3; ++i) h.push_back({geometry.homography(i, 0), geometry.homography(i, 1), geometry.homography(i, 2)});
  out.record = {{"mode", to_string(geometry.mode)},
                {"crop", to_string(geometry.crop)},
                {"homography", h},
                {"size", {geometry.size.width, geometry.size.height}},
                {"path", out.path}};
  return out;
}

/// Loads the image of a job and its segments (detected, or from the file).
void load(Job& job, const Settings& settings) {
  // the whole picture for an overlay or an upright picture; else what detection needs
  const DecodedImage decoded = load_image(job, settings.detector, needs_picture(settings));
  // drawn on with undistorted segments: the undistorted picture (once, for the overlay and the upright picture)
  job.image = settings.calibration && needs_picture(settings) ? undistort_image(decoded.image, *settings.calibration)
                                                              : decoded.image;
  if (settings.exif) read_exif(job, job.name);
  if (settings.size && (settings.size->width != job.width || settings.size->height != job.height)) {
    throw UsageError("--size " + std::to_string(settings.size->width) + "x" + std::to_string(settings.size->height) +
                     " differs from the image's " + std::to_string(job.width) + "x" + std::to_string(job.height));
  }
  if (!settings.segments_path.empty()) {
    read_segments(settings.segments_path, job);
  } else {
    detect_into(job, decoded.image, settings.detector, decoded.reduction);  // the picture as the lens saw it
  }
  undistort(job, settings);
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
      const bool loaded = job.width > 0 && (!job.image.empty() || !needs_picture(settings));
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
                  to_string(r.camera.estimate.status), job.segments.size(), job.decode_ms + job.detection_ms + r.estimation_ms);
      o.progress = line.s;
    }
    const UprightOutcome upright = write_upright(job, r, settings, several);
    if (settings.json) {
      json record = estimate_record(job, r.camera, settings.method, r.estimation_ms);
      if (!settings.upright.empty()) {
        record["upright"] = upright.record;
        if (!upright.note.empty()) record["notes"].push_back(upright.note);
      }
      o.out = record.dump() + "\n";
    } else {
      o.out = summary(job, r, settings);
      if (!settings.upright.empty()) {
        o.out += "  upright             " + (upright.note.empty() ? "written to " + upright.path : upright.note) + "\n";
      }
    }
    if (!settings.overlay.empty()) {
      const std::string path = overlay_path(settings.overlay, job.name, several);
      write_overlay(path, job, r);
      if (several) o.progress += (o.progress.empty() ? "" : "\n") + std::string(kProgram) + ": overlay of " + job.name + " written to " + path;
    }
    if (!r.camera.estimate.has_rotation()) {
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

/// The first pass of a run whose images share a camera (--same-camera, and
/// only then: equal EXIF fields do not prove one camera and lens setting,
/// and an image's result must not depend on the others on the command
/// line): each image's c from its own vanishing points, then one c from all
/// of them (joint_principal_distance), which the second pass uses for each
/// image. Unreadable images are left for the second pass to report.
void share_principal_distances(std::vector<Job>& jobs, const Settings& settings) {
  if (!settings.same_camera || settings.principal_distance || jobs.size() < 2 || settings.images.empty()) return;
  std::vector<std::optional<DistancePrior>> found(jobs.size());
  parallel_for(jobs.size(), settings.jobs, [&](std::size_t n) {
    Job& job = jobs[n];
    try {
      load(job, settings);
    } catch (const UsageError&) {
      return;
    }
    if (!needs_picture(settings)) job.image.release();  // the second pass needs only the segments
    job.alone = estimate(job, settings);
    const Result& r = *job.alone;
    if (r.camera.principal_distance_source == DistanceSource::vanishing_points ||
        r.camera.principal_distance_source == DistanceSource::exif_and_vanishing_points) {
      found[n] = DistancePrior{r.camera.io.principal_distance, r.camera.principal_distance_sigma};
    }
  });
  std::vector<DistancePrior> distances;
  for (const std::optional<DistancePrior>& d : found) {
    if (d) distances.push_back(*d);
  }
  if (distances.size() < 2) return;
  const JointDistance shared = joint_principal_distance(distances);
  for (Job& job : jobs) job.shared = shared;
}

std::vector<std::string> expand_folders(const std::vector<std::string>& inputs);

/// --imu FILE: per line `frame, gx, gy, gz, ax, ay, az[, gyro_sigma_deg,
/// gravity_sigma_deg]` (frame 0-based; the gyro's rotation vector since the
/// previous frame in radians, the camera's own turn as integrating its
/// rates gives it; the gravity direction; either triple may be left empty;
/// σ defaults 0.05° per frame and 1°), `#` comments and a header line.
std::map<int, rotkit::legoland::FramePrior> read_imu(const std::string& path) {
  check_readable_file(path, "--imu file");
  std::ifstream in(path);
  std::map<int, rotkit::legoland::FramePrior> priors;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string trimmed = rotkit::legoland::segments_file::trim(line.substr(0, line.find('#')));
    if (trimmed.empty()) continue;
    const std::vector<std::string> fields = rotkit::legoland::segments_file::detail::split(trimmed);
    const std::string where = "--imu file '" + path + "', line " + std::to_string(number);
    double frame = 0;
    if (!rotkit::legoland::segments_file::number(fields[0], frame)) {
      if (number == 1 && priors.empty()) continue;  // a header
      throw UsageError(where + ": the frame '" + fields[0] + "' is not a number");
    }
    if (fields.size() != 7 && fields.size() != 9) {
      throw UsageError(where + ": needs frame, gx, gy, gz, ax, ay, az[, gyro_sigma_deg, gravity_sigma_deg], got " +
                       std::to_string(fields.size()) + " fields");
    }
    if (frame != std::floor(frame) || frame < 0) throw UsageError(where + ": the frame must be a whole number ≥ 0");
    auto triple = [&](std::size_t first, const char* what) -> std::optional<Eigen::Vector3d> {
      if (fields[first].empty() && fields[first + 1].empty() && fields[first + 2].empty()) return std::nullopt;
      Eigen::Vector3d v;
      for (int k = 0; k < 3; ++k) v(k) = parse_number(fields[first + std::size_t(k)], where + ": " + what);
      return v;
    };
    const double gyro_sigma = fields.size() == 9 && !fields[7].empty() ? parse_number(fields[7], where + ": gyro_sigma_deg") : 0.05;
    const double gravity_sigma = fields.size() == 9 && !fields[8].empty() ? parse_number(fields[8], where + ": gravity_sigma_deg") : 1.0;
    if (!(gyro_sigma > 0) || !(gravity_sigma > 0)) throw UsageError(where + ": the σ must be positive");
    // filled in place (a line for a frame already given replaces it)
    rotkit::legoland::FramePrior& prior = priors[int(frame)];
    prior.gyro.reset();
    prior.gyro_covariance.setZero();
    prior.gravity.reset();
    if (const auto gyro = triple(1, "the gyro's rotation vector")) {
      prior.gyro = rotkit::Rotationd::from_rotation_vector(*gyro);
      const double sigma = gyro_sigma * rotkit::kDegree;
      prior.gyro_covariance = sigma * sigma * Eigen::Matrix3d::Identity();
    }
    if (const auto gravity = triple(4, "the gravity vector")) {
      if (!(gravity->norm() > 0)) throw UsageError(where + ": the gravity vector is zero");
      prior.gravity = rotkit::legoland::Gravity{*gravity, gravity_sigma};
    }
  }
  return priors;
}

/// The frames of --sequence: the images of a folder in name order, or the
/// frames of a video file OpenCV reads.
class FrameSource {
 public:
  explicit FrameSource(const std::string& path) : path_(path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw UsageError("--sequence '" + path + "' does not exist");
    if (std::filesystem::is_directory(path, ec)) {
      files_ = expand_folders({path});
    } else {
      {
        // FFmpeg, else OpenCV's own MJPEG reader; not every backend OpenCV
        // has (GStreamer's plugins probe USB devices for a file and leak
        // doing so). Those that cannot read it say so on stderr, line after
        // line: the one reason below is the user's.
        const cv::utils::logging::LogLevel level = cv::utils::logging::getLogLevel();
        cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
        for (const int backend : {int(cv::CAP_FFMPEG), int(cv::CAP_OPENCV_MJPEG)}) {
          if (video_.open(path, backend)) break;
        }
        cv::utils::logging::setLogLevel(level);
      }
      if (!video_.isOpened()) {
        throw UsageError("--sequence '" + path + "' is neither a folder nor a video FFmpeg (OpenCV's videoio) can read");
      }
    }
  }
  /// The next frame into `job` (its name, image and size); false at the end.
  bool next(Job& job, const Settings& settings) {
    if (video_.isOpened()) {
      cv::Mat frame;
      if (!video_.read(frame) || frame.empty()) return false;
      job.name = path_ + "#" + std::to_string(index_++);
      job.width = frame.cols;
      job.height = frame.rows;
      job.image = frame;
      detect_into(job, frame, settings.detector);
      undistort(job, settings);
      return true;
    }
    if (index_ >= files_.size()) return false;
    job.name = files_[index_++];
    load(job, settings);
    return true;
  }

 private:
  std::string path_;
  std::vector<std::string> files_;
  cv::VideoCapture video_;
  std::size_t index_ = 0;
};

/// --sequence: the camera of the first frame (its c and κ found as for one
/// image, or given), the frames tracked through (tracker.hpp), one record
/// per frame: the single-image record of the frame with the track's
/// rotation, covariance, labels and vanishing points (the first frame's
/// columns), `frame`, and `track`.
int run_sequence(const Settings& settings) {
  if (!settings.images.empty() || !settings.segments_path.empty()) {
    throw UsageError("--sequence takes its frames from its video or folder: give no IMAGE and no --segments");
  }
  if (!settings.overlay.empty() || !settings.upright.empty()) {
    throw UsageError("--overlay and --upright do not go with --sequence (yet)");
  }
  const std::map<int, FramePrior> imu = settings.imu.empty() ? std::map<int, FramePrior>() : read_imu(settings.imu);
  FrameSource source(settings.sequence);
  TrackerOptions options;
  options.estimator.method = settings.method;
  Tracker tracker(options);
  std::optional<CameraEstimate> camera;
  int frame = 0, with_rotation = 0;
  for (Job job; source.next(job, settings); ++frame, job = Job()) {
    const auto t0 = std::chrono::steady_clock::now();
    if (!camera) camera = estimate(job, settings).camera;  // the camera's interior orientation, once
    const auto found = imu.find(frame);
    FramePrior prior = found != imu.end() ? found->second : FramePrior();
    if (!prior.gravity && settings.gravity) prior.gravity = settings.gravity;
    const TrackedEstimate t = tracker.track(job.segments, camera->io, prior);
    const double ms = milliseconds_since(t0);
    CameraEstimate c = *camera;
    c.estimate = t.frame;
    c.atlanta = AtlantaEstimate();
    c.gravity = t.gravity;
    if (t.has_rotation()) {
      c.estimate.rotation = t.rotation;
      c.estimate.covariance = t.covariance;
      c.estimate.labels = t.labels;
      c.estimate.vanishing_points = vanishing_points_of(t.rotation, c.io);
      ++with_rotation;
    }
    const Eigen::Vector3d rate = t.rate / rotkit::kDegree;
    if (settings.json) {
      json record = estimate_record(job, c, settings.method, ms);
      record["frame"] = frame;
      record["track"] = {{"status", to_string(t.status)},
                         {"message", t.message},
                         {"chi2", std::isfinite(t.chi2) ? json(t.chi2) : json(nullptr)},
                         {"frame_status", to_string(t.frame.status)},
                         {"predicted_in_a_row", t.predicted_in_a_row},
                         {"rate_deg", {rate.x(), rate.y(), rate.z()}}};
      std::printf("%s\n", record.dump().c_str());
    } else {
      const Eigen::Vector3d angles = t.rotation.as_rotation_vector() / rotkit::kDegree;
      const double sigma = std::sqrt(std::max(0.0, t.covariance.trace() / 3)) / rotkit::kDegree;
      std::printf("frame %d  %-10s rotation vector [% .4f % .4f % .4f] deg  sigma %.3f deg  %zu segments  %.1f ms\n",
                  frame, to_string(t.status), angles.x(), angles.y(), angles.z(), t.has_rotation() ? sigma : NAN,
                  job.segments.size(), job.detection_ms + ms);
    }
    std::fflush(stdout);
  }
  if (frame == 0) throw UsageError("--sequence '" + settings.sequence + "' has no frames");
  if (with_rotation == 0) {
    std::fprintf(stderr, "%s: no frame of %s gave an estimate\n", kProgram, settings.sequence.c_str());
    return 1;
  }
  return 0;
}

int run(const Settings& settings) {
  if (!settings.sequence.empty()) return run_sequence(settings);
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

/// The inputs with each folder replaced by the image files in it (by name:
/// the suffixes OpenCV decodes), sorted; a folder without images is an error.
std::vector<std::string> expand_folders(const std::vector<std::string>& inputs) {
  static const char* const suffixes[] = {".jpg", ".jpeg", ".png", ".tif", ".tiff", ".bmp", ".ppm", ".pgm", ".webp"};
  std::vector<std::string> out;
  for (const std::string& input : inputs) {
    std::error_code ec;
    if (!std::filesystem::is_directory(input, ec)) {
      out.push_back(input);
      continue;
    }
    std::vector<std::string> images;
    for (const auto& entry : std::filesystem::directory_iterator(input, ec)) {
      std::string suffix = entry.path().extension().string();
      std::transform(suffix.begin(), suffix.end(), suffix.begin(), [](unsigned char c) { return char(std::tolower(c)); });
      const bool image = std::find(std::begin(suffixes), std::end(suffixes), suffix) != std::end(suffixes);
      if (image && entry.is_regular_file(ec)) images.push_back(entry.path().string());
    }
    if (ec) throw UsageError("folder '" + input + "' cannot be read: " + ec.message());
    if (images.empty()) throw UsageError("folder '" + input + "' holds no image files");
    std::sort(images.begin(), images.end());
    out.insert(out.end(), images.begin(), images.end());
  }
  return out;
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
  s.detector.join = text.join;
  if (s.detector.join && !s.detector.refine) throw UsageError("--join needs the refit (it joins refitted pieces): drop --no-refine");
  try {
    s.method = method_from_string(text.method);
  } catch (const rotkit::invalid_input&) {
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
  if (!text.gravity.empty()) s.gravity = parse_gravity(text.gravity);
  s.images = expand_folders(s.images);
  if (!s.segments_path.empty() && s.images.size() > 1) {
    throw UsageError("--segments goes with at most one image (it replaces that image's detected segments)");
  }
  if (text.fisheye && text.calibration.empty()) throw UsageError("--fisheye says which model --calibration FILE is in");
  try {
    s.upright_mode = upright_mode_from_string(text.upright_mode);
  } catch (const rotkit::invalid_input& e) {
    throw usage_error(e, "legoland::upright_mode_from_string");
  }
  try {
    s.upright_crop = upright_crop_from_string(text.upright_crop);
  } catch (const rotkit::invalid_input& e) {
    throw usage_error(e, "legoland::upright_crop_from_string");
  }
  if (!s.upright.empty() && s.images.empty()) throw UsageError("--upright needs an image (it turns the picture)");
  if (text.distortion_given && text.no_distortion) throw UsageError("--distortion K and --no-distortion contradict");
  if (text.distortion_given) {
    if (!(std::abs(text.distortion) < rotkit::legoland::kMaxDistortion)) {
      throw UsageError("--distortion must be a finite κ with |κ| < 1 (the division model over the half-diagonal)");
    }
    s.distortion = text.distortion;
  }
  s.estimate_distortion = !text.no_distortion;
  if (!text.calibration.empty()) {
    if (text.distortion_given || text.no_distortion) {
      throw UsageError("--calibration gives the lens's distortion: drop --distortion and --no-distortion");
    }
    if (s.principal_distance || s.principal_point) {
      throw UsageError("--calibration gives the principal distance and point: drop --principal-distance and "
                       "--principal-point");
    }
    if (s.same_camera) throw UsageError("--calibration gives the principal distance: drop --same-camera");
    try {
      s.calibration = read_calibration(text.calibration, text.fisheye);
    } catch (const rotkit::invalid_input& e) {
      throw usage_error(e, "legoland::read_calibration");
    }
    const CameraPrior prior = calibrated_prior(CameraPrior(), *s.calibration, "--calibration");
    s.principal_point = prior.principal_point;
    s.principal_distance = prior.principal_distance;
  }
  if (text.jobs_given && text.jobs < 1) throw UsageError("--jobs must be at least 1");
  s.jobs = text.jobs_given ? text.jobs : std::max(1u, std::thread::hardware_concurrency());

}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"rotkit-legoland: a camera's rotation from the straight lines of one image of a Manhattan scene.\n"
               "Without IMAGE and --segments it runs --demo. Exit codes: 0 estimate found, 1 no estimate,\n"
               "2 bad usage or unreadable input."};
  Settings settings;
  OptionText text;
  app.add_option("IMAGE", settings.images,
                 "image file(s) or folder(s) of images; several give JSON Lines with --json");
  app.add_option("--segments", settings.segments_path, "read segments x1,y1,x2,y2 per line instead of detecting them");
  app.add_option("--size", text.size,
                 "image size WxH; with --segments and no image, needed for the default principal point or --overlay");
  auto* c_option = app.add_option("--principal-distance", text.principal_distance,
                                  "principal distance in pixels (default: estimated from the vanishing points)");
  app.add_option("--principal-point", text.principal_point, "principal point X,Y in pixels (default: image centre)");
  app.add_option("--calibration", text.calibration,
                 "OpenCV's calibration of the camera (YAML, JSON or XML with camera_matrix and "
                 "distortion_coefficients): segments undistorted, c and the principal point from it");
  app.add_flag("--fisheye", text.fisheye, "the --calibration is cv::fisheye's model (4 coefficients)");
  auto* distortion_option =
      app.add_option("--distortion", text.distortion,
                     "the lens's radial distortion: kappa of the division model over the image's half-diagonal "
                     "(negative: barrel; default: estimated from the lines, applied when significant)");
  app.add_flag("--no-distortion", text.no_distortion, "a pinhole camera: no distortion estimated (kappa = 0)");
  app.add_option("--sequence", settings.sequence,
                 "VIDEO|FOLDER: track the camera through the frames of a video file or the images of a folder "
                 "(name order), one record per frame (JSON Lines with --json), the first frame's columns kept");
  app.add_option("--imu", settings.imu,
                 "with --sequence, a CSV of frame, gx, gy, gz (the gyro's rotation vector since the last frame, rad), "
                 "ax, ay, az (gravity)[, gyro_sigma_deg, gravity_sigma_deg]");
  app.add_option("--gravity", text.gravity,
                 "GX,GY,GZ[,SIGMA_DEG]: the vertical in the camera frame (x right, y down, z forward; either sign), "
                 "as a phone's accelerometer gives it, with its sigma in degrees (default 1); fused with the estimate");
  app.add_option("--method", text.method, "grouping (default) or sphere");
  app.add_option("--min-length", settings.detector.min_length, "the detector's minimum segment length in pixels (default 20)");
  app.add_option("--detector", text.detector, "lsd (default) or edlines");
  app.add_option("--max-working-pixels", settings.detector.max_working_pixels,
                 "detect on the image reduced to at most this many pixels (default 1000000); segments are reported in "
                 "the image's own pixels");
  app.add_flag("--no-refine", text.no_refine,
               "take the detector's segments as they are (default: refit each on the image gradient, with its own "
               "covariance)");
  app.add_flag("--join", text.join,
               "join collinear refitted pieces of one edge into one line and drop bending chains (default: off)");
  app.add_flag("--json", settings.json, "print one JSON object per input");
  app.add_option("--overlay", settings.overlay,
                 "write a picture of the estimate (PNG); with several images OUT-NAME.png for each image NAME, "
                 "each named on stderr");
  app.add_option("--upright", settings.upright,
                 "write the upright picture (verticals vertical, the horizon level); with several images "
                 "OUT-NAME.ext for each image NAME");
  app.add_option("--upright-mode", text.upright_mode,
                 "vertical (default: the keystone correction) or level (the horizon levelled by a roll only)");
  app.add_option("--upright-crop", text.upright_crop,
                 "whole (default: all of the picture) or valid (the largest rectangle of picture pixels)");
  auto* jobs_option = app.add_option("--jobs", text.jobs,
                                     "images estimated at once, at least 1 (default: every core); results stay in "
                                     "input order");
  app.add_flag("--demo", settings.demo, "run the built-in synthetic scene and check the error");
  bool no_exif = false;
  app.add_flag("--no-exif", no_exif, "ignore the images' EXIF focal length (a prior of the principal distance)");
  app.add_flag("--same-camera", settings.same_camera,
               "the images share one camera: one principal distance from all of them (without it each image "
               "estimates its own)");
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
    text.distortion_given = distortion_option->count() > 0;
    text.jobs_given = jobs_option->count() > 0;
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
