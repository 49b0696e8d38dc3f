#pragma once
// rotkit::legoland — what both Manhattan estimators return (ManhattanEstimate,
// with its Status) and the options of the noise model, the refinement and
// the false-alarm control that they share.

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "rotkit/detail/checks.hpp"
#include "rotkit/rotation.hpp"

namespace rotkit {
namespace legoland {

/// Why an estimate exists or not.
enum class Status {
  ok,                  ///< an estimate with at least two supported directions
  too_few_segments,    ///< fewer usable segments than two per direction
  no_pronounced_peak,  ///< no histogram or accumulator peak stood out
  one_direction_only,  ///< only one direction found: the rotation about it is free
  no_structure,        ///< the segments are explained as well by random directions (false_alarms.hpp)
  /// Another distinct frame (not related to the best by the octahedral
  /// group) is not rejected by the evidence test (search.hpp,
  /// weigh_competing_frames): the estimate carries the best frame as its
  /// rotation, and the others in `alternatives`.
  ambiguous,
};

inline const char* to_string(Status s) {
  switch (s) {
    case Status::ok:
      return "ok";
    case Status::too_few_segments:
      return "too_few_segments";
    case Status::no_pronounced_peak:
      return "no_pronounced_peak";
    case Status::one_direction_only:
      return "one_direction_only";
    case Status::no_structure:
      return "no_structure";
    case Status::ambiguous:
      return "ambiguous";
  }
  return "unknown";
}

/// A vanishing direction outside the Manhattan frame with support of its own
/// (Atlanta world: a second building, a fence, a path), found among the
/// segments the frame leaves to the background.
template <typename S = double>
struct BasicOtherDirection {
  Vector3<S> direction;        ///< unit, camera frame
  Vector3<S> vanishing_point;  ///< K d, homogeneous with w ≥ 0 (w = 0: at infinity)
  std::vector<int> segments;        ///< indices of its segments in the input
  S log10_nfa;                 ///< its evidence against random directions (≤ 0 to be reported)
  /// Angles (degrees) to the frame's three directions, in the order of the
  /// rotation's columns.
  std::array<S, 3> angle_to_frame_deg;
};
using OtherDirection = BasicOtherDirection<double>;

/// A competing frame of an ambiguous estimate: a Manhattan frame distinct
/// from the estimate's rotation (beyond the octahedral group and the
/// neighbourhood of one optimum), refined on the same segments, whose
/// evidence the test could not reject against the best frame's.
template <typename S = double>
struct BasicAlternative {
  Rotation<S> rotation;    ///< the central-cell representative, as the estimate's
  Matrix3<S> covariance;   ///< of the left error δ, as the estimate's
  S log10_nfa;             ///< its evidence against random directions (false_alarms.hpp)
  /// log10 of the Bayes factor of this frame against the best one,
  /// log10 NFA_best − log10 NFA_this: ≤ 0.
  S log10_ratio;
  /// Vuong's statistic of the best frame against this one (search.hpp,
  /// vuong_z): below RefinementOptions::ambiguity_z, else this frame
  /// would have been rejected.
  S z;
  std::array<int, 3> support;  ///< segments per column of `rotation`
};
using Alternative = BasicAlternative<double>;

/// A Manhattan estimate: the rotation whose columns are the three
/// scene directions in the camera frame, reported as the representative of
/// its octahedral class closest to the identity.
template <typename S = double>
struct BasicManhattanEstimate {
  Status status = Status::too_few_segments;
  std::string message;
  Rotation<S> rotation;
  /// Covariance of the left error δ (R̂ = exp([δ]×) R, camera frame), scaled
  /// by the estimated variance factor; invariant under the octahedral
  /// ambiguity. NaN when there is no estimate.
  Matrix3<S> covariance = Matrix3<S>::Constant(std::numeric_limits<S>::quiet_NaN());
  /// K r_k for the columns r_k, homogeneous with w ≥ 0 (w = 0: at infinity).
  std::array<Vector3<S>, 3> vanishing_points{};
  /// Per input segment: 0 background (or unusable), k = 1..3 column k.
  std::vector<int> labels;
  /// Directions with at least two segments.
  int directions_found = 0;
  /// Diagnostics: segments per direction, and the estimated standard
  /// deviation of unit weight (≈ 1 when the a-priori noise model fits).
  std::array<int, 3> support{{0, 0, 0}};
  S sigma0 = std::numeric_limits<S>::quiet_NaN();
  /// The evidence (false_alarms.hpp): log10 of the number of false alarms of
  /// the frame, the expected number of frames as well supported in as many
  /// random segments; ok needs ≤ RefinementOptions::max_log10_nfa. Set for
  /// ok and no_structure, NaN otherwise. And each direction's alone.
  S log10_nfa = std::numeric_limits<S>::quiet_NaN();
  std::array<S, 3> direction_log10_nfa{{std::numeric_limits<S>::quiet_NaN(),
                                             std::numeric_limits<S>::quiet_NaN(),
                                             std::numeric_limits<S>::quiet_NaN()}};
  /// Well-supported vanishing directions outside the frame, best first.
  std::vector<BasicOtherDirection<S>> other_directions;
  /// Status::ambiguous: the competing frames, best first (empty otherwise).
  std::vector<BasicAlternative<S>> alternatives;

