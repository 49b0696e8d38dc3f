#pragma once
// rotkit::legoland — the search both estimators are (search_manhattan_frame:
// they differ only in where hypotheses come from) and how it ends
// (Förstner 1999, sec. 4.2.2 step 4 and 4.3): the refined candidates are ranked by their evidence, optima the data
// cannot tell apart are averaged, the winner is refined on all segments,
// reduced to the central Voronoi cell of the octahedral group, checked
// against chance (false_alarms.hpp) and given the directions outside its
// frame (other_directions.hpp); and the answers without an estimate.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "rotkit/groups.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/legoland/false_alarms.hpp"
#include "rotkit/legoland/noise_model.hpp"
#include "rotkit/legoland/other_directions.hpp"
#include "rotkit/legoland/refinement.hpp"
#include "rotkit/legoland/vanishing_points.hpp"
#include "rotkit/orthonormalize.hpp"
#include "rotkit/rotation.hpp"

namespace rotkit {
namespace legoland {
namespace detail {

/// A refined candidate and its evidence (evidence_cost, lower is better).
template <typename S = double>
struct Mode {
  Refined<S> refined;
  S evidence;
};

/// A candidate rotation of a search, refined on the scoring segments, with
/// its evidence (0 when the refinement failed).
template <typename S = double>
Mode<S> refined_mode(const std::vector<Observation<S>>& scoring, const detail::NonDeduced<Matrix3<S>>& r0, const NoiseModel<S>& model,
                         const RefinementOptions& options) {
  Refined<S> refined = refine(scoring, r0, model, options);
  const S evidence = refined.ok ? evidence_cost(scoring, refined.r, model, S(options.inlier_prior)) : S(0);
  return {std::move(refined), evidence};
}

/// Optima within this evidence (−2 log likelihood ratio) of the best one
/// are ones the data cannot tell from it (a likelihood ratio of e³ ≈ 20).
constexpr double kModeEvidenceWindow = 6.0;
/// ... when they lie within this angle of it (degrees), in its octahedral
/// class: farther optima are other frames, not the same one's spread.
constexpr double kModeNeighbourhoodDeg = 6.0;
/// Optima closer than this (degrees) are one optimum found twice.
constexpr double kDistinctModeDeg = 0.2;

/// The estimate from the refined candidates of a search. The best evidence
/// wins, unless other distinct optima within `window` of its evidence lie
/// nearby (within 6°, in its octahedral class): then the data do not decide
/// between them, and the estimate is their posterior-weighted mean (weights
/// exp(−Δ/2), Δ the evidence above the best's; a weighted chordal mean), the
/// segments are classified at it, and its covariance is the best optimum's
/// plus the weighted spread of the optima about the mean — the uncertainty a
/// single optimum would hide.
template <typename S = double>
Refined<S> combine_modes(const std::vector<Mode<S>>& modes, const std::vector<Observation<S>>& obs,
                             const NoiseModel<S>& model, detail::NonDeduced<S> window = S(kModeEvidenceWindow)) {
  const Mode<S>* best = nullptr;
  for (const Mode<S>& m : modes) {
    if (m.refined.ok && (!best || m.evidence < best->evidence)) best = &m;
  }
  if (!best) return modes.empty() ? Refined<S>{} : modes.front().refined;
  const auto& octahedral = FiniteGroup<S>::octahedral();
  const Rotation<S> b = Rotation<S>::from_matrix(best->refined.r);
  std::vector<Rotation<S>> rotations;
  std::vector<S> weights;
  for (const Mode<S>& m : modes) {
    const S excess = m.evidence - best->evidence;
    if (!m.refined.ok || excess > window) continue;
    const Rotation<S> r = b * octahedral.reduce(b.inverse() * Rotation<S>::from_matrix(m.refined.r)).rotation;
    if (b.angle_to(r) > S(kModeNeighbourhoodDeg * kDegree)) continue;
    bool seen = false;
    for (const Rotation<S>& q : rotations) seen = seen || q.angle_to(r) < S(kDistinctModeDeg * kDegree);
    if (seen) continue;
    rotations.push_back(r);
    weights.push_back(std::exp(S(-0.5) * excess));
  }
  Refined<S> out = best->refined;
  if (rotations.size() < 2) return out;
  // Their chordal mean, the rotation closest to Σ w R (3.2.1): all lie within
  // 6° of the best, so the sum is far from rank-deficient. (The same optimum
  // as mean_chordal, without its 4×4 eigensolver, the costliest template of
  // a legoland translation unit to compile.)
  Matrix3<S> sum = Matrix3<S>::Zero();
  S total = 0;
  for (std::size_t k = 0; k < rotations.size(); ++k) {
    sum += weights[k] * rotations[k].as_matrix();
    total += weights[k];
  }
  const Rotation<S> mean = orthonormalize(sum);
  out.r = mean.as_matrix();
  out.cost = classify(obs, out.r, model, out.labels);
  out.support = {{0, 0, 0}};
  for (int l : out.labels) {
    if (l > 0) ++out.support[std::size_t(l - 1)];
  }
  Matrix3<S> spread = Matrix3<S>::Zero();
  for (std::size_t k = 0; k < rotations.size(); ++k) {
    const Vector3<S> d = (rotations[k] * mean.inverse()).as_rotation_vector();
    spread += weights[k] * d * d.transpose();
  }
  out.covariance += spread / total;
  return out;
}

/// The estimate from a refinement: R reduced to the central cell of the
/// octahedral group, labels renumbered to the reduced columns, vanishing
/// points, status.
template <typename S = double>
BasicManhattanEstimate<S> finish(const Refined<S>& refined, const std::vector<Observation<S>>& obs,
                                std::size_t segment_count, const BasicInteriorOrientation<S>& io) {
  BasicManhattanEstimate<S> e;
  e.labels.assign(segment_count, 0);
  int found = 0;
  for (int s : refined.support) found += s >= 2 ? 1 : 0;
  e.directions_found = found;
  if (!refined.ok) {
    e.status = found <= 1 ? Status::one_direction_only : Status::no_pronounced_peak;
    e.message = found <= 1 ? "only one direction has support: the rotation about it is not determined"
                           : "the supported directions do not determine the rotation";
    return e;
  }
  const auto reduction = FiniteGroup<S>::octahedral().reduce(Rotation<S>::from_matrix(refined.r));
  e.rotation = reduction.rotation;
  // Column j of R G is ±column π(j) of R: old label π(j) becomes j.
  const Matrix3<S> g = FiniteGroup<S>::octahedral().elements()[reduction.element].as_matrix();
  int renumber[4] = {0, 0, 0, 0};
  for (int j = 0; j < 3; ++j) {
    Eigen::Index old;
    g.col(j).cwiseAbs().maxCoeff(&old);
    renumber[old + 1] = j + 1;
    e.support[std::size_t(j)] = refined.support[std::size_t(old)];
  }
  for (std::size_t i = 0; i < obs.size(); ++i) {
    e.labels[std::size_t(obs[i].index)] = renumber[refined.labels[i]];
  }
  e.covariance = refined.covariance;
  e.sigma0 = refined.sigma0;
  e.vanishing_points = vanishing_points_of(e.rotation, io);
  e.status = Status::ok;
  std::ostringstream out;
  out << found << " directions, " << e.support[0] + e.support[1] + e.support[2] << " of " << segment_count
      << " segments";
  e.message = out.str();
  return e;
}

/// The false-alarm control (false_alarms.hpp) of a finished estimate on the
/// observations `obs` (the longest segments of a search: a choice by length
/// alone, which H0's random orientations do not see, so the NFA stays valid,
/// and a flood of short clutter cannot hide a structure of long segments):
/// its log10 NFA and each direction's; an ok estimate whose
/// frame chance explains as well becomes no_structure (its rotation,
/// covariance and labels withdrawn). An estimate that stands is given the
/// other directions among its background segments.
template <typename S = double>
void check_against_chance(BasicManhattanEstimate<S>& e, const std::vector<Observation<S>>& obs, const NoiseModel<S>& model,
                                 const RefinementOptions& options, const BasicInteriorOrientation<S>& io) {
  if (!e.ok()) return;
  const Matrix3<S> r = e.rotation.as_matrix();
  e.log10_nfa = frame_log10_nfa(obs, r, model);
  for (int k = 0; k < 3; ++k) e.direction_log10_nfa[std::size_t(k)] = direction_log10_nfa(obs, r.col(k), model);
  if (!(e.log10_nfa <= options.max_log10_nfa)) {
    std::ostringstream out;
    out.precision(3);
    out << "random segments explain the frame as well: " << e.directions_found << " directions with "
        << e.support[0] + e.support[1] + e.support[2] << " of " << e.labels.size() << " segments have NFA 10^"
        << e.log10_nfa << " > 10^" << options.max_log10_nfa;
    e.status = Status::no_structure;
    e.message = out.str();
    e.rotation = Rotation<S>::identity();
    e.covariance.setConstant(std::numeric_limits<S>::quiet_NaN());
    e.vanishing_points = {};
    std::fill(e.labels.begin(), e.labels.end(), 0);
    return;
  }
  std::vector<Observation<S>> background;
  for (const Observation<S>& o : obs) {
    if (e.labels[std::size_t(o.index)] == 0) background.push_back(o);
  }
  e.other_directions =
      find_other_directions(background, r, model, io, options.max_other_directions, S(options.max_log10_nfa));
}

/// The estimate of a search whose candidates were refined and ranked on
/// `scoring`, the longest segments (a subset of `obs`, or all of them): the
/// combined modes and, when there are more segments, the winner refined
/// again on all of them, checked against chance on the longest. Ranking on the longest
/// keeps a flood of short clutter from outvoting the structure.
template <typename S = double>
BasicManhattanEstimate<S> finish_search(const std::vector<Mode<S>>& modes, const std::vector<Observation<S>>& scoring,
                                       const std::vector<Observation<S>>& obs, const NoiseModel<S>& model,
                                       const RefinementOptions& options, std::size_t segment_count,
                                       const BasicInteriorOrientation<S>& io) {
  const Refined<S> best = combine_modes(modes, scoring, model);
  // labels go by each observation's index, so either list serves
  BasicManhattanEstimate<S> e = scoring.size() < obs.size() ? finish(refine(obs, best.r, model, options), obs, segment_count, io)
                                                    : finish(best, scoring, segment_count, io);
  check_against_chance(e, scoring, model, options, io);
  return e;
}

/// An estimate without an answer.
template <typename S = double>
BasicManhattanEstimate<S> no_estimate(Status status, const std::string& message, std::size_t segment_count) {
  BasicManhattanEstimate<S> e;
  e.status = status;
  e.message = message;
  e.labels.assign(segment_count, 0);
  return e;
}

/// A number for a message, in its shortest form to 6 significant digits
/// ("10", "0.5", not "10.000000").
inline std::string number_text(double x) {
  std::ostringstream out;
  out << x;
  return out.str();
}

/// The early answer of both searches: too_few_segments when fewer than 4 of
/// the segments are usable (at least min_length px), else nothing.
template <typename S = double>
std::optional<BasicManhattanEstimate<S>> too_few_segments(const std::vector<Observation<S>>& obs, detail::NonDeduced<S> min_length,
                                                         std::size_t segment_count) {
  if (obs.size() >= 4) return std::nullopt;
  return no_estimate<S>(Status::too_few_segments,
                     "need at least 4 segments of at least " + number_text(min_length) + " px, got " +
                         std::to_string(obs.size()),
                     segment_count);
}

/// What a search's hypothesis generator hands back: the refined candidate
/// modes, or (`none` set) the estimate that says why there are none.
template <typename S = double>
struct Hypotheses {
  std::vector<Mode<S>> modes;
  std::optional<BasicManhattanEstimate<S>> none;
};

/// The skeleton that the grouping (4.2) and the sphere clustering (4.3)
/// share; they differ only in where hypotheses come from. The segments are
/// prepared (at least min_length px); with fewer than four the search ends;
/// `generate(scoring, model)` makes and refines hypotheses on the
/// `scoring_count` longest, the `scoring` segments; finish_search ranks
/// them, refines the winner on all segments and checks it against chance.
template <typename S, class Generate>
BasicManhattanEstimate<S> search_manhattan_frame(const std::vector<BasicSegment<S>>& segments, const BasicInteriorOrientation<S>& io,
                                         detail::NonDeduced<S> min_length, int scoring_count, const RefinementOptions& refinement,
                                         const char* where, Generate&& generate) {
  const std::vector<Observation<S>> obs = prepare(segments, io, min_length, where);
  if (auto few = too_few_segments(obs, min_length, segments.size())) return *few;
  const NoiseModel<S> model(refinement);
  const std::vector<Observation<S>> scoring = longest(obs, scoring_count);
  Hypotheses<S> hypotheses = generate(scoring, model);
  if (hypotheses.none) return std::move(*hypotheses.none);
  return finish_search(hypotheses.modes, scoring, obs, model, refinement, segments.size(), io);
}

}  // namespace detail
}  // namespace legoland
}  // namespace rotkit
