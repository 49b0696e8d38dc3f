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

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "rotkit/detail/cholesky.hpp"
#include "rotkit/groups.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/legoland/detail/false_alarms.hpp"
#include "rotkit/legoland/detail/noise_model.hpp"
#include "rotkit/legoland/detail/other_directions.hpp"
#include "rotkit/legoland/detail/refinement.hpp"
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

/// The refined mode of the best evidence, or null when none refined.
template <typename S>
const Mode<S>* best_mode(const std::vector<Mode<S>>& modes) {
  const Mode<S>* best = nullptr;
  for (const Mode<S>& m : modes) {
    if (m.refined.ok && (!best || m.evidence < best->evidence)) best = &m;
  }
  return best;
}

/// b's representative, among its 24 relabellings b G, closest to a.
template <typename S>
Rotation<S> nearest_relabelling(const Rotation<S>& a, const Rotation<S>& b) {
  return a * FiniteGroup<S>::octahedral().reduce(a.inverse() * b).rotation;
}

/// Whether the refined mode m is one of the optima the data cannot tell
/// from the best one, b (its rotation `b_rotation`), in combine_modes' sense:
/// its evidence within `window` of b's and its rotation, in b's octahedral
/// class (returned in `near`), within kModeNeighbourhoodDeg of b's.
template <typename S>
bool in_spread_of_best(const Mode<S>& m, const Mode<S>& b, const Rotation<S>& b_rotation, S window, Rotation<S>& near) {
  if (!m.refined.ok || m.evidence - b.evidence > window) return false;
  near = nearest_relabelling(b_rotation, Rotation<S>::from_matrix(m.refined.r));
  return b_rotation.angle_to(near) <= S(kModeNeighbourhoodDeg * kDegree);
}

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
  const Mode<S>* best = best_mode(modes);
  if (!best) return modes.empty() ? Refined<S>{} : modes.front().refined;
  const Rotation<S> b = Rotation<S>::from_matrix(best->refined.r);
  std::vector<Rotation<S>> rotations;
  std::vector<S> weights;
  for (const Mode<S>& m : modes) {
    Rotation<S> r;
    if (!in_spread_of_best(m, *best, b, S(window), r)) continue;
    const S excess = m.evidence - best->evidence;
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
  out.statistical_covariance += spread / total;
  return out;
}