  bool ok() const { return status == Status::ok; }
  /// ok or ambiguous: rotation, covariance, labels and vanishing points are
  /// those of the best frame.
  bool has_rotation() const { return status == Status::ok || status == Status::ambiguous; }
};
using ManhattanEstimate = BasicManhattanEstimate<double>;

/// Options of the classification and the refinement, shared by both estimators.
struct RefinementOptions {
  /// Endpoint noise σ (pixels, per coordinate) of the noise model
  /// (noise_model.hpp);
  /// 0.5 suits LSD segments of real images (hand-clicked endpoints, ~1).
  double endpoint_sigma = 0.5;
  /// The factor by which a segment's own covariance (Segment::covariance,
  /// from the refit on the image gradient) is multiplied in the noise model:
  /// the a-priori variance factor of the refit on real photographs, what a
  /// line fit to one edge does not see (JPEG blocks, edges that are not
  /// ideal steps). 2.4 is its maximum-likelihood estimate, jointly with the
  /// model floor (0.225°, where 0.2° is kept), from the 11 953 inlier
  /// residuals of the refitted LSD segments of the York Urban training
  /// half, each about its direction re-estimated from its own group; 1 for
  /// synthetic edges, where the refit's covariance is honest as it is.
  double covariance_scale = 2.4;
  /// σ_model (degrees): the model-error floor of a residual's deviation
  /// (lens distortion, edges that are not quite straight).
  double model_sigma_deg = 0.2;
  /// σ_direction (degrees): how far each scene direction may deviate from
  /// the orthogonal triple (real buildings are not exactly Manhattan). When
  /// > 0, the rotation is finally fused from the three vanishing directions,
  /// each estimated alone with its covariance plus σ_direction² — so that a
  /// direction with many segments no longer dictates the others through the
  /// orthogonality constraint. 0: the joint estimate only. The defaults of
  /// σ_model and σ_direction were chosen on the training half of the York
  /// Urban Database (a flat optimum: 0.4–1.0° and 0.1–0.3° change the median
  /// error by ≤ 0.05°); synthetic, exactly Manhattan data want both 0.
  double direction_sigma_deg = 0.6;
  /// Fuse with σ_direction only when the directions' misclosure with
  /// orthogonality is significant (χ² test at 95 %; refinement.hpp,
  /// fuse_directions). For scenes known to be exactly orthogonal: it makes
  /// their covariance honest (synthetic protocol: median NEES 0.5 → 2.5),
  /// but real buildings' deviations often pass the test and the joint
  /// estimate is then overconfident (YUD LSD ≥ 20 px: median NEES 2.1 →
  /// 8.2), so it is off by default: the fusion is always done.
  bool test_orthogonality = false;
  /// A segment belongs to direction k when |z_k| ≤ this (and is the
  /// smallest of the three); else it is background (C0).
  double inlier_threshold = 3.0;
  /// γ: the prior probability that a segment lies along one of the three
  /// directions, in the evidence that ranks hypotheses (evidence_cost).
  double inlier_prior = 0.5;
  /// Refinement starts by grouping segments within this angle (degrees) of
  /// the hypothesis' directions: about the precision of a hypothesis.
  double start_tolerance_deg = 1.5;
  /// Gauss–Newton iterations per classification, and reclassifications.
  int max_iterations = 15;
  int max_reclassifications = 10;
  /// The false-alarm control: an estimate is ok only when its log10 NFA is
  /// at most this (0: fewer than one frame as well supported expected in
  /// random segments); else Status::no_structure.
  double max_log10_nfa = 0;
  /// Other directions (outside the frame) reported at most, each needing a
  /// log10 NFA ≤ max_log10_nfa among the background segments.
  int max_other_directions = 3;
  /// The test between competing frames (search.hpp, weigh_competing_frames):
  /// the distinct frames the search found are refined and ranked by their
  /// evidence, and the best must beat every other by Vuong's test at this z
  /// (the sum of the segments' log-likelihood ratios of the two frames over
  /// its standard error); a frame it does not beat makes the estimate
  /// ambiguous. 2.326: the one-sided 1 % level. +inf lists every distinct
  /// frame found; 0 turns the weighing off (the estimate of the best search
  /// mode, never ambiguous).
  double ambiguity_z = 2.326;
  /// Competing frames weighed (refined on all segments) at most.
  int max_alternatives = 3;

