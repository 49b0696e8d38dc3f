#pragma once
// rotkit::legoland — the principal distance of an uncalibrated camera from the
// vanishing points of its own estimate (Förstner 1999, 4.1.2).
//
// The vanishing points of an estimate are those of a rotation: for the c it
// was computed with they satisfy (p_i − x0)·(p_j − x0) = −c² exactly, so
// they cannot tell c. The free vanishing points of the groups can: each
// group's point alone, the weighted least-squares intersection of its
// segments (erratum 8), which the lines fix whatever c. A point p fixes the
// direction N(p − x0, c), which turns with c unless p is at infinity; c is
// the value at which the free directions are best explained by one
// rotation: Gauss–Newton for the rotation and ln c together
// (fit_principal_distance), each direction weighted by its propagated
// precision plus σ_direction² for what real buildings deviate from
// orthogonality (the noise model of refinement.hpp's fusion). With two
// finite points and x0 this is c² = −(p_i − x0)·(p_j − x0) (4.1.2); three
// overdetermine it; a point at infinity constrains only the rotation. The
// estimate is then recomputed with the new c, which may change the groups,
// until c settles. The orthocentre of 4.1.2
// (interior_orientation_from_vanishing_points) frees the principal point
// too, but on real images one of the three points is usually far away,
// nearly at infinity, and the orthocentre then moves along with that
// point's error, so the principal point is kept.

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "rotkit/constants.hpp"
#include "rotkit/legoland/detail/statistics.hpp"
#include "rotkit/detail/cholesky.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/legoland/horizon.hpp"
#include "rotkit/legoland/detail/frame_fit.hpp"
#include "rotkit/legoland/detail/noise_model.hpp"
#include "rotkit/legoland/vanishing_points.hpp"
#include "rotkit/rotation.hpp"

namespace rotkit {
namespace legoland {

/// How the principal distance of a self-calibrated estimate was found.
struct PrincipalDistanceEstimate {
  bool estimated = false;   ///< false: the initial value was kept (see message)
  double value = 0;         ///< the principal distance used (pixels)
  double sigma = 0;         ///< its propagated standard deviation (NaN if not estimated)
  int vanishing_points = 0; ///< finite free vanishing points used (2 or more)
  int horizontal = 0;       ///< of them, horizontal directions outside the frame (Atlanta world)
  int iterations = 0;       ///< estimates computed
  std::string message;
};

/// Options of estimate_with_principal_distance.
struct SelfCalibrationOptions {
  int max_iterations = 8;
  double tolerance = 1e-3;       ///< stop when c changes by less than this fraction
  /// Accept c only in [min_ratio, max_ratio] × the initial value.
  double min_ratio = 0.1, max_ratio = 10;
  /// The iteration starts from these multiples of the initial value (the
  /// first must be 1); see estimate_with_principal_distance.
  std::vector<double> start_ratios = default_start_ratios();

  /// 1, 0.7 and 1.4. (A function rather than a braced default: GCC 12 at
  /// -O3 warns of a dangling pointer into the initializer list otherwise.)
  static std::vector<double> default_start_ratios() { return std::vector<double>{1.0, 0.7, 1.4}; }

