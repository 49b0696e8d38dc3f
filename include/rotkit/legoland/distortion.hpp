#pragma once
// rotkit::legoland — the lens's radial distortion κ (the division model of
// camera.hpp) estimated from the lines of one image, jointly with the
// Manhattan frame.
//
// What distortion does to straight edges: it bends them, so the pieces of
// one edge stop being collinear and the segments of one scene direction
// stop meeting in one vanishing point. Undistorted with the right κ, each
// group's segments are concurrent again. The estimate therefore minimises,
// over κ, the groups' concurrency misclosure
//   J(κ) = Σ_k min_p Σ_{i∈C_k} (n_i(κ)·p)² / var r_i(κ)
// (each group's own free vanishing direction p, no orthogonality: real
// buildings are not exactly Manhattan, and κ would absorb their deviation),
// with the labels of the frame fixed; the segments are undistorted at each κ
// (endpoints and covariances). J is a χ² with Σ_k (n_k − 2) − 1 degrees of
// freedom, so σ_κ² = 2 σ̂0² / J''(κ̂), σ̂0² its variance factor (at least 1).
// The labels then come from the frame refined at κ̂ and κ is estimated
// again, until it settles (estimate_with_distortion). A lens that bends nothing
// gives κ̂ ≈ 0 within σ_κ; κ is applied only when it differs from 0
// significantly, so that the estimate of a pinhole image is unchanged.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "rotkit/detail/checks.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/detail/noise_model.hpp"
#include "rotkit/legoland/detail/false_alarms.hpp"
#include "rotkit/legoland/detail/refinement.hpp"
#include "rotkit/legoland/detail/search.hpp"
#include "rotkit/legoland/estimate.hpp"

namespace rotkit {
namespace legoland {

/// Options of estimate_with_distortion.
struct DistortionOptions {
  /// κ is searched in [−max_distortion, max_distortion] (a coarse grid, then
  /// parabolic steps): beyond 0.5 the division model is far from the lenses
  /// it stands for.
  double max_distortion = 0.5;
  /// κ̂ is applied only when |κ̂| / σ_κ exceeds this (the two-sided 1 %
  /// level); else κ = 0 is kept, with σ_κ, and the estimate is the pinhole
  /// one.
  double significance = 2.576;
  /// Vuong's z of the frame at κ̂ against the pinhole frame must reach this
  /// for κ̂ to be applied: 0, the evidence must not speak against κ̂. (κ̂'s
  /// own significance is the test of κ; this one guards against labels
  /// chosen at κ̂ favouring it. Measured: a synthetic scene buried in 20 000
  /// random short segments gave a "significant" κ of −0.05 at z −1.5; true
  /// lenses of κ = −0.034 gave z 0.6 to 2.3, of −0.135 far more.)
  double evidence_z = 0;
  /// Rounds of (the frame refined at κ, κ from its labels) at most; they
  /// stop when κ moves by less than half its σ.
  int max_rounds = 4;

