// rotkit-yud-eval: both legoland methods on the York Urban Database (Denis,
// Elder & Estrada, ECCV 2008), on (a) the hand-labelled segments and (b) LSD
// segments of the images; prints a Markdown table. The dataset is read from
// the path given (the layout of shared/datasets/yud-train: camera.txt,
// index.csv, images/NAME.jpg, gt/NAME_R.txt, gt/NAME_segments.csv).
//
// Metrics: rotation error modulo the octahedral group; success within 2°, 5°
// and 10°; AA@τ, the area under the recall curve of the per-axis
// vanishing-direction errors up to τ, divided by τ (a failed image counts
// 90° on every axis); mean estimation time per image after LSD; the horizon
// AUC: per image the largest vertical distance between the estimated and
// the true horizon at the image's left and right edges over the image
// height, and the area under its cumulative curve up to 0.25, over 0.25 (no
// estimate: an unbounded error).
//
// --self-calibrate estimates as rotkit-legoland does without
// --principal-distance (legoland::estimate_camera, with the dataset's
// principal point, or with --centre-principal-point the image centre, as
// the command line assumes without --principal-point), once without and once with
// the images' EXIF focal length as a prior, and adds c's error (every image,
// whatever the source of its c) and the sources.
//
// --video N needs no ground truth either: each image's central 448×336
// window seen by a camera turning 6° about a random axis over N frames
// (eased in and out; K ΔR(t) K⁻¹ warps), tracked (tracker.hpp) and, as the
// baseline, estimated frame by frame and relabelled to the previous frame;
// each frame against ΔR(t) R̄, R̄ the video's best fit (videos()).
//
// --turned-camera N needs no ground truth: each image's central 512×384
// window, and the same window of the image warped by K ΔR K⁻¹ (what a camera
// turned by ΔR sees: ΔR a random axis and an angle uniform in 1–3°, N turns
// per image, seeded), are estimated with the dataset's c; the turned
// estimate should be ΔR times the first. Per method: the median move
// (the angle of R_turned (ΔR R)⁻¹, modulo the octahedral group), its 90th
// percentile, the largest, and the confident flips: pairs both ok that move
// by more than 1° with a NEES of the difference (δᵀ (Σ₁ + ΔR Σ₀ ΔRᵀ)⁻¹ δ)
// above 16.3, χ²₃'s 99.9 % quantile.
//
// --lens K1,K2,... needs no ground truth either: each image's central
// 512×384 window, and the same window seen through a division-model lens
// of κ = K (over the window's half-diagonal: each pixel x looks at the
// undistorted position x0 + d / (1 + κ|d|²/r₀²) of the picture, d = x − x0),
// are estimated as rotkit-legoland does with the dataset's c and principal
// point and no distortion given (κ estimated from the lines). The camera's
// own distortion is in both windows, so the lens's κ is the difference of
// the two κ found. Per κ and method: that difference's median error and
// its median |error|/σ (0.67 when σ is honest), how often κ was applied,
// and how far the lens window's rotation is from the plain window's, with
// κ estimated and with --no-distortion.

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <rotkit/constants.hpp>
#include <rotkit/legoland.hpp>
#include <rotkit/legoland/opencv.hpp>
#include <rotkit/legoland/self_calibration.hpp>
#include <rotkit/means.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <rotkit/legoland/exif.hpp>

namespace {

using namespace rotkit::legoland;
using rotkit::kDegree;

struct Image {
  std::string name;
  Eigen::Matrix3d truth;
  std::vector<Segment> labelled;
  cv::Mat image;  // images/NAME.jpg, grey, read once
  std::optional<rotkit::legoland::exif::FocalPrior> focal;  // from its EXIF
};


[[noreturn]] void die(const std::string& why) {
  std::cerr << "rotkit-yud-eval: " << why << "\n";
  std::exit(2);
}

std::ifstream open(const std::string& path) {
  std::ifstream in(path);
  if (!in) die("cannot read " + path);
  return in;
}

InteriorOrientation read_camera(const std::string& root) {
  std::ifstream in = open(root + "/camera.txt");
  std::map<std::string, double> v;
  std::string key;
  double value;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    if (line.empty() || line[0] == '#') continue;
    if (s >> key >> value) v[key] = value;
  }
  if (!v.count("f_px") || !v.count("ppx") || !v.count("ppy")) die("camera.txt lacks f_px, ppx or ppy");
  return {Eigen::Vector2d(v["ppx"], v["ppy"]), v["f_px"]};
}

std::vector<Image> read_images(const std::string& root) {
  std::vector<Image> images;
  std::ifstream index = open(root + "/index.csv");
  std::string line;
  std::getline(index, line);  // header
  for (int number = 2; std::getline(index, line); ++number) {
    if (line.empty()) continue;
    std::istringstream s(line);
    std::string idx, name;
    std::getline(s, idx, ',');
    std::getline(s, name, ',');
    if (name.empty()) die("index.csv line " + std::to_string(number) + ": no image name in '" + line + "'");
    Image im;
    im.name = name;
    std::ifstream r = open(root + "/gt/" + name + "_R.txt");
    std::string row;
    int k = 0;
    while (k < 3 && std::getline(r, row)) {
      if (row.empty() || row[0] == '#') continue;
      std::istringstream rs(row);
      rs >> im.truth(k, 0) >> im.truth(k, 1) >> im.truth(k, 2);
      ++k;
    }
    if (k != 3) die("bad rotation in gt/" + name + "_R.txt");
    const std::string path = root + "/images/" + name + ".jpg";
    try {
      im.image = read_image(path);  // decoded as rotkit-legoland and Python decode it
    } catch (const rotkit::invalid_input& e) {
      die(e.what());
    }
    rotkit::legoland::exif::Camera camera = rotkit::legoland::exif::read(path);
    im.focal = rotkit::legoland::exif::principal_distance_prior(camera, im.image.cols, im.image.rows);
    std::ifstream segs = open(root + "/gt/" + name + "_segments.csv");
    std::getline(segs, row);  // header
    for (int number = 2; std::getline(segs, row); ++number) {
      if (row.empty()) continue;
      double x1, y1, x2, y2;
      char c1, c2, c3;
      std::istringstream ss(row);
      if (!(ss >> x1 >> c1 >> y1 >> c2 >> x2 >> c3 >> y2) || c1 != ',' || c2 != ',' || c3 != ',') {
        die("gt/" + name + "_segments.csv line " + std::to_string(number) + ": expected x1,y1,x2,y2, got '" + row +
            "'");
      }
      im.labelled.push_back({{x1, y1}, {x2, y2}});
    }
    images.push_back(im);
  }
  if (images.empty()) die("no images in " + root + "/index.csv");
  return images;
}