  /// Throws invalid_input for an option outside its range (an estimator
  /// would otherwise answer a status, e.g. no_structure, for its own options).
  void validate(const char* where) const {
    using rotkit::detail::require_option;
    using rotkit::detail::finite_positive;
    using rotkit::detail::finite_non_negative;
    require_option(finite_non_negative(endpoint_sigma), where, "RefinementOptions::endpoint_sigma", endpoint_sigma,
                   "finite and ≥ 0");
    require_option(finite_positive(covariance_scale), where, "RefinementOptions::covariance_scale", covariance_scale,
                   "finite and positive");
    require_option(finite_non_negative(model_sigma_deg), where, "RefinementOptions::model_sigma_deg", model_sigma_deg,
                   "finite and ≥ 0");
    require_option(finite_non_negative(direction_sigma_deg), where, "RefinementOptions::direction_sigma_deg",
                   direction_sigma_deg, "finite and ≥ 0");
    require_option(finite_positive(inlier_threshold), where, "RefinementOptions::inlier_threshold", inlier_threshold,
                   "finite and positive");
    require_option(inlier_prior > 0 && inlier_prior < 1, where, "RefinementOptions::inlier_prior", inlier_prior,
                   "in (0, 1): a share of the segments, neither none nor all");
    require_option(finite_positive(start_tolerance_deg), where, "RefinementOptions::start_tolerance_deg",
                   start_tolerance_deg, "finite and positive");
    require_option(max_iterations >= 1, where, "RefinementOptions::max_iterations", max_iterations, "at least 1");
    require_option(max_reclassifications >= 0, where, "RefinementOptions::max_reclassifications",
                   max_reclassifications, "≥ 0");
    require_option(!std::isnan(max_log10_nfa), where, "RefinementOptions::max_log10_nfa", max_log10_nfa,
                   "a number (+inf turns the false-alarm control off)");
    require_option(max_other_directions >= 0, where, "RefinementOptions::max_other_directions", max_other_directions,
                   "≥ 0");
    require_option(ambiguity_z >= 0, where, "RefinementOptions::ambiguity_z", ambiguity_z,
                   "≥ 0 (0: no test, +inf: every frame found competes)");
    require_option(max_alternatives >= 0, where, "RefinementOptions::max_alternatives", max_alternatives, "≥ 0");
  }
};

}  // namespace legoland
}  // namespace rotkit