  void validate(const char* where) const {
    using rotkit::detail::require_option;
    require_option(max_distortion > 0 && max_distortion < kMaxDistortion, where, "DistortionOptions::max_distortion",
                   max_distortion, "in (0, 1)");
    require_option(significance >= 0 && std::isfinite(significance), where, "DistortionOptions::significance",
                   significance, "finite and ≥ 0");
    require_option(evidence_z >= 0 && std::isfinite(evidence_z), where, "DistortionOptions::evidence_z", evidence_z,
                   "finite and ≥ 0");
    require_option(max_rounds >= 1, where, "DistortionOptions::max_rounds", double(max_rounds), "at least 1");
  }
};

/// What the lines told of κ.
template <typename S = double>
struct BasicDistortionEstimate {
  /// The lines determine κ (a minimum of J with a finite σ inside the range).
  bool estimated = false;
  /// κ̂ passed both tests of estimate_with_distortion (its σ and the
  /// evidence against the pinhole): `value` was applied.
  bool significant = false;
  S value = 0;  ///< κ̂ (the estimate is at it when significant, else at κ = 0)
  S sigma = std::numeric_limits<S>::quiet_NaN();  ///< σ_κ
  /// Vuong's z of the frame at κ̂ against the pinhole frame (NaN when κ̂
  /// is not significant by its σ, and the test was not needed).
  S evidence_z = std::numeric_limits<S>::quiet_NaN();
  int segments = 0;                               ///< labelled segments used
  int rounds = 0;                                 ///< of estimate_with_distortion
  std::string message;
};
using DistortionEstimate = BasicDistortionEstimate<double>;

namespace detail {

/// Throws invalid_input unless io's distortion radius r₀ is finite and
/// positive (an estimate of κ needs it even where io's κ is 0).
template <typename S>
void require_distortion_radius(const BasicInteriorOrientation<S>& io, const char* where) {
  if (!(io.distortion_radius > 0 && std::isfinite(io.distortion_radius))) {
    rotkit::detail::fail(where, "the distortion radius r₀ (the image's half-diagonal) must be finite and positive");
  }
}

/// J(κ): the concurrency misclosure of the labelled groups (per input
/// segment, 0 background, k = 1..3 the frame's column k) undistorted at κ,
/// each group's variances at the frame r's column k. `used` receives the
/// labelled segments of groups of at least 3 (a group of 2 is always
/// concurrent), `groups` the number of such groups.
template <typename S>
S concurrency_misclosure(const std::vector<BasicSegment<S>>& segments, const std::vector<int>& labels,
                         const BasicInteriorOrientation<S>& io, const Matrix3<S>& r, const NoiseModel<S>& model,
                         S min_length, int& used, int& groups) {
  const std::vector<Observation<S>> obs = prepare(segments, io, min_length, "legoland::estimate_distortion");
  std::vector<int> obs_labels(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) obs_labels[i] = labels[std::size_t(obs[i].index)];
  const DirectionGroups<S> g = directions_alone(obs, obs_labels, r, model);
  S misclosure = 0;
  used = 0;
  groups = 0;
  for (int k = 0; k < 3; ++k) {
    if (g.count[std::size_t(k)] < 3) continue;
    const Vector3<S> p = g.directions.col(k);
    misclosure += p.dot(g.information[std::size_t(k)] * p);
    used += g.count[std::size_t(k)];
    ++groups;
  }
  return misclosure;
}

/// The grid of κ that the searches start from: steps of this over the range.
constexpr double kDistortionGridStep = 0.05;
/// Classifications and Gauss–Newton runs of the frame at each κ of the
/// coarse search.
constexpr int kCoarseDistortionRounds = 1;

/// The coarse search of κ, where the frame's labels are not yet to be
/// trusted (at κ = 0 a strongly bent edge is background): at each κ tried
/// the segments are undistorted, classified against the frame r and the
/// frame refitted (kCoarseDistortionRounds times), and the evidence of the
/// frame (evidence_cost: the segments' log-likelihood ratios of lying along
/// a direction against being background) ranks the κ. The κ tried: a grid
/// of 2 kDistortionGridStep over ±limit, then the best's neighbours at
/// kDistortionGridStep and half of it. The best κ.
template <typename S>
S coarse_distortion(const std::vector<BasicSegment<S>>& segments, BasicInteriorOrientation<S> io, const Matrix3<S>& r,
                    const RefinementOptions& refinement, S min_length, S limit) {
  const NoiseModel<S> model(refinement);
  const S prior = S(refinement.inlier_prior);
  auto evidence_at = [&](S kappa) {
    io.distortion = kappa;
    const std::vector<Observation<S>> obs = prepare(segments, io, min_length, "legoland::estimate_with_distortion");
    Matrix3<S> q = r;
    std::vector<int> labels;
    for (int round = 0; round < kCoarseDistortionRounds; ++round) {
      classify(obs, q, model, labels);
      q = gauss_newton(obs, labels, q, model, kCoarseIterations);
    }
    return evidence_cost(obs, q, model, prior);
  };
  S step = S(2 * kDistortionGridStep);
  const int half = int(std::floor(limit / step + S(1e-9)));
  S best = 0, best_cost = evidence_at(0);
  for (int i = -half; i <= half; ++i) {
    if (i == 0) continue;
    const S kappa = S(i) * step, cost = evidence_at(kappa);
    if (cost < best_cost) best_cost = cost, best = kappa;
  }
  for (int level = 0; level < 2; ++level) {
    step /= 2;
    const S centre = best;
    for (const S kappa : {centre - step, centre + step}) {
      if (!(std::abs(kappa) <= limit)) continue;
      const S cost = evidence_at(kappa);
      if (cost < best_cost) best_cost = cost, best = kappa;
    }
  }
  return best;
}

/// Parabolic steps, at most, the κ step at which they stop, and the step of
/// the central differences that give σ_κ (J is nearly quadratic over it).
constexpr int kDistortionNewtonSteps = 8;
constexpr double kDistortionTolerance = 1e-5;
constexpr double kDistortionProbe = 0.01;

/// κ minimising J over the labelled segments (labels per input segment) at
/// the frame r, from `start` (and the grid over ±limit first when `grid`),
/// and its σ (see the header comment).
template <typename S>
BasicDistortionEstimate<S> distortion_from_labels(const std::vector<BasicSegment<S>>& segments,
                                                  const std::vector<int>& labels, const Matrix3<S>& r,
                                                  BasicInteriorOrientation<S> at, const NoiseModel<S>& model,
                                                  S min_length, S start, S limit, bool grid) {
  BasicDistortionEstimate<S> out;
  // only the labelled segments enter J: they are undistorted again at each κ
  std::vector<BasicSegment<S>> labelled;
  std::vector<int> labelled_labels;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    if (labels[i] <= 0) continue;
    labelled.push_back(segments[i]);
    labelled_labels.push_back(labels[i]);
  }
  int used = 0, groups = 0;
  auto misclosure = [&](S kappa) {
    at.distortion = kappa;
    return concurrency_misclosure(labelled, labelled_labels, at, r, model, min_length, used, groups);
  };
  S best = std::clamp(start, -limit, limit), best_j = misclosure(best);
  if (grid) {
    // J is smooth but need not be convex far from its minimum
    const S step = S(kDistortionGridStep);
    for (S kappa = -limit; kappa <= limit + step / 2; kappa += step) {
      const S j = misclosure(kappa);
      if (j < best_j) best_j = j, best = kappa;
    }
  }
  // parabolic (Newton) steps on central differences, the step shrinking
  S h = S(2 * kDistortionProbe);
  for (int step = 0; step < kDistortionNewtonSteps; ++step) {
    const S minus = misclosure(std::max(-limit, best - h)), plus = misclosure(std::min(limit, best + h));
    const S centre = misclosure(best);
    const S curvature = (plus - 2 * centre + minus) / (h * h);
    if (!(curvature > 0)) break;
    const S move = std::clamp(-(plus - minus) / (2 * h) / curvature, -2 * h, 2 * h);
    best = std::clamp(best + move, -limit, limit);
    if (std::abs(move) < S(kDistortionTolerance)) break;
    h = std::max(std::abs(move), S(10 * kDistortionTolerance));
  }
  best_j = misclosure(best);
  out.segments = used;
  const int redundancy = used - 2 * groups - 1;
  if (groups < 2 || redundancy < 1) {
    out.message = "fewer than two groups of three segments: the distortion is not estimated";
    return out;
  }
  const S probe = S(kDistortionProbe);
  const S j_minus = misclosure(best - probe), j_plus = misclosure(best + probe);
  const S curvature = (j_plus - 2 * best_j + j_minus) / (probe * probe);
  const S variance_factor = std::max(S(1), best_j / (S(redundancy) * model.truncation));
  out.value = best;
  out.sigma = curvature > 0 ? std::sqrt(2 * variance_factor / curvature) : std::numeric_limits<S>::quiet_NaN();
  out.estimated = std::isfinite(out.sigma) && std::abs(best) < limit;
  out.message = out.estimated ? "κ from the concurrency of " + std::to_string(used) + " segments in " +
                                    std::to_string(groups) + " groups"
                              : "the lines do not determine the distortion within ±" + number_text(double(limit));
  return out;
}

/// The labels of a refinement (per observation) per input segment (0 for
/// those prepare left out).
template <typename S>
std::vector<int> input_labels(const std::vector<Observation<S>>& obs, const std::vector<int>& labels, std::size_t n) {
  std::vector<int> out(n, 0);
  for (std::size_t i = 0; i < obs.size(); ++i) out[std::size_t(obs[i].index)] = labels[i];
  return out;
}

/// Vuong's z (search.hpp, vuong_z) of the frame r1 with the segments
/// undistorted at io1 against the frame r0 at io0, on the segments both
/// keep: each segment's log-likelihood ratio of lying along the frame
/// against being background (frame_log_likelihoods) is a ratio of two
/// densities of the same observation, so the lens's change of variables
/// cancels in it and the two κ compare on the same footing.
template <typename S>
S distortion_vuong_z(const std::vector<BasicSegment<S>>& segments, const BasicInteriorOrientation<S>& io1,
                     const Matrix3<S>& r1, const BasicInteriorOrientation<S>& io0, const Matrix3<S>& r0,
                     const NoiseModel<S>& model, S min_length) {
  const char* where = "legoland::estimate_with_distortion";
  const std::vector<Observation<S>> obs1 = prepare(segments, io1, min_length, where),
                                    obs0 = prepare(segments, io0, min_length, where);
  const std::vector<S> l1 = frame_log_likelihoods(obs1, r1, model), l0 = frame_log_likelihoods(obs0, r0, model);
  std::vector<S> at0(segments.size(), std::numeric_limits<S>::quiet_NaN());
  for (std::size_t i = 0; i < obs0.size(); ++i) at0[std::size_t(obs0[i].index)] = l0[i];
  std::vector<S> a, b;
  for (std::size_t i = 0; i < obs1.size(); ++i) {
    const S other = at0[std::size_t(obs1[i].index)];
    if (!std::isfinite(other)) continue;
    a.push_back(l1[i]);
    b.push_back(other);
  }
  return a.empty() ? S(0) : vuong_z(a, b);
}

}  // namespace detail

/// κ from the segments labelled by the Manhattan estimate `e` (labels
/// fixed), at e's frame and io's principal point and c (io.distortion is
/// ignored; io.distortion_radius is r₀): the minimum of J(κ) (see the
/// header comment) and its σ. Not `estimated` when e has no rotation,
/// fewer than two groups of three segments, or J has no minimum with a
/// finite σ inside ±options.max_distortion. `significant` and `rounds` are
/// left to estimate_with_distortion. Throws invalid_input for bad options,
/// interior orientation, or labels that are not e's of these segments.
template <typename S = double>
BasicDistortionEstimate<S> estimate_distortion(const std::vector<BasicSegment<S>>& segments,
                                               const BasicManhattanEstimate<S>& e,
                                               const BasicInteriorOrientation<S>& io,
                                               const RefinementOptions& refinement, detail::NonDeduced<S> min_length,
                                               const DistortionOptions& options = DistortionOptions()) {
  const char* where = "legoland::estimate_distortion";
  options.validate(where);
  refinement.validate(where);
  BasicInteriorOrientation<S> at = io;
  at.distortion = 0;
  detail::check_interior_orientation(at, where);
  detail::require_distortion_radius(io, where);
  BasicDistortionEstimate<S> out;
  if (!e.has_rotation()) {
    out.message = "no frame to estimate the distortion with";
    return out;
  }
  if (e.labels.size() != segments.size()) {
    rotkit::detail::fail(where, "the estimate has " + std::to_string(e.labels.size()) + " labels for " +
                                    std::to_string(segments.size()) + " segments (not its segments)");
  }
  return detail::distortion_from_labels(segments, e.labels, Matrix3<S>(e.rotation.as_matrix()), at,
                                        detail::NoiseModel<S>(refinement), S(min_length), S(0),
                                        S(options.max_distortion), true);
}

/// The Manhattan estimate of `segments` by `estimator(segments, io)` with
/// κ estimated from its lines:
///  1. the estimate at io with κ = 0 (io.distortion is ignored);
///  2. the coarse κ where that frame has the most evidence
///     (detail::coarse_distortion: at κ = 0 a strongly bent edge is
///     background, so its labels cannot find κ alone);
///  3. rounds of: the frame refined at κ (its labels reclassified), κ from
///     those labels (J's minimum, with σ_κ), until κ moves by less than
///     σ_κ / 2 or options.max_rounds;
///  4. κ is applied when it is significant: |κ̂| > options.significance σ_κ,
///     and Vuong's z of the frame at κ̂ against the pinhole frame reaches
///     options.evidence_z (detail::distortion_vuong_z: clutter, which fits
///     one κ as well as another, cannot make a κ, though labels chosen at a
///     κ favour it); then the estimate at κ̂, else the pinhole estimate.
/// `io.distortion` receives the κ applied (or 0); `info` says what the lines
/// told. io.distortion_radius must be r₀. `at_pinhole`, when given, is the
/// estimator's estimate at io with κ = 0 (then not computed again). Throws
/// invalid_input for bad options or interior orientation.
template <typename S, class Estimator>
BasicManhattanEstimate<S> estimate_with_distortion(const std::vector<BasicSegment<S>>& segments,
                                                   BasicInteriorOrientation<S>& io, Estimator&& estimator,
                                                   BasicDistortionEstimate<S>& info,
                                                   const DistortionOptions& options = DistortionOptions(),
                                                   const BasicManhattanEstimate<S>* at_pinhole = nullptr) {
  const char* where = "legoland::estimate_with_distortion";
  options.validate(where);
  io.distortion = 0;
  detail::check_interior_orientation(io, where);
  detail::require_distortion_radius(io, where);
  BasicManhattanEstimate<S> pinhole = at_pinhole ? *at_pinhole : estimator(segments, io);
  info = BasicDistortionEstimate<S>();
  if (!pinhole.has_rotation()) {
    info.message = "no frame to estimate the distortion with";
    return pinhole;
  }
  const RefinementOptions& refinement = estimator.refinement();
  const detail::NoiseModel<S> model(refinement);
  const S min_length = S(estimator.min_length()), limit = S(options.max_distortion);
  const Matrix3<S> r0 = pinhole.rotation.as_matrix();
  BasicInteriorOrientation<S> at = io;
  S kappa = detail::coarse_distortion(segments, at, r0, refinement, min_length, limit);
  Matrix3<S> r = r0;
  for (int round = 1; round <= options.max_rounds; ++round) {
    at.distortion = kappa;
    const std::vector<detail::Observation<S>> obs = detail::prepare(segments, at, min_length, where);
    const detail::Refined<S> refined = detail::refine(obs, r, model, refinement);
    if (!refined.ok) break;
    BasicDistortionEstimate<S> next = detail::distortion_from_labels(
        segments, detail::input_labels(obs, refined.labels, segments.size()), refined.r, at, model, min_length,
        kappa, limit, false);
    next.rounds = round;
    info = next;
    if (!next.estimated) break;
    r = refined.r;
    const bool settled = std::abs(next.value - kappa) < next.sigma / 2;
    kappa = next.value;
    if (settled) break;
  }
  if (info.estimated && std::abs(info.value) > S(options.significance) * info.sigma) {
    at.distortion = info.value;
    const S z = detail::distortion_vuong_z(segments, at, r, io, r0, model, min_length);
    info.evidence_z = z;
    info.significant = z >= S(options.evidence_z);
    if (!info.significant) {
      info.message += "; the evidence speaks against it: Vuong's z of its frame against the pinhole's is " +
                      detail::number_text(double(z));
    }
  }
  if (!info.significant) return pinhole;
  io.distortion = info.value;
  // a search of its own at κ: where the lens bent the lines, the pinhole's
  // search may have found another frame (finishing its frames at κ instead
  // left 2.9° at the 90th percentile of the York Urban windows through a
  // κ = −0.135 lens, against 0.9°)
  BasicManhattanEstimate<S> e = estimator(segments, io);
  if (e.has_rotation()) return e;
  io.distortion = 0;
  info.significant = false;
  info.message += "; no estimate at κ: the pinhole's kept";
  return pinhole;
}

}  // namespace legoland
}  // namespace rotkit