/// Per-axis errors (deg) of an estimate against the truth, after matching the
/// estimate's columns to the truth's through the octahedral group.
std::array<double, 3> axis_errors(const ManhattanEstimate& e, const Eigen::Matrix3d& truth) {
  if (!e.has_rotation()) return {{90.0, 90.0, 90.0}};
  const auto& o = rotkit::FiniteGroup<double>::octahedral();
  const rotkit::Rotationd t = rotkit::Rotationd::from_matrix(rotkit::orthonormalize<double>(truth).as_matrix());
  const auto red = o.reduce(t.inverse() * e.rotation);  // t⁻¹ e g closest to I
  const Eigen::Matrix3d aligned = (e.rotation * o.elements()[red.element]).as_matrix();
  std::array<double, 3> err{};
  for (int k = 0; k < 3; ++k) {
    const double c = std::min(1.0, std::abs(aligned.col(k).dot(truth.col(k).normalized())));
    err[std::size_t(k)] = std::acos(c) / kDegree;
  }
  return err;
}

/// NEES δᵀ Σ⁻¹ δ of the estimate's left error δ against the truth (matched
/// through the octahedral group): χ² with 3 degrees of freedom, median 2.37,
/// when the covariance is honest.
double normalized_error(const ManhattanEstimate& e, const rotkit::Rotationd& truth) {
  const auto& o = rotkit::FiniteGroup<double>::octahedral();
  const rotkit::Rotationd t = truth * o.elements()[o.reduce(e.rotation.inverse() * truth).element];  // ≈ e
  const Eigen::Vector3d d = (e.rotation * t.inverse()).as_rotation_vector();
  return d.dot(e.covariance.ldlt().solve(d));
}

double area_under_recall(std::vector<double> errors, double tau) {
  std::sort(errors.begin(), errors.end());
  // ∫₀^τ recall(e) de / τ with recall a step function
  double area = 0, previous = 0;
  const double n = double(errors.size());
  for (std::size_t i = 0; i < errors.size() && errors[i] < tau; ++i) {
    area += double(i) / n * (errors[i] - previous);
    previous = errors[i];
  }
  const double below = double(std::count_if(errors.begin(), errors.end(), [&](double e) { return e < tau; }));
  area += below / n * (tau - previous);
  return area / tau;
}

struct Row {
  std::string input, method;
  std::vector<double> errors, axes, nees;
  std::string worst_image;
  double worst_error = -1;
  int no_estimate = 0;
  int ok_beyond_3 = 0;          // status ok and more than 3° off: a confident wrong answer
  int ambiguous = 0;            // status ambiguous (scored by its best frame)
  int ambiguous_holding = 0;    // ... whose rotation or an alternative is within 2° of the truth
  double ms = 0;
  std::vector<double> c_errors;  // percent, of the images where c was estimated
  int c_not_estimated = 0, c_iterations = 0;
  bool self_calibrated = false, exif = false;
  std::map<std::string, int> c_sources;  // self-calibrated: how often each source of c
  std::vector<double> distortion_z;  // |κ̂| / σ_κ of each image (NaN where the lines do not tell κ)
  int distortion_significant = 0;     // images whose κ was applied
  std::vector<double> horizon_errors;    // per image, over the image height (not with --self-calibrate-from)
  std::vector<DistancePrior> c_found;    // self-calibrated: c and σ of the images whose c the VPs gave
  std::vector<double> c_z;               // self-calibrated: |c error| / σ_c where c was not assumed
};

/// How a camera's c shared by n of its images (joint_principal_distance of
/// their vanishing-point estimates) approaches the truth: over random
/// subsets of n, the median error and the median σ the joint estimate
/// claims, both in per cent of the true c.
void print_joint_c(const Row& r, double truth) {
  if (r.c_found.empty()) return;
  std::mt19937_64 rng(2026);
  std::printf("\nc shared by n images (%s, %s; joint_principal_distance of the %zu images whose c the vanishing "
              "points gave; 200 random subsets each):\n\n| n | median error | 90th percentile | median σ |\n|---|---|---|---|\n",
              r.input.c_str(), r.method.c_str(), r.c_found.size());
  for (std::size_t n : {std::size_t(1), std::size_t(2), std::size_t(4), std::size_t(8), std::size_t(16),
                        std::size_t(32), r.c_found.size()}) {
    if (n > r.c_found.size()) continue;
    std::vector<double> errors, sigmas;
    const int subsets = n == r.c_found.size() ? 1 : 200;
    std::vector<DistancePrior> pool = r.c_found;
    for (int k = 0; k < subsets; ++k) {
      std::shuffle(pool.begin(), pool.end(), rng);
      const JointDistance j = joint_principal_distance(std::vector<DistancePrior>(pool.begin(), pool.begin() + long(n)));
      errors.push_back(100 * std::abs(j.value / truth - 1));
      sigmas.push_back(100 * j.sigma / truth);
    }
    std::sort(errors.begin(), errors.end());
    std::sort(sigmas.begin(), sigmas.end());
    std::printf("| %zu | %.2f %% | %.2f %% | %.2f %% |\n", n, errors[errors.size() / 2], errors[errors.size() * 9 / 10],
                sigmas[sigmas.size() / 2]);
  }
}