/// The labels of a frame R in the columns of R G, G (≈ a signed permutation,
/// e.g. Rᵀ R' for a relabelling R' of R): column j of R G is ±column π(j)
/// of R, so old label π(j) becomes j; entry 0, the background, stays 0.
template <typename S>
std::array<int, 4> column_renumbering(const Matrix3<S>& g) {
  std::array<int, 4> renumber{{0, 0, 0, 0}};
  for (int j = 0; j < 3; ++j) {
    Eigen::Index old;
    g.col(j).cwiseAbs().maxCoeff(&old);
    renumber[std::size_t(old + 1)] = j + 1;
  }
  return renumber;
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
  const std::array<int, 4> renumber =
      column_renumbering(Matrix3<S>(FiniteGroup<S>::octahedral().elements()[reduction.element].as_matrix()));
  for (std::size_t old = 0; old < 3; ++old) e.support[std::size_t(renumber[old + 1] - 1)] = refined.support[old];
  for (std::size_t i = 0; i < obs.size(); ++i) {
    e.labels[std::size_t(obs[i].index)] = renumber[std::size_t(refined.labels[i])];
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

/// The observations an estimate labels background.
template <typename S>
std::vector<Observation<S>> background_of(const BasicManhattanEstimate<S>& e, const std::vector<Observation<S>>& obs) {
  std::vector<Observation<S>> background;
  for (const Observation<S>& o : obs) {
    if (e.labels[std::size_t(o.index)] == 0) background.push_back(o);
  }
  return background;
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
  if (!e.has_rotation()) return;
  const Matrix3<S> r = e.rotation.as_matrix();
  // (weigh_competing_frames already computed it on the same observations)
  if (std::isnan(e.log10_nfa)) e.log10_nfa = frame_log10_nfa(obs, r, model);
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
    e.alternatives.clear();
    std::fill(e.labels.begin(), e.labels.end(), 0);
    return;
  }
  e.other_directions = find_other_directions(background_of(e, obs), r, model, io, options.max_other_directions,
                                             S(options.max_log10_nfa));
}

/// Two frames are distinct when one direction of one lies farther than this
/// (degrees) from the corresponding direction of the other (in the closest
/// of the 24 relabellings): beyond what a real building's deviation from
/// orthogonality explains (σ_direction 0.6°, RefinementOptions, at 5σ), so
/// the two explain different lines, not the same lines a little apart ...
constexpr double kDistinctFrameDeg = 3.0;
/// ... when their difference is also beyond both covariances: δᵀ (Σ_a +
/// Σ_b)⁻¹ δ above the 99.9 % quantile of χ² with 3 degrees of freedom.
constexpr double kChi2Quantile999Dof3 = 16.266;
/// The margin (in z) of the screen of weigh_competing_frames: refining a
/// candidate on all segments moves its z by far less.
constexpr double kCompetitorScreenZ = 1.0;

/// Whether column k of rb lies more than kDistinctFrameDeg from column k
/// of ra (rb relabelled to ra: nearest_relabelling).
template <typename S>
bool direction_differs(const Matrix3<S>& ra, const Matrix3<S>& rb, int k) {
  return ra.col(k).dot(rb.col(k)) < S(std::cos(kDistinctFrameDeg * kDegree));
}

/// Whether two frames (rotations with the covariances of their left errors,
/// which the octahedral group leaves alone) are distinct: a direction of b,
/// in the closest of its 24 relabellings, more than kDistinctFrameDeg from
/// a's, and the difference of the rotations beyond both covariances (when
/// they are known).
template <typename S>
bool distinct_frames(const Rotation<S>& a, const Matrix3<S>& covariance_a, const Rotation<S>& b,
                     const Matrix3<S>& covariance_b) {
  const Rotation<S> near = nearest_relabelling(a, b);
  const Matrix3<S> ra = a.as_matrix(), rb = near.as_matrix();
  if (!(direction_differs(ra, rb, 0) || direction_differs(ra, rb, 1) || direction_differs(ra, rb, 2))) return false;
  const Vector3<S> d = (near * a.inverse()).as_rotation_vector();
  const Matrix3<S> sum = covariance_a + covariance_b;
  Vector3<S> x;
  if (!sum.allFinite() || !rotkit::detail::cholesky_solve<S, 3>(sum, d, x)) return true;
  return d.dot(x) > S(kChi2Quantile999Dof3);
}

/// Vuong's test (Vuong 1989, "Likelihood ratio tests for model selection
/// and non-nested hypotheses") of frame a against frame b on the same
/// segments: with l_i the difference of segment i's log-likelihoods under
/// the two (frame_log_likelihoods), z = Σ l_i / (√n ω̂), ω̂² the variance of
/// the l_i. When the two frames explain the image equally well, z is
/// standard normal; a large z says a is better. The Bayes factor Σ l_i alone
/// would call a decided whenever its segments add up to more, though the
/// segments are not independent (pieces of one edge, a row of windows) and
/// a few long ones can carry it: the spread of the l_i says how far the sum
/// can be trusted. +inf when every l_i is the same positive number.
template <typename S>
S vuong_z(const std::vector<S>& a, const std::vector<S>& b) {
  const std::size_t n = a.size();
  S sum = 0, sum2 = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const S l = a[i] - b[i];
    sum += l;
    sum2 += l * l;
  }
  const S variance = sum2 / S(n) - (sum / S(n)) * (sum / S(n));
  if (!(variance > 0)) return sum > 0 ? std::numeric_limits<S>::infinity() : S(0);
  return sum / std::sqrt(S(n) * variance);
}

/// Whether frame b is a frame of its own beside frame a: two of b's
/// directions (in the relabelling closest to a) that lie more than
/// kDistinctFrameDeg from a's beat chance (direction_log10_nfa ≤
/// max_log10_nfa) on the segments a leaves to the background. A second
/// building turned about the shared vertical, or a pavement pattern, does;
/// a single direction beside a's frame (a fence's rails, a path: an Atlanta
/// world's other horizontal, reported in other_directions) does not, nor a
/// frame made of a's directions and lines that chance lined up.
template <typename S>
bool holds_own_frame(const Rotation<S>& a, const Rotation<S>& b, const std::vector<Observation<S>>& background,
                     const NoiseModel<S>& model, S max_log10_nfa) {
  const Matrix3<S> ra = a.as_matrix(), rb = nearest_relabelling(a, b).as_matrix();
  int own = 0;
  for (int k = 0; k < 3; ++k) {
    if (direction_differs(ra, rb, k) && direction_log10_nfa(background, Vector3<S>(rb.col(k)), model) <= max_log10_nfa) {
      ++own;
    }
  }
  return own >= 2;
}