  /// Throws invalid_input for an option outside its range.
  void validate(const char* where) const {
    using rotkit::detail::require_option;
    require_option(max_iterations >= 1, where, "SelfCalibrationOptions::max_iterations", max_iterations, "at least 1");
    require_option(tolerance > 0 && std::isfinite(tolerance), where, "SelfCalibrationOptions::tolerance", tolerance,
                   "finite and positive");
    require_option(min_ratio > 0 && min_ratio <= 1, where, "SelfCalibrationOptions::min_ratio", min_ratio,
                   "in (0, 1]");
    require_option(max_ratio >= 1 && std::isfinite(max_ratio), where, "SelfCalibrationOptions::max_ratio", max_ratio,
                   "finite and ≥ 1");
    require_option(!start_ratios.empty(), where, "SelfCalibrationOptions::start_ratios' size",
                   double(start_ratios.size()), "at least 1 (the first ratio is 1)");
    require_option(start_ratios.front() == 1, where, "SelfCalibrationOptions::start_ratios[0]", start_ratios.front(),
                   "1 (the initial value itself)");
    for (const double r : start_ratios) {
      require_option(r > 0 && std::isfinite(r), where, "SelfCalibrationOptions::start_ratios[i]", r,
                     "finite and positive");
    }
  }
};

namespace detail {

/// Two starts agree when their c differ by less than this fraction.
constexpr double kStartsAgreeRelative = 0.01;

/// In an Atlanta world (horizontal directions beyond the frame, not
/// necessarily orthogonal to each other) the frame's own two horizontal
/// directions need not be orthogonal either. When c is known only through
/// that orthogonality (a level camera: the zenith at infinity tells c
/// nothing; without it the fit's σ of ln c would exceed this), the
/// evidence does not determine c: any two horizontal directions look
/// orthogonal at some c. (Measured on synthetic Atlanta scenes with level
/// cameras: c was 6–105 % wrong with a σ of 0.3–2 %.)
constexpr double kUncheckedOrthogonalityRelativeSigma = 0.3;


/// The principal distance fitted to free vanishing directions.
template <typename S = double>
struct DistanceFit {
  bool ok = false;
  S value = 0;  ///< c (pixels)
  S sigma = 0;  ///< its standard deviation (pixels)
  int finite = 0;    ///< directions used whose vanishing point is finite (they tell c)
  int horizontal = 0;  ///< other horizontal directions used
  /// Not ok because c rested only on an orthogonality that the other
  /// horizontal directions put in doubt (kUncheckedOrthogonalityRelativeSigma).
  bool unchecked_orthogonality = false;
};

/// c and the rotation fitted to the free directions (FreePoint, found at
/// c0): fit_frame with t = ln c free. σ_c = c √(v [N⁻¹]_tt), v the fit's
/// variance_factor (measured: on the YUD training half, LSD ≥ 30 px, the
/// median |c error|/σ_c went from 1.02 to 0.86 with it). Every horizontal
/// direction tells c with the vertical: with the zenith z and the principal
/// point x0, a finite horizontal vanishing point h satisfies
/// (h − x0)·(z − x0) = −c², whatever its angle to the frame. Not ok when
/// fewer than two directions, or when c is not observable (no two finite
/// points: N's Schur complement for t vanishes).
template <typename S = double>
DistanceFit<S> fit_principal_distance(const std::array<FreePoint<S>, 3>& points, const std::array<bool, 3>& have,
                                      const std::vector<FreePoint<S>>& others, const Matrix3<S>& r, int vertical,
                                      detail::NonDeduced<S> c0, detail::NonDeduced<S> direction_sigma) {
  DistanceFit<S> fit;
  const TestedFrameFit<S> tested = fit_frame_tested(points, have, others, r, vertical, direction_sigma, true);
  const FrameFit<S>& frame = tested.fit();
  fit.finite = frame.finite;
  const S information = distance_information(frame);
  if (!(information > 0)) return fit;
  const S factor = variance_factor(frame);
  fit.horizontal = int(std::count(frame.kept.begin(), frame.kept.end(), char(1)));
  const std::size_t a = std::size_t((vertical + 1) % 3), b = std::size_t((vertical + 2) % 3);
  if (tested.orthogonal && fit.horizontal > 0 && have[a] && have[b]) {
    const S free_information = distance_information(tested.unorthogonal);
    if (!(free_information > 0) ||
        std::sqrt(variance_factor(tested.unorthogonal) / free_information) > S(kUncheckedOrthogonalityRelativeSigma)) {
      fit.unchecked_orthogonality = true;
      return fit;
    }
  }
  fit.value = c0 * std::exp(frame.t);
  fit.sigma = fit.value * std::sqrt(factor / information);
  fit.ok = std::isfinite(fit.value) && std::isfinite(fit.sigma);
  return fit;
}

/// The fixed-point iteration from one start: estimate at c, c from the free
/// points, until c settles. `range` is the c the plausibility bounds refer to.
template <typename S, class Estimator>
BasicManhattanEstimate<S> calibrate_from(const std::vector<BasicSegment<S>>& segments, BasicInteriorOrientation<S>& io, Estimator& estimator,
                                 PrincipalDistanceEstimate& info, const SelfCalibrationOptions& options,
                                 detail::NonDeduced<S> range, const char* where) {
  const RefinementOptions& refinement = estimator.refinement();  // the estimator's noise model
  const NoiseModel<S> model(refinement);
  info = PrincipalDistanceEstimate{};
  info.sigma = std::numeric_limits<S>::quiet_NaN();
  BasicManhattanEstimate<S> estimate;
  for (int it = 0; it < options.max_iterations; ++it) {
    estimate = estimator(segments, io);
    ++info.iterations;
    if (!estimate.has_rotation()) {
      info.message = "no estimate at c = " + std::to_string(io.principal_distance) + ": " + estimate.message;
      break;
    }
    const std::vector<Observation<S>> obs = prepare(segments, io, S(estimator.min_length()), where);
    std::vector<int> labels(obs.size());
    for (std::size_t i = 0; i < obs.size(); ++i) labels[i] = estimate.labels[std::size_t(obs[i].index)];
    const Matrix3<S> r = estimate.rotation.as_matrix();
    std::array<FreePoint<S>, 3> points;
    const std::array<bool, 3> have = frame_free_points(obs, labels, estimate, model, true, refinement.max_log10_nfa, points);
    const std::vector<FreePoint<S>> others =
        horizontal_free_points(obs, labels, estimate, Vector3<S>(r.col(vertical_column(r))), model,
                               group_support_at_trial_c(estimate))
            .points;
    const DistanceFit<S> fit = fit_principal_distance(points, have, others, r, vertical_column(r),
                                                      io.principal_distance,
                                                      S(std::sin(refinement.direction_sigma_deg * kDegree)));
    if (!fit.ok) {
      info.message = fit.unchecked_orthogonality
                         ? "c rests only on the frame's two horizontal directions being orthogonal, which the "
                           "other horizontal directions put in doubt (the zenith is too far to tell c): c cannot "
                           "be estimated"
                         : "fewer than two finite vanishing points of directions at known angles (the vertical and a "
                           "horizontal one, or two of the frame): c cannot be estimated";
      break;
    }
    const S c = fit.value;
    if (!(c >= options.min_ratio * range && c <= options.max_ratio * range)) {
      info.message = "the vanishing points give an implausible c = " + std::to_string(c) + " px";
      break;
    }
    info.estimated = true;
    info.vanishing_points = fit.finite;
    info.sigma = fit.sigma;
    info.horizontal = fit.horizontal;
    info.message = "estimated from " + std::to_string(info.vanishing_points) + " vanishing points";
    if (fit.horizontal > 0) {
      info.message += " (" + std::to_string(fit.horizontal) + " of them of horizontal directions outside the frame)";
    }
    if (std::abs(c - io.principal_distance) < options.tolerance * io.principal_distance) break;
    io.principal_distance = c;
    if (it + 1 == options.max_iterations) {
      estimate = estimator(segments, io);
      ++info.iterations;
    }
  }
  info.value = io.principal_distance;
  return estimate;
}

template <typename S = double>
int total_support(const BasicManhattanEstimate<S>& e) {
  return e.has_rotation() ? e.support[0] + e.support[1] + e.support[2] : -1;
}

}  // namespace detail

/// The estimate of `estimator(segments, io)` with the principal distance
/// estimated from the free vanishing points of its groups (see the header
/// comment), keeping io.principal_point. The estimator is a
/// ManhattanEstimator (estimator.hpp) or any type like it: its refinement()
/// is the noise model of the groups' free points too, and segments shorter
/// than its min_length() take no part in them, as in its estimate. A c far from the truth bends the
/// constrained directions so much that a group loses its segments and the
/// iteration can settle on a wrong c; so it is run from several starts
/// (options.start_ratios × io.principal_distance), stopping early when two
/// agree from three vanishing points, and the result supported by the most
/// segments wins — a wrong c
/// cannot fit as many lines to one Manhattan frame. `io` receives the
/// principal distance used, `info` how it was found. When fewer than two
/// finite free vanishing points pair up (e.g. two directions with one point
/// at infinity), the initial value is kept and info.message says why.
/// Throws invalid_input for bad options, interior orientation or segments.
template <typename S, class Estimator>
BasicManhattanEstimate<S> estimate_with_principal_distance(const std::vector<BasicSegment<S>>& segments, BasicInteriorOrientation<S>& io,
                                                   Estimator&& estimator, PrincipalDistanceEstimate& info,
                                                   const SelfCalibrationOptions& options = SelfCalibrationOptions()) {
  const char* where = "legoland::estimate_with_principal_distance";
  options.validate(where);
  detail::check_interior_orientation(io, where);
  const S initial = io.principal_distance;
  BasicManhattanEstimate<S> best;
  PrincipalDistanceEstimate best_info;
  int calls = 0;
  bool have_best = false;
  for (const double ratio : options.start_ratios) {
    BasicInteriorOrientation<S> start = io;
    start.principal_distance = S(ratio) * initial;
    PrincipalDistanceEstimate run;
    BasicManhattanEstimate<S> e = detail::calibrate_from(segments, start, estimator, run, options, initial, where);
    calls += run.iterations;
    if (!run.estimated) {
      // c stays where it started: only the run from the initial value counts
      if (ratio != 1.0) continue;
    }
    const bool agrees = have_best && best_info.vanishing_points >= 3 && run.vanishing_points >= 3 &&
                        std::abs(run.value - best_info.value) < detail::kStartsAgreeRelative * best_info.value;
    if (!have_best || detail::total_support(e) > detail::total_support(best) ||
        (run.estimated && !best_info.estimated)) {
      best = std::move(e);
      best_info = run;
      have_best = true;
    }
    if (agrees) break;
  }
  info = best_info;
  info.iterations = calls;
  if (!info.estimated) info.value = initial;
  io.principal_distance = S(info.value);
  return best;
}

}  // namespace legoland
}  // namespace rotkit