/// The horizon AUC of the header comment.
double horizon_auc(const std::vector<double>& errors) {
  double area = 0;
  for (double e : errors) area += std::max(0.0, 0.25 - e) / 0.25;
  return errors.empty() ? 0 : area / double(errors.size());
}

void print_row(const Row& r) {
  std::vector<double> e = r.errors;
  std::sort(e.begin(), e.end());
  const double n = double(e.size());
  auto within = [&](double t) { return double(std::count_if(e.begin(), e.end(), [&](double x) { return x < t; })) / n; };
  double mean = 0;
  for (double x : e) mean += x / n;
  const double median = e.size() % 2 ? e[e.size() / 2] : 0.5 * (e[e.size() / 2 - 1] + e[e.size() / 2]);
  std::vector<double> nees = r.nees;
  std::sort(nees.begin(), nees.end());
  const double nees_median = nees.empty() ? std::numeric_limits<double>::quiet_NaN() : nees[nees.size() / 2];
  std::printf("| %s | %s | %.0f %% | %.0f %% | %.0f %% | %.2f° | %.2f° | %.3f | %.3f | %.3f | %.2f | %s %.2f° | %.2f ms |\n",
              r.input.c_str(), r.method.c_str(), 100 * within(2), 100 * within(5), 100 * within(10), median, mean,
              area_under_recall(r.axes, 3), area_under_recall(r.axes, 5), area_under_recall(r.axes, 10), nees_median,
              r.worst_image.c_str(), r.worst_error, r.ms);
  std::printf("|   | ok beyond 3°: %d; ambiguous: %d (the truth within 2° among its frames: %d); refused: %d (counted "
              "as 90°) |\n", r.ok_beyond_3, r.ambiguous, r.ambiguous_holding, r.no_estimate);
  if (!r.self_calibrated && !r.horizon_errors.empty()) std::printf("|   | horizon AUC %.3f |\n", horizon_auc(r.horizon_errors));
  if (!r.distortion_z.empty()) {
    std::vector<double> z;
    for (double x : r.distortion_z) {
      if (std::isfinite(x)) z.push_back(x);
    }
    std::sort(z.begin(), z.end());
    std::printf("|   | distortion: kappa applied in %d of %zu images; median |kappa|/sigma %.2f over the %zu where the "
                "lines tell it (0.67 without distortion) |\n",
                r.distortion_significant, r.distortion_z.size(),
                z.empty() ? std::numeric_limits<double>::quiet_NaN() : z[z.size() / 2], z.size());
  }
  if (r.self_calibrated) {
    std::vector<double> a;
    for (double x : r.c_errors) a.push_back(std::abs(x));
    std::sort(a.begin(), a.end());
    std::string sources;
    for (const auto& [name, n] : r.c_sources) sources += (sources.empty() ? "" : ", ") + name + " " + std::to_string(n);
    std::vector<double> z = r.c_z;
    std::sort(z.begin(), z.end());
    std::printf("|   | c error: median %.1f %%, 90th percentile %.1f %% (every image), median |error|/σ %.2f (not "
                "assumed; 0.67 if honest); c from: %s; horizon AUC %.3f |\n",
                a[a.size() / 2], a[a.size() * 9 / 10], z.empty() ? std::numeric_limits<double>::quiet_NaN() : z[z.size() / 2],
                sources.c_str(), horizon_auc(r.horizon_errors));
  } else if (!r.c_errors.empty() || r.c_not_estimated > 0) {
    // an image without an estimate of c counts as an unbounded error
    std::vector<double> a(std::size_t(r.c_not_estimated), std::numeric_limits<double>::infinity());
    for (double x : r.c_errors) a.push_back(std::abs(x));
    std::sort(a.begin(), a.end());
    std::printf("|   | c error: median %.1f %%, 90th percentile %.1f %%, not estimated %d, %.1f estimates/image |\n",
                a[a.size() / 2], a[a.size() * 9 / 10], r.c_not_estimated, double(r.c_iterations) / double(a.size()));
  }
}

/// The command line.
struct Settings {
  std::string root;
  DetectorOptions detector;
  GroupingOptions grouping;
  SphereOptions sphere;
  bool per_image = false;
  std::string only;   // "labelled", "lsd", or both when empty
  double c_ratio = 0; // > 0: self-calibrate from this multiple of the image width
  bool self_calibrate = false;  // as rotkit-legoland does, without and with EXIF
  bool centre_principal_point = false;  // self-calibrated: the image centre, not the dataset's principal point
  bool refit_labelled = false;  // the labelled segments refitted on the image, with their covariances
  bool estimate_distortion = true;  // κ from the lines as rotkit-legoland does (false: --no-distortion)
};

/// The horizon error of the header comment: the largest vertical distance
/// between the estimated horizon (that of the Atlanta estimate, as
/// rotkit-legoland reports it) and the true one (with the dataset's
/// `truth_io`) at the image's left and right edges, over the image height;
/// +∞ without an estimate.
double horizon_error(const AtlantaEstimate& e, const Image& im, const InteriorOrientation& truth_io) {
  if (!e.has_rotation()) return std::numeric_limits<double>::infinity();
  const rotkit::Rotationd truth = rotkit::orthonormalize<double>(im.truth);
  const int w = im.image.cols, h = im.image.rows;
  const Horizon true_horizon = horizon(truth, Eigen::Matrix3d::Zero(), truth_io, w);
  const Horizon& found = e.horizon;
  const double error = std::max(std::abs(line_height(found.line, 0) - line_height(true_horizon.line, 0)),
                                std::abs(line_height(found.line, w - 1) - line_height(true_horizon.line, w - 1))) / h;
  return std::isfinite(error) ? error : std::numeric_limits<double>::infinity();
}