/// The screen of a candidate frame (as the scoring segments refined it, at
/// rotation r) before its refinement on all segments: one that chance
/// explains, or one with less evidence than e that holds no frame of its own
/// beside e or that e beats by Vuong's test with kCompetitorScreenZ to
/// spare, can neither win nor compete. e_background and e_likelihoods are
/// e's on the scoring segments.
template <typename S>
bool screened_out(const BasicManhattanEstimate<S>& e, const std::vector<Observation<S>>& e_background,
                  const std::vector<S>& e_likelihoods, const Matrix3<S>& r, const std::vector<Observation<S>>& scoring,
                  const NoiseModel<S>& model, const RefinementOptions& options) {
  const S candidate_nfa = frame_log10_nfa(scoring, r, model);
  if (!(candidate_nfa <= S(options.max_log10_nfa))) return true;
  return candidate_nfa >= e.log10_nfa &&
         (!holds_own_frame(e.rotation, Rotation<S>::from_matrix(r), e_background, model, S(options.max_log10_nfa)) ||
          vuong_z(e_likelihoods, frame_log_likelihoods(scoring, r, model)) >= S(options.ambiguity_z + kCompetitorScreenZ));
}

/// The frame with the most evidence among `frames` (frames[0] is e, whose
/// background and likelihoods on the scoring segments serve when it stays
/// the best), with the others it does not beat by Vuong's test as its
/// alternatives, and then ambiguous.
template <typename S>
BasicManhattanEstimate<S> best_against_the_others(std::vector<BasicManhattanEstimate<S>> frames,
                                                  const std::vector<Observation<S>>& e_background,
                                                  const std::vector<S>& e_likelihoods,
                                                  const std::vector<Observation<S>>& scoring,
                                                  const NoiseModel<S>& model, const RefinementOptions& options) {
  std::vector<std::size_t> rank(frames.size());
  for (std::size_t k = 0; k < rank.size(); ++k) rank[k] = k;
  std::stable_sort(rank.begin(), rank.end(),
                   [&](std::size_t a, std::size_t b) { return frames[a].log10_nfa < frames[b].log10_nfa; });
  BasicManhattanEstimate<S>& best = frames[rank[0]];
  const bool e_best = rank[0] == 0;
  const std::vector<S> best_likelihoods =
      e_best ? e_likelihoods : frame_log_likelihoods(scoring, best.rotation.as_matrix(), model);
  const std::vector<Observation<S>> background = e_best ? e_background : background_of(best, scoring);
  for (std::size_t k = 1; k < rank.size(); ++k) {
    const BasicManhattanEstimate<S>& f = frames[rank[k]];
    if (!holds_own_frame(best.rotation, f.rotation, background, model, S(options.max_log10_nfa))) continue;
    const S z = vuong_z(best_likelihoods, frame_log_likelihoods(scoring, f.rotation.as_matrix(), model));
    if (z < S(options.ambiguity_z)) {
      best.alternatives.push_back({f.rotation, f.covariance, f.log10_nfa, best.log10_nfa - f.log10_nfa, z, f.support});
    }
  }
  if (!best.alternatives.empty()) {
    std::ostringstream out;
    out.precision(3);
    out << best.message << "; " << best.alternatives.size() << " other frame"
        << (best.alternatives.size() > 1 ? "s" : "") << " not rejected (Vuong's z " << best.alternatives.front().z
        << " < " << options.ambiguity_z << ")";
    best.message = out.str();
    best.status = Status::ambiguous;
  }
  return std::move(best);
}

