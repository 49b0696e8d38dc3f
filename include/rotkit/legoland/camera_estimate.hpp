#pragma once
// rotkit::legoland — the estimate for one image whose interior orientation is
// partly or wholly unknown: the principal point defaults to the image centre,
// and without a given principal distance c it is estimated from the
// vanishing points (self_calibration.hpp), starting from the larger image
// side. The command line and the Python package both call this, so that a
// photograph gives the same answer through either.

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rotkit/errors.hpp"
#include "rotkit/legoland/atlanta.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/distortion.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/legoland/estimator.hpp"
#include "rotkit/legoland/gravity.hpp"
#include "rotkit/legoland/detail/search.hpp"
#include "rotkit/legoland/grouping.hpp"
#include "rotkit/legoland/detail/noise_model.hpp"
#include "rotkit/legoland/detail/refinement.hpp"
#include "rotkit/legoland/self_calibration.hpp"
#include "rotkit/legoland/sphere_clustering.hpp"

namespace rotkit {
namespace legoland {

/// Where the principal distance of a CameraEstimate came from (the names the
/// JSON record says): given by the caller; the prior alone (the EXIF focal length, when
/// the vanishing points cannot tell c); the vanishing points (without a
/// prior, fused with the assumed c and telling more than it); both, fused;
/// or the assumed c, a normal lens with a wide σ, when the vanishing points
/// tell nothing or less than it.
enum class DistanceSource { given, exif, vanishing_points, exif_and_vanishing_points, assumed };

inline const char* to_string(DistanceSource s) {
  switch (s) {
    case DistanceSource::given:
      return "given";
    case DistanceSource::exif:
      return "exif";
    case DistanceSource::vanishing_points:
      return "vanishing_points";
    case DistanceSource::exif_and_vanishing_points:
      return "exif+vanishing_points";
    case DistanceSource::assumed:
      return "assumed";
  }
  return "unknown";
}

/// A prior of the principal distance with its standard deviation (pixels),
/// e.g. from the EXIF focal length.
struct DistancePrior {
  double value = 0;
  double sigma = 0;
};

/// What the caller knows of the camera; what is missing is defaulted or
/// estimated by estimate_camera. A principal_distance is used as is, known
/// to principal_distance_sigma (0: exact; e.g. the σ of a c shared by the
/// images of one camera, joint_principal_distance); a distance_prior is
/// fused with the vanishing points. A `distortion` (κ of the division model
/// over the image's half-diagonal, camera.hpp) is used as exact; without
/// one κ is estimated from the lines (distortion.hpp) unless
/// estimate_distortion is false (a pinhole: κ = 0).
struct CameraPrior {
  std::optional<Eigen::Vector2d> principal_point;
  std::optional<double> principal_distance;
  std::optional<DistancePrior> distance_prior;
  double principal_distance_sigma = 0;
  std::optional<double> distortion;
  bool estimate_distortion = true;
  /// The vertical in the camera frame from a device's accelerometer, with
  /// its σ (gravity.hpp): fused with the estimate's vertical column.
  std::optional<Gravity> gravity;
};

/// Where the distortion κ of a CameraEstimate came from (the JSON's
/// distortion_source; `calibration` is the record's, for segments
/// undistorted by an OpenCV calibration before the estimate).
enum class DistortionSource { given, estimated, none };

inline const char* to_string(DistortionSource s) {
  switch (s) {
    case DistortionSource::given:
      return "given";
    case DistortionSource::estimated:
      return "estimated";
    case DistortionSource::none:
      return "none";
  }
  return "unknown";
}

/// The first guess of c, as a multiple of the larger image side (a normal
/// lens: about 53° across the larger side). The iteration of
/// estimate_with_principal_distance also starts from 0.7 and 1.4 times it.
constexpr double kInitialDistanceRatio = 1.0;

/// The relative standard deviation of the assumed c (no prior): a "normal"
/// lens, c = the larger side, stands for fields of view from about 40° to
/// 75° across that side. It is fused with the vanishing points' c like a
/// prior (without it, a c the vanishing points tell to 25 % was taken as
/// is: on the YUD training half, LSD ≥ 20 px, c's 90th percentile error
/// 11.4 % → 9.9 %, AA@10° 0.905 → 0.919).
constexpr double kAssumedDistanceRelativeSigma = 0.3;

/// A prior and the vanishing points' c whose difference exceeds this many
/// standard deviations of the difference disagree: then the one whose
/// estimate explains more segments wins (a wrong c cannot fit as many lines
/// to one frame), instead of a fused value that neither supports.
constexpr double kDistanceConsistencySigmas = 3.0;
/// The estimate and the interior orientation it was computed with.
template <typename S = double>
struct BasicCameraEstimate {
  BasicManhattanEstimate<S> estimate;
  BasicInteriorOrientation<S> io;
  bool principal_point_given = false;  ///< false: the image centre
  DistanceSource principal_distance_source = DistanceSource::given;
  /// Standard deviation of c (pixels): 0 when given, else that of its
  /// source. estimate.covariance includes its effect on the rotation.
  S principal_distance_sigma = 0;
  std::string principal_distance_note;  ///< how c was found, or why it was not
  /// κ is io.distortion: given, estimated (applied when significant, else 0
  /// with the σ of the test), or none (a pinhole assumed).
  DistortionSource distortion_source = DistortionSource::none;
  /// Standard deviation of κ: 0 when given or none. estimate.covariance
  /// includes its effect on the rotation.
  S distortion_sigma = 0;
  /// What the lines told of κ (DistortionSource::estimated only).
  BasicDistortionEstimate<S> distortion;
  /// The Atlanta estimate grown from `estimate` at io (atlanta.hpp): its
  /// model says which of the two the evidence prefers, its horizon is the
  /// image's (from every horizontal direction, with c's σ).
  BasicAtlantaEstimate<S> atlanta;
  /// What CameraPrior::gravity did to `estimate` (fuse_gravity), when given
  /// and the estimate has a rotation. The Atlanta estimate is the lines'.
  std::optional<BasicGravityFit<S>> gravity;
};
using CameraEstimate = BasicCameraEstimate<double>;

namespace detail {

/// The box the segments span, and the scale of the first guess of c: the
/// larger image side, or without a size the larger side of that box.
template <typename S = double>
Eigen::AlignedBox<S, 2> segments_box(const std::vector<BasicSegment<S>>& segments) {
  Eigen::AlignedBox<S, 2> box;
  for (const BasicSegment<S>& s : segments) {
    box.extend(s.start);
    box.extend(s.end);
  }
  return box;
}

template <typename S = double>
S image_scale(const std::optional<ImageSize>& size, const std::vector<BasicSegment<S>>& segments) {
  if (size) return S(std::max(size->width, size->height));
  const Eigen::AlignedBox<S, 2> box = segments_box(segments);
  return box.isEmpty() ? S(1) : std::max(S(1), box.sizes().maxCoeff());
}

/// Adds the uncertainty σ of one parameter of the interior orientation
/// (`member`: c or κ) to the rotation's covariance (parameter_covariance,
/// detail/frame_fit.hpp), the rotations at the parameter ± h refined from
/// the estimate's.
template <typename S = double>
void add_parameter_uncertainty(BasicManhattanEstimate<S>& e, const std::vector<BasicSegment<S>>& segments,
                               const BasicInteriorOrientation<S>& io, S BasicInteriorOrientation<S>::*member,
                               detail::NonDeduced<S> h, detail::NonDeduced<S> sigma,
                               const RefinementOptions& options, double min_length) {
  if (!e.has_rotation() || !(sigma > 0)) return;
  const NoiseModel<S> model(options);
  auto refined_at = [&](S value) {
    BasicInteriorOrientation<S> shifted = io;
    shifted.*member = value;
    const std::vector<Observation<S>> obs =
        prepare(segments, shifted, S(min_length), "legoland::estimate_camera");
    return Rotation<S>::from_matrix(refine(obs, e.rotation.as_matrix(), model, options).r);
  };
  const Rotation<S> plus = refined_at(io.*member + h), minus = refined_at(io.*member - h);
  e.covariance += parameter_covariance(plus, minus, S(h), S(sigma));
}

/// The step of the central differences in κ: σ_κ, within the model's range.
template <typename S>
S distortion_step(S kappa, S sigma) {
  return std::min<S>(sigma, S(0.5) * (S(kMaxDistortion) - std::abs(kappa)));
}

/// The principal point of a camera estimate: the prior's, else the centre
/// ((w − 1)/2, (h − 1)/2) of an image of `size` (pixel centres from 0).
template <typename S>
void set_principal_point(BasicCameraEstimate<S>& result, const CameraPrior& prior,
                         const std::optional<ImageSize>& size, const char* where) {
  if (size && (size->width < 1 || size->height < 1)) {
    throw invalid_input(std::string(where) + ": the image size " + std::to_string(size->width) + "×" +
                        std::to_string(size->height) + " is not positive");
  }
  if (prior.principal_point) {
    result.io.principal_point = prior.principal_point->template cast<S>();
    result.principal_point_given = true;
  } else if (size) {
    result.io.principal_point = Vector2<S>(S((size->width - 1) / 2.0), S((size->height - 1) / 2.0));
  } else {
    throw invalid_input(std::string(where) + ": without the image size the principal point must be given");
  }
}

/// The principal distance of a camera estimate from the vanishing points'
/// `info` (result.estimate and result.io are at its value) and the prior q
/// (EXIF when `from_exif`, else the assumed c): the prior alone when the
/// vanishing points tell nothing; their inverse-variance weighted mean when
/// the two agree within kDistanceConsistencySigmas; else the one whose
/// estimate explains more segments (a wrong c cannot fit as many lines to
/// one frame).
template <typename S, class Estimator>
void settle_principal_distance(BasicCameraEstimate<S>& result, const PrincipalDistanceEstimate& info,
                               const DistancePrior& q, bool from_exif, const std::vector<BasicSegment<S>>& segments,
                               Estimator& estimator) {
  const DistanceSource prior_source = from_exif ? DistanceSource::exif : DistanceSource::assumed;
  // result.estimate is the one at result.io's c; another c needs its own
  auto estimate_at = [&](S c) {
    if (c == result.io.principal_distance) return;
    result.io.principal_distance = c;
    result.estimate = estimator(segments, result.io);
  };
  if (!info.estimated) {
    // The vanishing points cannot tell c: the prior, or the assumed c (the
    // start, whose estimate is already there).
    estimate_at(S(q.value));
    result.principal_distance_source = prior_source;
    result.principal_distance_sigma = S(q.sigma);
  } else if (std::abs(info.value - q.value) <= kDistanceConsistencySigmas * std::hypot(info.sigma, q.sigma)) {
    // Consistent: the inverse-variance weighted mean. Without a prior the
    // source says which of the two tells more.
    const double wv = 1 / (info.sigma * info.sigma), wp = 1 / (q.sigma * q.sigma);
    estimate_at(S((wv * info.value + wp * q.value) / (wv + wp)));
    result.principal_distance_sigma = S(std::sqrt(1 / (wv + wp)));
    result.principal_distance_source = from_exif ? DistanceSource::exif_and_vanishing_points
                                                 : (wv >= wp ? DistanceSource::vanishing_points : DistanceSource::assumed);
    if (!from_exif) {
      result.principal_distance_note += "; fused with the assumed c " + number_text(q.value) + " ± " +
                                        number_text(q.sigma) + " px";
    }
  } else {
    BasicInteriorOrientation<S> at_prior = result.io;
    at_prior.principal_distance = S(q.value);
    BasicManhattanEstimate<S> e = estimator(segments, at_prior);
    if (total_support(e) > total_support(result.estimate)) {
      result.estimate = std::move(e);
      result.io = at_prior;
      result.principal_distance_source = prior_source;
      result.principal_distance_sigma = S(q.sigma);
      result.principal_distance_note = "the vanishing points' c " + number_text(info.value) +
                                       " px disagrees with the " + (from_exif ? "prior" : "assumed c") +
                                       " and explains fewer segments";
    } else {
      result.principal_distance_source = DistanceSource::vanishing_points;
      result.principal_distance_sigma = S(info.sigma);
      result.principal_distance_note += std::string("; the ") + (from_exif ? "prior " : "assumed c ") +
                                        number_text(q.value) + " px disagrees";
    }
  }
}

/// The last steps of a camera estimate, at its final interior orientation:
/// c's uncertainty added to the rotation's covariance, and the Atlanta
/// estimate grown from it (its horizon's band over the image's width, or
/// 2 x0 + 1 without a size).
template <typename S, class Estimator>
void finish_camera(BasicCameraEstimate<S>& result, const std::vector<BasicSegment<S>>& segments,
                   const std::optional<ImageSize>& size, const Estimator& estimator) {
  const BasicInteriorOrientation<S>& io = result.io;
  add_parameter_uncertainty(result.estimate, segments, io, &BasicInteriorOrientation<S>::principal_distance,
                            principal_distance_step(io.principal_distance, result.principal_distance_sigma),
                            result.principal_distance_sigma, estimator.refinement(), estimator.min_length());
  add_parameter_uncertainty(result.estimate, segments, io, &BasicInteriorOrientation<S>::distortion,
                            distortion_step(io.distortion, result.distortion_sigma), result.distortion_sigma,
                            estimator.refinement(), estimator.min_length());
  const S width = size ? S(size->width) : 2 * result.io.principal_point.x() + 1;
  result.atlanta = atlanta_from(result.estimate, segments, result.io, estimator.refinement(), width,
                                result.principal_distance_sigma, S(estimator.min_length()));
}

/// CameraPrior::gravity fused with the estimate's rotation (its covariance
/// with c's and κ's shares), and its vanishing points moved with it.
template <typename S>
void fuse_camera_gravity(BasicCameraEstimate<S>& result, const CameraPrior& prior) {
  if (!prior.gravity || !result.estimate.has_rotation()) return;
  const BasicGravity<S> g{prior.gravity->direction.template cast<S>(), S(prior.gravity->sigma_deg)};
  result.gravity = fuse_gravity(result.estimate.rotation, result.estimate.covariance, g);
  if (result.gravity->applied) result.estimate.vanishing_points = vanishing_points_of(result.estimate.rotation, result.io);
}

/// c from the vanishing points at result.io's principal point and κ,
/// settled with the prior `p` or the assumed c (settle_principal_distance):
/// result.estimate, io.principal_distance and its source, σ and note.
template <typename S, class Estimator>
void find_principal_distance(BasicCameraEstimate<S>& result, const std::vector<BasicSegment<S>>& segments,
                             const std::optional<ImageSize>& size, const std::optional<DistancePrior>& p,
                             Estimator& estimator, const SelfCalibrationOptions& calibration) {
  // c from the vanishing points alone, from the same start with a prior or
  // without (so that a wrong prior cannot lead the iteration astray, and
  // the two are independent when fused).
  const S scale = S(kInitialDistanceRatio) * image_scale(size, segments);
  result.io.principal_distance = scale;
  PrincipalDistanceEstimate info;
  result.estimate = estimate_with_principal_distance(segments, result.io, estimator, info, calibration);
  result.principal_distance_note = info.message;
  if (info.estimated && !(info.sigma > 0 && std::isfinite(info.sigma) &&
                          info.sigma <= kAssumedDistanceRelativeSigma * info.value)) {
    // The vanishing points tell c no better than the assumption would (e.g.
    // one finite point and two nearly at infinity): they do not tell it.
    info.estimated = false;
    result.principal_distance_note = "the vanishing points give c " + number_text(info.value) + " ± " +
                                     number_text(info.sigma) + " px, no better than an assumed c";
  }
  // Without a prior, the assumption (a normal lens) is one, only weaker.
  const DistancePrior weak{scale, kAssumedDistanceRelativeSigma * scale};
  settle_principal_distance(result, info, p ? *p : weak, bool(p), segments, estimator);
}

/// r₀ and κ of a camera estimate: r₀ the half-diagonal of an image of
/// `size`, or of the segments' box; κ the prior's (given) or 0.
template <typename S>
void set_distortion(BasicCameraEstimate<S>& result, const CameraPrior& prior, const std::optional<ImageSize>& size,
                    const std::vector<BasicSegment<S>>& segments, const char* where) {
  if (size) {
    result.io.distortion_radius = S(half_diagonal(*size));
  } else {
    const Eigen::AlignedBox<S, 2> box = segments_box(segments);
    result.io.distortion_radius = box.isEmpty() ? S(1) : std::max(S(1), S(0.5) * box.sizes().norm());
  }
  if (!prior.distortion) return;
  if (!(std::abs(*prior.distortion) < kMaxDistortion)) {
    throw invalid_input(std::string(where) + ": the distortion κ must be finite with |κ| < 1, got " +
                        number_text(*prior.distortion));
  }
  result.io.distortion = S(*prior.distortion);
  result.distortion_source = DistortionSource::given;
}

/// The distortion estimate's κ and σ as the camera estimate's (io.distortion
/// is already the κ applied).
template <typename S>
void take_distortion(BasicCameraEstimate<S>& result) {
  result.distortion_source = DistortionSource::estimated;
  result.distortion_sigma = result.distortion.estimated ? result.distortion.sigma : S(0);
}

}  // namespace detail

/// The Manhattan estimate of one image's segments by `estimator(segments,
/// io)` (a ManhattanEstimate). The principal
/// point is prior.principal_point, else the centre ((w − 1)/2, (h − 1)/2) of
/// an image of `size` (pixel centres from 0). The principal distance is
/// prior.principal_distance (exact), else estimated from the vanishing points
/// (from kInitialDistanceRatio × the larger image side; an estimate whose σ
/// exceeds kAssumedDistanceRelativeSigma × c does not count) and fused with
/// prior.distance_prior, or without one with the assumed c (the larger
/// side, σ kAssumedDistanceRelativeSigma: a weak prior of a normal lens);
/// see DistanceSource and kDistanceConsistencySigmas. The distortion κ
/// (over r₀ = the image's half-diagonal, or that of the segments' box
/// without a size) is prior.distortion (exact), else estimated from the
/// lines at the principal distance found (estimate_with_distortion; when
/// it is significant, c is estimated again at it), or 0 when
/// prior.estimate_distortion is false. The rotation's covariance includes
/// c's and κ's uncertainty (none for values given as exact). Throws
/// invalid_input when neither a principal point nor a size is given, for a
/// size that is not positive, and for a bad principal point, distance or
/// distortion, and for a bad gravity vector. prior.gravity, when given, is
/// fused with the estimate's vertical column at the end (fuse_gravity;
/// BasicCameraEstimate::gravity). The estimator (a ManhattanEstimator, or any type like it)
/// owns the noise model and the minimum length that the self-calibration
/// and c's uncertainty use; `calibration` holds the self-calibration's own
/// options, `lens` the distortion estimate's.
template <typename S, class Estimator>
BasicCameraEstimate<S> estimate_camera_with(const std::vector<BasicSegment<S>>& segments, const std::optional<ImageSize>& size,
                                    const CameraPrior& prior, Estimator&& estimator,
                                    const SelfCalibrationOptions& calibration = SelfCalibrationOptions(),
                                    const DistortionOptions& lens = DistortionOptions()) {
  const char* where = "legoland::estimate_camera";
  lens.validate(where);
  if (prior.gravity) prior.gravity->validate(where);
  BasicCameraEstimate<S> result;
  detail::set_principal_point(result, prior, size, where);
  detail::set_distortion(result, prior, size, segments, where);
  const bool estimate_kappa = !prior.distortion && prior.estimate_distortion;
  if (prior.principal_distance) {
    result.io.principal_distance = S(*prior.principal_distance);
    detail::check_interior_orientation(result.io, where);
    if (!(prior.principal_distance_sigma >= 0) || !std::isfinite(prior.principal_distance_sigma)) {
      throw invalid_input(std::string(where) + ": the σ of a given principal distance must be finite and ≥ 0");
    }
    result.principal_distance_sigma = S(prior.principal_distance_sigma);
    if (estimate_kappa) {
      result.estimate = estimate_with_distortion(segments, result.io, estimator, result.distortion, lens);
      detail::take_distortion(result);
    } else {
      result.estimate = estimator(segments, result.io);
    }
    detail::finish_camera(result, segments, size, estimator);
    detail::fuse_camera_gravity(result, prior);
    return result;
  }
  const std::optional<DistancePrior>& p = prior.distance_prior;
  if (p && (!(p->value > 0) || !std::isfinite(p->value) || !(p->sigma > 0) || !std::isfinite(p->sigma))) {
    throw invalid_input(std::string(where) + ": a principal-distance prior needs a positive value and σ");
  }
  detail::find_principal_distance(result, segments, size, p, estimator, calibration);
  if (estimate_kappa) {
    BasicInteriorOrientation<S> io = result.io;
    // the estimate at κ is left to c's new search when κ is significant,
    // and is result.estimate when it is not
    estimate_with_distortion(segments, io, estimator, result.distortion, lens, &result.estimate);
    detail::take_distortion(result);
    if (result.distortion.significant) {
      // c again, with the lens's bending undone
      result.io.distortion = io.distortion;
      detail::find_principal_distance(result, segments, size, p, estimator, calibration);
    }
  }
  detail::finish_camera(result, segments, size, estimator);
  detail::fuse_camera_gravity(result, prior);
  return result;
}

/// One principal distance for several images of one camera: the weighted
/// mean of their estimates (value, σ), robust to the few that are wrong.
/// Estimates more than kDistanceConsistencySigmas σ from the current mean
/// (starting from the median) are left out, and the mean's σ is scaled by
/// the variance factor √(χ²/(n − 1)) when the estimates scatter more than
/// their σ say (it never shrinks below 1/√Σw). Throws invalid_input for no
/// estimate or a non-positive σ.
struct JointDistance {
  double value = 0, sigma = 0;
  int used = 0;  ///< estimates kept
};

inline JointDistance joint_principal_distance(const std::vector<DistancePrior>& estimates) {
  const char* where = "legoland::joint_principal_distance";
  if (estimates.empty()) throw invalid_input(std::string(where) + ": no estimates");
  std::vector<double> values;
  for (const DistancePrior& e : estimates) {
    if (!(e.value > 0) || !(e.sigma > 0) || !std::isfinite(e.value) || !std::isfinite(e.sigma)) {
      throw invalid_input(std::string(where) + ": each estimate needs a positive value and σ");
    }
    values.push_back(e.value);
  }
  std::nth_element(values.begin(), values.begin() + long(values.size() / 2), values.end());
  JointDistance joint;
  joint.value = values[values.size() / 2];
  for (int iteration = 0; iteration < 5; ++iteration) {
    double sw = 0, swc = 0, chi2 = 0;
    int used = 0;
    for (const DistancePrior& e : estimates) {
      if (std::abs(e.value - joint.value) > kDistanceConsistencySigmas * e.sigma) continue;
      const double w = 1 / (e.sigma * e.sigma);
      sw += w;
      swc += w * e.value;
      ++used;
    }
    if (used == 0) break;  // none within: keep the median
    const double mean = swc / sw;
    for (const DistancePrior& e : estimates) {
      if (std::abs(e.value - joint.value) > kDistanceConsistencySigmas * e.sigma) continue;
      chi2 += (e.value - mean) * (e.value - mean) / (e.sigma * e.sigma);
    }
    const double variance_factor = used > 1 ? std::max(1.0, chi2 / (used - 1)) : 1.0;
    joint = {mean, std::sqrt(variance_factor / sw), used};
  }
  if (joint.used == 0) {
    joint.sigma = kAssumedDistanceRelativeSigma * joint.value;
  }
  return joint;
}

/// estimate_camera_with the estimator `method` with its default options.
template <typename S = double>
BasicCameraEstimate<S> estimate_camera(const std::vector<BasicSegment<S>>& segments,
                                       const std::optional<ImageSize>& size, const CameraPrior& prior = CameraPrior(),
                                       Method method = Method::grouping) {
  return estimate_camera_with(segments, size, prior, ManhattanEstimator{method});
}

}  // namespace legoland
}  // namespace rotkit

// The precompiled mode (src/legoland/*.cpp): with
// ROTKIT_LEGOLAND_PRECOMPILED these double versions are declared extern here
// and compiled once in rotkit::legoland_precompiled.
#define ROTKIT_LEGOLAND_CAMERA_ESTIMATE_INSTANTIATIONS(EXTERN) \
  namespace rotkit { \
  namespace legoland { \
  EXTERN template CameraEstimate estimate_camera<double>(const std::vector<Segment>&, const std::optional<ImageSize>&, const CameraPrior&, Method); \
  } \
  }
#ifdef ROTKIT_LEGOLAND_PRECOMPILED
ROTKIT_LEGOLAND_CAMERA_ESTIMATE_INSTANTIATIONS(extern)
#endif