/// The estimate of one image's segments by the row's method, with the
/// principal distance given or (settings.c_ratio > 0) estimated; the row
/// counts c's errors.
ManhattanEstimate estimate_for_row(const std::vector<Segment>& segments, const InteriorOrientation& io, const Image& im,
                                   const Settings& settings, Row& row) {
  // one estimator with the swept options, which the self-calibration and
  // c's uncertainty then share
  const ManhattanEstimator run{method_from_string(row.method), settings.grouping, settings.sphere};
  const ImageSize size{im.image.cols, im.image.rows};
  auto report_distortion = [&](const CameraEstimate& c) {
    row.distortion_z.push_back(std::abs(c.distortion.value) / c.distortion.sigma);
    row.distortion_significant += c.distortion.significant ? 1 : 0;
    if (settings.per_image && c.distortion.estimated) {
      std::fprintf(stderr, "%s %s %s: kappa %+.4f ± %.4f%s\n", im.name.c_str(), row.input.c_str(), row.method.c_str(),
                   c.distortion.value, c.distortion.sigma, c.distortion.significant ? " (applied)" : "");
    }
  };
  if (row.self_calibrated) {
    CameraPrior prior;
    prior.estimate_distortion = settings.estimate_distortion;
    if (!settings.centre_principal_point) prior.principal_point = io.principal_point;
    if (row.exif && im.focal) {
      prior.distance_prior = DistancePrior{im.focal->principal_distance, rotkit::legoland::exif::kRelativeSigma * im.focal->principal_distance};
    }
    CameraEstimate c = estimate_camera_with(segments, size, prior, run);
    report_distortion(c);
    row.c_errors.push_back(100 * (c.io.principal_distance / io.principal_distance - 1));
    ++row.c_sources[to_string(c.principal_distance_source)];
    if (settings.per_image) {
      std::fprintf(stderr, "%s %s %s: c %+.2f %% (σ %.2f %%, %s: %s)\n", im.name.c_str(), row.input.c_str(),
                   row.method.c_str(), row.c_errors.back(), 100 * c.principal_distance_sigma / io.principal_distance,
                   to_string(c.principal_distance_source), c.principal_distance_note.c_str());
    }
    if (c.principal_distance_source != DistanceSource::assumed) {
      row.c_z.push_back(std::abs(c.io.principal_distance - io.principal_distance) / c.principal_distance_sigma);
    }
    if (c.principal_distance_source == DistanceSource::vanishing_points) {
      row.c_found.push_back({c.io.principal_distance, c.principal_distance_sigma});
    }
    row.horizon_errors.push_back(horizon_error(c.atlanta, im, io));
    return c.estimate;
  }
  if (!(settings.c_ratio > 0)) {
    // the camera given, as rotkit-legoland --principal-distance --principal-point does
    CameraPrior prior;
    prior.principal_point = io.principal_point;
    prior.principal_distance = io.principal_distance;
    prior.estimate_distortion = settings.estimate_distortion;
    const CameraEstimate c = estimate_camera_with(segments, size, prior, run);
    report_distortion(c);
    row.horizon_errors.push_back(horizon_error(c.atlanta, im, io));
    return c.estimate;
  }
  InteriorOrientation guess{io.principal_point, settings.c_ratio * im.image.cols};
  PrincipalDistanceEstimate info;
  ManhattanEstimate e = estimate_with_principal_distance(segments, guess, run, info);
  if (info.estimated) {
    row.c_errors.push_back(100 * (info.value / io.principal_distance - 1));
  } else {
    ++row.c_not_estimated;
  }
  row.c_iterations += info.iterations;
  return e;
}

/// Scores one estimate against the image's truth into the row.
void score(Row& row, const ManhattanEstimate& e, const Image& im, std::size_t segments, bool per_image) {
  const rotkit::Rotationd t = rotkit::Rotationd::from_matrix(rotkit::orthonormalize<double>(im.truth).as_matrix());
  const auto& octahedral = rotkit::FiniteGroup<double>::octahedral();
  row.errors.push_back(e.has_rotation() ? octahedral.distance(e.rotation, t) / kDegree : 90.0);
  if (e.has_rotation()) {
    row.nees.push_back(normalized_error(e, t));
  } else {
    ++row.no_estimate;
  }
  if (e.ok() && row.errors.back() > 3) ++row.ok_beyond_3;
  double nearest_alternative = 180;
  for (const Alternative& a : e.alternatives) nearest_alternative = std::min(nearest_alternative, octahedral.distance(a.rotation, t) / kDegree);
  if (e.status == Status::ambiguous) {
    ++row.ambiguous;
    if (std::min(row.errors.back(), nearest_alternative) < 2) ++row.ambiguous_holding;
  }
  if (row.errors.back() > row.worst_error) {
    row.worst_error = row.errors.back();
    row.worst_image = im.name;
  }
  const std::array<double, 3> axes = axis_errors(e, im.truth);
  for (double a : axes) row.axes.push_back(a);
  if (per_image) {
    std::fprintf(stderr,
                 "%s %s %s: %s %.3f deg (axes %.2f %.2f %.2f), NEES %.2f, sigma0 %.2f, log10 NFA %.1f, %zu segments, %d of them "
                 "labelled, %zu other directions",
                 im.name.c_str(), row.input.c_str(), row.method.c_str(), to_string(e.status), row.errors.back(), axes[0],
                 axes[1], axes[2], e.has_rotation() ? row.nees.back() : std::numeric_limits<double>::quiet_NaN(), e.sigma0,
                 e.log10_nfa, segments, e.support[0] + e.support[1] + e.support[2], e.other_directions.size());
    for (const Alternative& a : e.alternatives) {
      std::fprintf(stderr, "; or %.3f deg (log10 ratio %.2f)", octahedral.distance(a.rotation, t) / kDegree, a.log10_ratio);
    }
    std::fprintf(stderr, "\n");
    if (!row.horizon_errors.empty()) {
      std::fprintf(stderr, "%s %s %s: horizon %.4f of the height\n", im.name.c_str(), row.input.c_str(),
                   row.method.c_str(), row.horizon_errors.back());
    }
  }
}