/// Competing frames weighed (DESIGN: Status::ambiguous). The search's
/// refined candidates that are distinct frames from the estimate `e` (and
/// from each other; not those combine_modes averaged into it), best
/// evidence first, up to max_alternatives, are finished like it
/// (`finished`: refined on all segments, reduced, labelled) and ranked by
/// their evidence against random directions on the scoring segments,
/// log10 NFA = −log10 B (false_alarms.hpp): B is each frame's marginal
/// likelihood over the same segments against the same background, so
/// B_a / B_b is the Bayes factor of frame a against frame b, each segment
/// weighed by its own precision (σ_θ: length and covariance) and each frame
/// charged the Occam factor of its fit. The best becomes the estimate. A
/// frame that the best does not beat by Vuong's test at
/// RefinementOptions::ambiguity_z (vuong_z, on the segments' likelihoods
/// under each) is not rejected, and then the estimate is ambiguous, with
/// those frames as its alternatives. A frame that chance explains as well
/// (log10 NFA above max_log10_nfa), or whose own directions do not
/// (holds_own_frame), is none the image holds and never competes.
template <typename S, class Finish>
void weigh_competing_frames(BasicManhattanEstimate<S>& e, const std::vector<Mode<S>>& modes,
                            const std::vector<Observation<S>>& scoring, const NoiseModel<S>& model,
                            const RefinementOptions& options, Finish&& finished) {
  if (!e.ok() || options.max_alternatives == 0 || !(options.ambiguity_z > 0)) return;
  const Mode<S>* best_of_search = best_mode(modes);
  if (!best_of_search) return;
  const Rotation<S> best_rotation = Rotation<S>::from_matrix(best_of_search->refined.r);
  std::vector<const Mode<S>*> order;
  for (const Mode<S>& m : modes) {
    if (m.refined.ok) order.push_back(&m);
  }
  std::stable_sort(order.begin(), order.end(), [](const Mode<S>* a, const Mode<S>* b) { return a->evidence < b->evidence; });
  e.log10_nfa = frame_log10_nfa(scoring, e.rotation.as_matrix(), model);
  // the screen below, on the scoring segments: e's background and likelihoods
  const std::vector<Observation<S>> e_background = background_of(e, scoring);
  const std::vector<S> e_likelihoods = frame_log_likelihoods(scoring, e.rotation.as_matrix(), model);
  std::vector<BasicManhattanEstimate<S>> frames{e};
  auto distinct_from_all = [&](const Rotation<S>& r, const Matrix3<S>& covariance) {
    for (const BasicManhattanEstimate<S>& f : frames) {
      if (!distinct_frames(f.rotation, f.covariance, r, covariance)) return false;
    }
    return true;
  };
  for (const Mode<S>* m : order) {
    if (int(frames.size()) > options.max_alternatives) break;
    Rotation<S> near;
    if (in_spread_of_best(*m, *best_of_search, best_rotation, S(kModeEvidenceWindow), near)) continue;
    const Rotation<S> candidate = Rotation<S>::from_matrix(m->refined.r);
    if (!distinct_from_all(candidate, m->refined.covariance)) continue;
    if (screened_out(e, e_background, e_likelihoods, m->refined.r, scoring, model, options)) continue;
    BasicManhattanEstimate<S> f = finished(m->refined);
    if (!f.ok() || !distinct_from_all(f.rotation, f.covariance)) continue;
    f.log10_nfa = frame_log10_nfa(scoring, f.rotation.as_matrix(), model);
    if (f.log10_nfa <= S(options.max_log10_nfa)) frames.push_back(std::move(f));
  }
  if (frames.size() < 2) return;
  e = best_against_the_others(std::move(frames), e_background, e_likelihoods, scoring, model, options);
}

/// The estimate of a search whose candidates were refined and ranked on
/// `scoring`, the longest segments (a subset of `obs`, or all of them): the
/// combined modes and, when there are more segments, the winner refined
/// again on all of them; the competing frames weighed against it
/// (weigh_competing_frames); the best checked against chance on the
/// longest. Ranking on the longest keeps a flood of short clutter from
/// outvoting the structure.
template <typename S = double>
BasicManhattanEstimate<S> finish_search(const std::vector<Mode<S>>& modes, const std::vector<Observation<S>>& scoring,
                                       const std::vector<Observation<S>>& obs, const NoiseModel<S>& model,
                                       const RefinementOptions& options, std::size_t segment_count,
                                       const BasicInteriorOrientation<S>& io) {
  // labels go by each observation's index, so either list serves
  auto finished = [&](const Refined<S>& refined) {
    return scoring.size() < obs.size() ? finish(refine(obs, refined.r, model, options), obs, segment_count, io)
                                       : finish(refined, scoring, segment_count, io);
  };
  BasicManhattanEstimate<S> e = finished(combine_modes(modes, scoring, model));
  weigh_competing_frames(e, modes, scoring, model, options, finished);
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