/// Detection time and count of LSD over the images.
struct LsdTotals {
  double ms = 0, segments = 0;
};

/// The two methods' rows for one input ("labelled" or "lsd").
std::vector<Row> evaluate(const std::string& input, const std::vector<Image>& images, const InteriorOrientation& io,
                          const Settings& settings, LsdTotals& lsd) {
  std::vector<Row> rows;
  for (const bool exif : settings.self_calibrate ? std::vector<bool>{false, true} : std::vector<bool>{false}) {
    for (const char* method : {"grouping", "sphere"}) {
      Row row;
      row.method = method;
      row.input = settings.self_calibrate ? input + (exif ? ", EXIF" : ", no EXIF") : input;
      row.self_calibrated = settings.self_calibrate;
      row.exif = exif;
      rows.push_back(row);
    }
  }
  for (const Image& im : images) {
    std::vector<Segment> segments =
        settings.refit_labelled ? refine_segments(im.image, im.labelled, settings.detector.refit) : im.labelled;
    if (input == "lsd") {
      const auto t0 = std::chrono::steady_clock::now();
      const Detection found = detect_segments_counted(im.image, settings.detector);
      segments = found.segments;
      if (settings.per_image) {
        std::fprintf(stderr, "%s detection: %d detected, %d refitted, %d pieces joined into %d lines, %d curve pieces "
                             "dropped, %zu segments\n",
                     im.name.c_str(), found.detected, found.refitted, found.joining.pieces_joined,
                     found.joining.lines_joined, found.joining.curve_pieces, found.segments.size());
      }
      lsd.ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      lsd.segments += double(segments.size());
    }
    for (Row& row : rows) {
      const auto t0 = std::chrono::steady_clock::now();
      const ManhattanEstimate e = estimate_for_row(segments, io, im, settings, row);
      row.ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() /
                double(images.size());
      score(row, e, im, segments.size(), settings.per_image);
    }
  }
  return rows;
}

/// What a division-model lens of κ over the window's half-diagonal sees of
/// the picture's `window` (the header comment's --lens).
cv::Mat through_lens(const cv::Mat& picture, const cv::Rect& window, const InteriorOrientation& wio) {
  cv::Mat map_x(window.size(), CV_32F), map_y(window.size(), CV_32F);
  for (int y = 0; y < window.height; ++y) {
    for (int x = 0; x < window.width; ++x) {
      const Eigen::Vector2d u = undistort_point(Eigen::Vector2d(x, y), wio);
      map_x.at<float>(y, x) = float(u.x() + window.x);
      map_y.at<float>(y, x) = float(u.y() + window.y);
    }
  }
  cv::Mat out;
  cv::remap(picture, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return out;
}

/// The --lens check of the header comment, for both methods.
void lens_windows(const std::vector<Image>& images, const InteriorOrientation& io, const Settings& settings,
                  const std::vector<double>& kappas) {
  const auto& octahedral = rotkit::FiniteGroup<double>::octahedral();
  const int width = 512, height = 384;
  auto quantile = [](std::vector<double> v, double q) {
    if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
    std::sort(v.begin(), v.end());
    return v[std::size_t(q * double(v.size() - 1))];
  };
  for (const double kappa : kappas) {
    for (const char* method : {"grouping", "sphere"}) {
      const ManhattanEstimator run{method_from_string(method), settings.grouping, settings.sphere};
      std::vector<double> errors, z, moves, pinhole_moves;
      int applied = 0, pairs = 0;
      for (const Image& im : images) {
        const cv::Rect window((im.image.cols - width) / 2, (im.image.rows - height) / 2, width, height);
        CameraPrior prior;
        prior.principal_point = io.principal_point - Eigen::Vector2d(window.x, window.y);
        prior.principal_distance = io.principal_distance;
        const ImageSize size{width, height};
        InteriorOrientation lens{*prior.principal_point, io.principal_distance, kappa, half_diagonal(size)};
        const std::vector<Segment> plain_segments = detect_segments(im.image(window).clone(), settings.detector);
        const std::vector<Segment> lens_segments = detect_segments(through_lens(im.image, window, lens), settings.detector);
        const CameraEstimate plain = estimate_camera_with(plain_segments, size, prior, run);
        const CameraEstimate bent = estimate_camera_with(lens_segments, size, prior, run);
        prior.estimate_distortion = false;
        const CameraEstimate pinhole = estimate_camera_with(lens_segments, size, prior, run);
        if (!plain.estimate.has_rotation() || !bent.estimate.has_rotation()) continue;
        ++pairs;
        applied += bent.distortion.significant ? 1 : 0;
        moves.push_back(octahedral.distance(bent.estimate.rotation, plain.estimate.rotation) / kDegree);
        if (pinhole.estimate.has_rotation()) {
          pinhole_moves.push_back(octahedral.distance(pinhole.estimate.rotation, plain.estimate.rotation) / kDegree);
        }
        if (plain.distortion.estimated && bent.distortion.estimated) {
          // the lens's κ: the difference of the two windows' (each has the camera's own)
          const double error = (bent.distortion.value - plain.distortion.value) - kappa;
          errors.push_back(std::abs(error));
          z.push_back(std::abs(error) / std::hypot(bent.distortion.sigma, plain.distortion.sigma));
        }
        if (settings.per_image) {
          std::fprintf(stderr, "%s %s kappa %+.3f: found %+.4f ± %.4f (plain %+.4f ± %.4f)%s, moved %.2f deg (pinhole %.2f)\n",
                       im.name.c_str(), method, kappa, bent.distortion.value, bent.distortion.sigma,
                       plain.distortion.value, plain.distortion.sigma, bent.distortion.significant ? " applied" : "",
                       moves.back(), pinhole_moves.empty() ? std::numeric_limits<double>::quiet_NaN() : pinhole_moves.back());
        }
      }
      std::printf("| %+.3f | %s | %d | %d | %.4f | %.2f | %.2f° | %.2f° | %.2f° | %.2f° |\n", kappa, method, pairs,
                  applied, quantile(errors, 0.5), quantile(z, 0.5), quantile(moves, 0.5), quantile(moves, 0.9),
                  quantile(pinhole_moves, 0.5), quantile(pinhole_moves, 0.9));
    }
  }
}

/// The picture that a camera of calibration matrix k turned by `turn` takes
/// of what `image` shows: a pixel x of the first camera is seen at
/// K ΔR K⁻¹ x by the turned one (the border repeated).
cv::Mat seen_turned(const cv::Mat& image, const Eigen::Matrix3d& k, const rotkit::Rotationd& turn) {
  const Eigen::Matrix3d h = k * turn.as_matrix() * k.inverse();
  cv::Mat hm(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) hm.at<double>(i, j) = h(i, j);
  cv::Mat warped;
  cv::warpPerspective(image, warped, hm, image.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  return warped;
}

/// The turned-camera check of the header comment, for both methods.
void turned_camera(const std::vector<Image>& images, const InteriorOrientation& io, const Settings& settings,
                   int turns) {
  const auto& octahedral = rotkit::FiniteGroup<double>::octahedral();
  const int width = 512, height = 384;
  std::mt19937_64 rng(2026);
  std::normal_distribution<double> normal(0, 1);
  std::uniform_real_distribution<double> angle(1, 3);
  Eigen::Matrix3d k;
  k << io.principal_distance, 0, io.principal_point.x(), 0, io.principal_distance, io.principal_point.y(), 0, 0, 1;
  for (const char* method : {"grouping", "sphere"}) {
    const ManhattanEstimator run{method_from_string(method), settings.grouping, settings.sphere};
    std::vector<double> moves;
    int pairs = 0, both_ok = 0, flips = 0, ambiguous = 0;
    for (const Image& im : images) {
      // the central window, its principal point shifted by the crop
      const cv::Rect window((im.image.cols - width) / 2, (im.image.rows - height) / 2, width, height);
      const InteriorOrientation wio{io.principal_point - Eigen::Vector2d(window.x, window.y), io.principal_distance};
      const ManhattanEstimate first = run(detect_segments(im.image(window).clone(), settings.detector), wio);
      for (int t = 0; t < turns; ++t) {
        const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
        const rotkit::Rotationd turn = rotkit::Rotationd::from_axis_angle(axis, angle(rng) * kDegree);
        const cv::Mat warped = seen_turned(im.image, k, turn);
        const ManhattanEstimate second = run(detect_segments(warped(window).clone(), settings.detector), wio);
        ++pairs;
        ambiguous += (first.status == Status::ambiguous) + (second.status == Status::ambiguous);
        if (!first.has_rotation() || !second.has_rotation()) continue;
        const rotkit::Rotationd expected = turn * first.rotation;
        const rotkit::Rotationd near = expected * octahedral.reduce(expected.inverse() * second.rotation).rotation;
        const Eigen::Vector3d d = (near * expected.inverse()).as_rotation_vector();
        const double move = d.norm() / kDegree;
        moves.push_back(move);
        if (!first.ok() || !second.ok()) continue;
        ++both_ok;
        const Eigen::Matrix3d sum = second.covariance + turn.as_matrix() * first.covariance * turn.as_matrix().transpose();
        const double nees = d.dot(sum.ldlt().solve(d));
        if (move > 1 && nees > 16.3) {
          ++flips;
          if (settings.per_image) {
            std::fprintf(stderr, "%s %s turn %d: moved %.2f deg, NEES %.1f\n", im.name.c_str(), method, t, move, nees);
          }
        }
      }
    }
    std::sort(moves.begin(), moves.end());
    auto at = [&](double q) { return moves.empty() ? std::numeric_limits<double>::quiet_NaN() : moves[std::size_t(q * double(moves.size() - 1))]; };
    std::printf("| %s | %d | %d | %.2f° | %.2f° | %.2f° | %d | %d |\n", method, pairs, both_ok, at(0.5), at(0.9), at(1.0),
                flips, ambiguous);
  }
}


/// The sequences of the header comment (--video N): each image's central
/// 448×336 window seen by a camera turning 6° about a random axis over N
/// frames (eased in and out), K ΔR(t) K⁻¹ warps of the image, so that the
/// truth of frame t is ΔR(t) R̄ for the frame R̄ of the first camera. The
/// tracker, and each frame's single-image estimate relabelled frame to
/// frame to the nearest of the 24 (the baseline), against ΔR(t) R̄ with R̄
/// the rotation that fits the whole video best (the chordal mean of
/// ΔR(t)⁻¹ R_t): a tracker that refines its frame as it sees more is not
/// penalised, a relabelled or flipped frame is (no modulo).
void videos(const std::vector<Image>& images, const InteriorOrientation& io, const Settings& settings, int frames) {
  const int width = 448, height = 336;
  std::mt19937_64 rng(2027);
  std::normal_distribution<double> normal(0, 1);
  Eigen::Matrix3d k;
  k << io.principal_distance, 0, io.principal_point.x(), 0, io.principal_distance, io.principal_point.y(), 0, 0, 1;
  struct Way {
    explicit Way(const char* n) : name(n) {}
    const char* name;
    std::vector<double> errors;
    int videos = 0, videos_beyond = 0, first_beyond = 0, lost = 0, not_tracked = 0, flips = 0;
    std::vector<double> nees;
  };
  Way tracked("tracker"), single("single images, relabelled frame to frame");
  for (const Image& im : images) {
    const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    const cv::Rect window((im.image.cols - width) / 2, (im.image.rows - height) / 2, width, height);
    const InteriorOrientation wio{io.principal_point - Eigen::Vector2d(window.x, window.y), io.principal_distance};
    TrackerOptions options;
    options.estimator = ManhattanEstimator{Method::grouping, settings.grouping, settings.sphere};
    Tracker tracker(options);
    const std::size_t count = std::size_t(frames);
    std::vector<std::optional<rotkit::Rotationd>> track_r(count), single_r(count);
    std::vector<Eigen::Matrix3d> track_c(count);
    std::vector<rotkit::Rotationd> turns;
    for (int t = 0; t < frames; ++t) {
      const double angle = 6 * kDegree * 0.5 * (1 - std::cos(rotkit::kPi * t / (frames - 1)));
      const rotkit::Rotationd turn = rotkit::Rotationd::from_axis_angle(axis, angle);
      turns.push_back(turn);
      const cv::Mat warped = seen_turned(im.image, k, turn);
      const std::vector<Segment> segments = detect_segments(warped(window).clone(), settings.detector);
      const TrackedEstimate e = tracker.track(segments, wio);
      if (e.status == TrackStatus::lost) ++tracked.lost;
      if (t > 0 && e.status != TrackStatus::tracked) ++tracked.not_tracked;
      if (e.has_rotation()) {
        track_r[std::size_t(t)] = e.rotation;
        track_c[std::size_t(t)] = e.covariance;
      }
      const ManhattanEstimate s = options.estimator(segments, wio);
      if (s.has_rotation()) {
        // relabelled to the previous frame's (turned by the known turn of
        // one frame: the best a frame-to-frame relabelling can do)
        std::optional<rotkit::Rotationd> previous;
        for (int p = t - 1; p >= 0 && !previous; --p) previous = single_r[std::size_t(p)];
        single_r[std::size_t(t)] = previous ? rotkit::legoland::detail::nearest_relabelling(*previous, s.rotation) : s.rotation;
      } else {
        ++single.lost;
      }
      if (t > 0 && s.status != Status::ok) ++single.not_tracked;
    }
    for (Way* way : {&tracked, &single}) {
      const auto& r = way == &tracked ? track_r : single_r;
      std::vector<rotkit::Rotationd> relative;
      for (int t = 0; t < frames; ++t) {
        if (r[std::size_t(t)]) relative.push_back(turns[std::size_t(t)].inverse() * *r[std::size_t(t)]);
      }
      if (relative.empty()) continue;
      ++way->videos;
      const rotkit::Rotationd best = rotkit::mean_chordal(relative).mean;
      std::optional<rotkit::Rotationd> first;
      for (int t = 0; t < frames && !first; ++t) first = r[std::size_t(t)];
      if (first->angle_to(best) > 1 * kDegree) ++way->first_beyond;
      bool beyond = false;
      for (int t = 0; t < frames; ++t) {
        if (!r[std::size_t(t)]) continue;
        const rotkit::Rotationd expected = turns[std::size_t(t)] * best;
        const Eigen::Vector3d d = (expected * r[std::size_t(t)]->inverse()).as_rotation_vector();
        const double error = d.norm() / kDegree;
        way->errors.push_back(error);
        beyond = beyond || error > 0.5;
        if (error > 5) ++way->flips;
        if (way == &tracked) way->nees.push_back(d.dot(track_c[std::size_t(t)].ldlt().solve(d)));
        if (settings.per_image && error > 0.5) {
          std::fprintf(stderr, "%s %s frame %d: %.2f deg from the video's best frame\n", im.name.c_str(), way->name, t, error);
        }
      }
      if (beyond) ++way->videos_beyond;
    }
  }
  for (const Way* way : {&tracked, &single}) {
    std::vector<double> e = way->errors;
    std::sort(e.begin(), e.end());
    auto at = [&](double q) { return e.empty() ? std::numeric_limits<double>::quiet_NaN() : e[std::size_t(q * double(e.size() - 1))]; };
    std::vector<double> n = way->nees;
    std::sort(n.begin(), n.end());
    const double nees = n.empty() ? std::numeric_limits<double>::quiet_NaN() : n[n.size() / 2];
    std::printf("| %s | %d | %zu | %.3f° | %.3f° | %.2f° | %d | %d | %d | %d | %d | %.2f |\n", way->name, way->videos,
                way->errors.size(), at(0.5), at(0.9), at(1.0), way->videos_beyond, way->first_beyond, way->flips,
                way->lost, way->not_tracked, nees);
  }
}
}  // namespace

int main(int argc, char** argv) {
  Settings settings;
  Rasterizer sphere_rasterizer = Rasterizer::bresenham;
  CLI::App app{"rotkit-yud-eval: the legoland methods on the York Urban Database"};
  double min_length = 30;
  double sigma = -1, model_sigma = -1, threshold = -1, direction_sigma = -1, ambiguity_z = -1;
  app.add_option("dataset", settings.root, "path of the dataset (camera.txt, index.csv, images/, gt/)")->required();
  app.add_option("--lsd-min-length", min_length, "minimum LSD segment length in pixels (default 30)");
  app.add_option("--endpoint-sigma", sigma, "endpoint sigma of the noise model (default: the library's)");
  app.add_option("--model-sigma-deg", model_sigma, "model-error floor of the noise model, degrees");
  app.add_flag("--per-image", settings.per_image, "print each image's errors on stderr");
  app.add_option("--direction-sigma-deg", direction_sigma, "deviation of each scene direction from orthogonality, degrees");
  app.add_option("--inlier-threshold", threshold, "inlier threshold of the classification, in sigmas");
  app.add_option("--ambiguity-z", ambiguity_z,
                 "weigh competing frames, ambiguous below this Vuong z (default: the library's, 0 = off)");
  std::string detector = "lsd";
  bool no_refine = false;
  app.add_option("--detector", detector, "lsd (default) or edlines")->check(CLI::IsMember({"lsd", "edlines"}));
  app.add_flag("--no-refine", no_refine, "the detector's segments as they are (default: refitted on the image gradient)");
  app.add_flag("--join", settings.detector.join, "join the refitted pieces of one edge and drop curves");
  bool no_distortion = false;
  app.add_flag("--no-distortion", no_distortion, "a pinhole camera: no distortion estimated (as rotkit-legoland --no-distortion)");
  app.add_flag("--refit-labelled", settings.refit_labelled,
               "refit the hand-labelled segments on the image too (the ground truth is made from them as clicked)");
  app.add_option("--lsd-scale", settings.detector.lsd.scale, "LSD's image scale (default OpenCV's 0.8)");
  app.add_option("--lsd-sigma-scale", settings.detector.lsd.sigma_scale, "LSD's Gaussian sigma = sigma_scale / scale (default 0.6)");
  app.add_option("--only", settings.only, "labelled or lsd (default both)");
  app.add_option("--rasterizer", sphere_rasterizer, "the sphere method's filling: bresenham (default) or conservative")
      ->transform(CLI::CheckedTransformer(rotkit::legoland::rasterizers_by_name()));
  app.add_option("--self-calibrate-from", settings.c_ratio,
                 "estimate the principal distance with the principal point known, starting from this multiple of "
                 "the image width");
  app.add_flag("--self-calibrate", settings.self_calibrate,
               "estimate as rotkit-legoland does without --principal-distance, without and with the EXIF prior");
  app.add_flag("--centre-principal-point", settings.centre_principal_point,
               "with --self-calibrate: the image centre as the principal point, not the dataset's");
  int turns = 0;
  std::vector<double> lens_kappas;
  app.add_option("--lens", lens_kappas, "instead of the tables: central 512×384 windows through lenses of these κ")
      ->delimiter(',');
  int video_frames = 0;
  app.add_option("--video", video_frames,
                 "instead of the tables: each image as a video of this many frames (central 448×336 windows turned "
                 "6° about a random axis), the tracker against single images");
  app.add_option("--turned-camera", turns,
                 "instead of the tables: this many turned cameras per image (central 512×384 windows, LSD)");
  CLI11_PARSE(app, argc, argv);
  settings.estimate_distortion = !no_distortion;

  settings.sphere.rasterizer = sphere_rasterizer;
  for (RefinementOptions* r : {&settings.grouping.refinement, &settings.sphere.refinement}) {
    if (sigma > 0) r->endpoint_sigma = sigma;
    if (model_sigma >= 0) r->model_sigma_deg = model_sigma;
    if (direction_sigma >= 0) r->direction_sigma_deg = direction_sigma;
    if (threshold > 0) r->inlier_threshold = threshold;
    if (ambiguity_z >= 0) r->ambiguity_z = ambiguity_z;
  }
  settings.detector.min_length = min_length;
  settings.detector.detector = detector_from_string(detector);
  settings.detector.refine = !no_refine;

  const InteriorOrientation io = read_camera(settings.root);
  const std::vector<Image> images = read_images(settings.root);
  if (!lens_kappas.empty()) {
    std::printf("York Urban Database, %zu images, central 512×384 windows through division-model lenses (%s ≥ %.0f px):\n\n"
                "| κ | method | pairs | κ applied | median κ error | median |error|/σ | median move | 90th percentile | "
                "as a pinhole: median | 90th percentile |\n|---|---|---|---|---|---|---|---|---|---|\n",
                images.size(), settings.detector.detector == Detector::lsd ? "LSD" : "EDLines", min_length);
    lens_windows(images, io, settings, lens_kappas);
    return 0;
  }
  if (video_frames > 1) {
    std::printf("York Urban Database, %zu images as videos of %d frames (central 448×336 windows, a 6° turn about a "
                "random axis, eased; %s ≥ %.0f px), each frame against ΔR(t) R̄, R̄ the video's best fit:\n\n"
                "| estimates | videos | frames | median | 90th percentile | largest | videos with a frame beyond 0.5° | "
                "first frame beyond 1° of R̄ | frames beyond 5° | lost | not tracked (or not ok) | median NEES |\n"
                "|---|---|---|---|---|---|---|---|---|---|---|---|\n",
                images.size(), video_frames, settings.detector.detector == Detector::lsd ? "LSD" : "EDLines", min_length);
    videos(images, io, settings, video_frames);
    return 0;
  }
  if (turns > 0) {
    std::printf("York Urban Database, %zu images, %d turned cameras each (1–3°, central 512×384 windows, %s ≥ %.0f px):\n\n"
                "| method | pairs | both ok | median move | 90th percentile | largest | confident flips | ambiguous |\n"
                "|---|---|---|---|---|---|---|---|\n",
                images.size(), turns, settings.detector.detector == Detector::lsd ? "LSD" : "EDLines", min_length);
    turned_camera(images, io, settings, turns);
    return 0;
  }
  std::vector<Row> rows;
  LsdTotals lsd;
  for (const std::string input : {"labelled", "lsd"}) {
    if (!settings.only.empty() && settings.only != input) continue;
    for (Row& row : evaluate(input, images, io, settings, lsd)) rows.push_back(std::move(row));
  }
  std::printf("York Urban Database, %zu images (camera: f = %.1f px, principal point (%.1f, %.1f))\n\n", images.size(),
              io.principal_distance, io.principal_point.x(), io.principal_point.y());
  std::printf("| segments | method | within 2° | within 5° | within 10° | median | mean | AA@3° | AA@5° | AA@10° | median NEES | worst | time/image |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows) print_row(r);
  for (const Row& r : rows) {
    if (r.self_calibrated && !r.exif && r.method == "grouping") print_joint_c(r, io.principal_distance);
  }
  if (lsd.segments > 0) {
    std::printf("\n%s%s (segments ≥ %.0f px): %.1f ms and %.0f segments per image on average (not in the times "
                "above).\n",
                settings.detector.detector == Detector::lsd ? "LSD" : "EDLines",
                settings.detector.refine ? " + refit" : "", min_length, lsd.ms / double(images.size()),
                lsd.segments / double(images.size()));
  }
  return 0;
}
