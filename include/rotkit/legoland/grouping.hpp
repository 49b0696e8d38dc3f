#pragma once
// rotkit::legoland — the rotation of a camera by grouping parallel lines on the
// Gauss sphere (Förstner 1999, sec. 4.2, with docs/paper.md, errata 6–8).
//
//  1. First vanishing point (4.2.3): for a candidate segment with normal r
//     (the longest segments first), every other segment i of the same group
//     puts the vanishing point at N(r × n_i), on the great circle ⊥ r
//     (erratum 6). A circular histogram of the angle of r × n_i in the plane
//     ⊥ r, mod π, shows a pronounced peak when r belongs to a group;
//     candidates from nearly coplanar interpretation planes (|r × n_i| small)
//     fix nothing and are skipped (the paper's t1).
//     This replaces eqs. 22–27. The paper projects n_i onto π_r (P_r, eq.
//     23), turns π_r into the xy plane (R_r, eq. 24; together eqs. 22, 25),
//     normalises (eq. 26) and turns the histogram's peak back (eq. 27).
//     r × n_i = r × (P_r n_i) is that projection turned by 90° within π_r,
//     so its angle in a basis of π_r (tangent_basis, the first two rows of a
//     matrix like R_r) is the paper's angle plus 90°: the same histogram,
//     whose peak is the vanishing point itself rather than a normal ⊥ it.
//  2. Second and third (4.2.4): with p1, the others lie on the circle ⊥ p1,
//     at N(p1 × n_i) for their segments, 90° apart: one histogram mod π/2
//     holds both (erratum 7). This replaces eqs. 28–32 in the same way;
//     p3 = p1 × p2 is eq. 33, and R = (p1 p2 p3) eq. 21.
//  3. Each hypothesis (p1, p2, p3) is scored by its evidence (the likelihood
//     ratio of the segments against background, refinement.hpp); tries stop
//     when the best has been confirmed by enough of them (modulo the
//     octahedral group) or after a bounded number.
//  4. The best hypothesis is refined: classification into C0…C3, weighted
//     vanishing points per group, the joint rotation under the orthogonality
//     constraint, its covariance (refinement.hpp, erratum 8).

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "rotkit/groups.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/detail/search.hpp"

namespace rotkit {
namespace legoland {

/// Options of estimate_by_grouping. The paper's three control parameters
/// are the expected support of the vanishing points (min_first_votes,
/// min_second_votes) and the tolerance of the histogram peaks, which here
/// comes from the noise model of RefinementOptions (the interval a segment is
/// consistent with) and peak_ratio.
struct GroupingOptions {
  RefinementOptions refinement;
  /// Segments shorter than this (pixels) are not used (label 0).
  double min_length = 10.0;
  /// Candidate segments for the first vanishing point, longest first.
  int max_first_tries = 25;
  /// Resolution of the circular histograms (degrees). A segment votes for the
  /// interval of directions it is consistent with (|z| ≤ the inlier
  /// threshold), and not at all when that interval is wider than
  /// max_interval_deg: the histogram counts consistent segments.
  double bin_deg = 0.25;
  double max_interval_deg = detail::kMaxIntervalDeg;
  /// t1: a candidate r × n_i counts only when the two interpretation planes
  /// meet at more than this angle (degrees).
  double min_plane_angle_deg = detail::kMinPlaneAngleDeg;
  /// A first (second) vanishing point needs a peak of at least this many
  /// consistent segments beside the candidate segment (a group of k segments
  /// gives k − 1; for the second point both remaining groups count).
  double min_first_votes = 2;
  double min_second_votes = 2;
  /// ... and at least peak_ratio times the mean coverage of the histogram.
  double peak_ratio = 2.0;
  /// Candidates taken from each histogram (its highest pronounced local
  /// maxima, at least peak_separation_deg apart): the full hypothesis, with
  /// its orthogonality, decides between them.
  int peaks_per_histogram = 3;
  double peak_separation_deg = 2.0;
  /// Stop trying once the best-scoring hypothesis has come from this many
  /// tries (within 1°, modulo the octahedral group).
  int agreeing_tries = 3;
  /// Hypotheses are found and ranked (by their evidence) on this many of the
  /// longest segments (all of them when there are fewer); the final
  /// refinement uses all.
  int max_scoring_segments = 256;
  /// Distinct best hypotheses that are refined; the best evidence wins.
  int refined_hypotheses = 3;

  /// Throws invalid_input for an option outside its range.
  void validate(const char* where) const {
    using rotkit::detail::require_option;
    refinement.validate(where);
    using rotkit::detail::finite_positive;
    using rotkit::detail::finite_non_negative;
    require_option(finite_non_negative(min_length), where, "GroupingOptions::min_length", min_length, "finite and ≥ 0");
    require_option(max_first_tries >= 1, where, "GroupingOptions::max_first_tries", max_first_tries, "at least 1");
    require_option(bin_deg > 0 && bin_deg <= 10, where, "GroupingOptions::bin_deg", bin_deg, "in (0, 10] degrees");
    require_option(finite_positive(max_interval_deg), where, "GroupingOptions::max_interval_deg", max_interval_deg,
                   "finite and positive");
    require_option(finite_non_negative(min_plane_angle_deg), where, "GroupingOptions::min_plane_angle_deg",
                   min_plane_angle_deg, "finite and ≥ 0");
    require_option(finite_non_negative(min_first_votes), where, "GroupingOptions::min_first_votes", min_first_votes,
                   "finite and ≥ 0");
    require_option(finite_non_negative(min_second_votes), where, "GroupingOptions::min_second_votes", min_second_votes,
                   "finite and ≥ 0");
    require_option(finite_positive(peak_ratio), where, "GroupingOptions::peak_ratio", peak_ratio, "finite and positive");
    require_option(peaks_per_histogram >= 1, where, "GroupingOptions::peaks_per_histogram", peaks_per_histogram,
                   "at least 1");
    require_option(finite_non_negative(peak_separation_deg), where, "GroupingOptions::peak_separation_deg",
                   peak_separation_deg, "finite and ≥ 0");
    require_option(agreeing_tries >= 1, where, "GroupingOptions::agreeing_tries", agreeing_tries, "at least 1");
    require_option(max_scoring_segments >= 3, where, "GroupingOptions::max_scoring_segments", max_scoring_segments,
                   "at least 3");
    require_option(refined_hypotheses >= 1, where, "GroupingOptions::refined_hypotheses", refined_hypotheses,
                   "at least 1");
  }
};

namespace detail {

/// Density of votes on a circle of angles mod `period`: each vote is a tent
/// of height 1 over the interval of directions it is consistent with, so a
/// precise vote is sharp and a vague one flat (a kernel density with one
/// bandwidth per vote). A perfect agreement of k votes has height k. A tent
/// is added in O(1) as three impulses of its second difference; two running
/// sums then give the density.
class CircularDensity {
 public:
  CircularDensity(double period, double bin)
      : period_(period),
        bins_(std::max(8, int(std::lround(period / bin)))),
        second_(3 * std::size_t(bins_) + 4, 0.0) {}

  void add(double centre, double half_width) {
    const double scale = bins_ / period_;
    double c = centre * scale;  // centre in (−2 period, 2 period): wrap by floor
    c -= bins_ * std::floor(c / bins_);
    const int h = std::max(1, int(half_width * scale + 0.5));
    if (2 * h >= bins_) return;  // covers everything: no information
    // the tent 1 − |b − c|/h on bins b, stored on a circle unrolled 3 times
    const int centre_bin = std::min(int(c), bins_ - 1) + bins_;
    second_[std::size_t(centre_bin - h)] += 1.0 / h;
    second_[std::size_t(centre_bin)] -= 2.0 / h;
    second_[std::size_t(centre_bin + h)] += 1.0 / h;
    mass_ += h;
  }

  /// Up to `count` local maxima, highest first, at least `separation` apart,
  /// each pronounced: ≥ min_votes and ≥ ratio × the mean density.
  std::vector<double> peaks(int count, double separation, double min_votes, double ratio) const {
    // integrate twice, then fold the three copies onto one circle
    std::vector<double> density(std::size_t(bins_), 0.0);
    double slope = 0, value = 0;
    for (std::size_t b = 0; b < second_.size(); ++b) {
      value += slope;
      slope += second_[b];
      density[b % std::size_t(bins_)] += value;
    }
    const double mean = mass_ / bins_;
    std::vector<std::pair<double, int>> maxima;
    for (int b = 0; b < bins_; ++b) {
      const double v = density[std::size_t(b)];
      if (v >= density[std::size_t((b + 1) % bins_)] && v > density[std::size_t((b + bins_ - 1) % bins_)] &&
          v >= min_votes && v >= ratio * mean) {
        maxima.emplace_back(v, b);
      }
    }
    std::sort(maxima.rbegin(), maxima.rend());
    std::vector<double> angles;
    const double sep_bins = separation / period_ * bins_;
    std::vector<int> taken;
    for (const auto& m : maxima) {
      if (int(angles.size()) >= count) break;
      bool close = false;
      for (int t : taken) {
        const int d = std::abs(t - m.second);
        close = close || std::min(d, bins_ - d) < sep_bins;
      }
      if (close) continue;
      taken.push_back(m.second);
      // parabolic refinement on the neighbours
      const double l = density[std::size_t((m.second + bins_ - 1) % bins_)];
      const double r = density[std::size_t((m.second + 1) % bins_)];
      const double curvature = l - 2 * m.first + r;
      const double offset = curvature < 0 ? std::clamp(0.5 * (l - r) / curvature, -0.5, 0.5) : 0.0;
      angles.push_back((m.second + offset) * period_ / bins_);
    }
    return angles;
  }

 private:
  double period_;
  int bins_;
  std::vector<double> second_;
  double mass_ = 0;
};

/// atan2 to about 1e-5 rad (a degree-11 odd polynomial for atan on [0, 1]
/// and octant symmetry): far below the histogram's resolution, and several
/// times cheaper than std::atan2.
template <typename S = double>
S fast_atan2(S y, S x) {
  const S ax = std::abs(x), ay = std::abs(y);
  const S big = std::max(ax, ay), small = std::min(ax, ay);
  if (big == 0) return 0;
  const S t = small / big, t2 = t * t;
  S a = t * (S(0.99997726) +
               t2 * (S(-0.33262347) +
                     t2 * (S(0.19354346) + t2 * (S(-0.11643287) + t2 * (S(0.05265332) - t2 * S(0.01172120))))));
  if (ay > ax) a = pi<S>() / 2 - a;
  if (x < 0) a = pi<S>() - a;
  return y < 0 ? -a : a;
}

/// Candidate directions on the great circle ⊥ `axis` (mod `period`): the
/// peaks of the vote density of the segments (all but `skip` and the
/// excluded ones); eqs. 22–27 for the first vanishing point (axis r, period
/// π), eqs. 28–32 for the second (axis p1, period π/2), see the top. Segment i is consistent with d where |z_i(d)| ≤ t: around
/// its candidate N(axis × n_i) (erratum 6) an interval of half-width
/// t σ / |axis × n_i|, σ² the variance of segment i plus, when the axis is
/// the normal of segment `skip`, that of `skip`, at the candidate.
template <typename S = double>
std::vector<Vector3<S>> circle_peaks(const std::vector<Observation<S>>& obs, const detail::NonDeduced<Vector3<S>>& axis,
                                                 detail::NonDeduced<S> period, const std::vector<char>& excluded, int skip,
                                                 const NoiseModel<S>& model, const GroupingOptions& options,
                                                 detail::NonDeduced<S> min_votes, int count) {
  const Eigen::Matrix<S, 3, 2> plane = tangent_basis<S>(axis);
  const Vector3<S> e1 = plane.col(0), e2 = plane.col(1);
  CircularDensity density(period, options.bin_deg * kDegree);
  const S min_sin = S(std::sin(options.min_plane_angle_deg * kDegree));
  const S max_half = S(0.5 * options.max_interval_deg * kDegree);
  circle_votes<S>(obs, axis, skip, &excluded, model, min_sin, max_half,
                  [&](const Vector3<S>& d, S half) { density.add(fast_atan2(d.dot(e2), d.dot(e1)), half); });
  std::vector<Vector3<S>> directions;
  for (const double angle : density.peaks(count, options.peak_separation_deg * kDegree, min_votes, options.peak_ratio)) {
    directions.push_back(std::cos(angle) * e1 + std::sin(angle) * e2);
  }
  return directions;
}

/// A frame proposed by the histograms, its evidence (lower is better) and
/// the try of the first vanishing point it came from.
template <typename S = double>
struct Hypothesis {
  Matrix3<S> r;
  S cost;
  int from_try;
};

/// The hypotheses of the grouping search (4.2.3–4.2.4) on the scoring
/// segments (the longest, longest first).
template <typename S = double>
class GroupingSearch {
 public:
  GroupingSearch(const std::vector<Observation<S>>& scoring, const NoiseModel<S>& model, const GroupingOptions& options)
      : scoring_(scoring), model_(model), options_(options), none_(scoring.size(), 0), in_first_(scoring.size(), 0) {}

  /// 4.2.3 for segment j (try t): the candidates for the first vanishing
  /// point on the circle ⊥ n_j (mod π), each completed by second_stage.
  void try_first(int j, int t) {
    const auto firsts = circle_peaks(scoring_, scoring_[std::size_t(j)].n, pi<S>(), none_, j, model_, options_,
                                     S(options_.min_first_votes), options_.peaks_per_histogram);
    for (const Vector3<S>& p1 : firsts) {
      if (!second_stage(p1, t)) ++first_only_;
    }
  }

  /// 4.2.4 from a first vanishing point p1 (refined on its supporters, which
  /// are then left out): the second and third on the circle ⊥ p1, mod π/2.
  /// Adds a hypothesis per peak; false when there is none.
  bool second_stage(Vector3<S> p1, int from_try) {
    std::vector<int> labels(scoring_.size(), 0);
    for (std::size_t i = 0; i < scoring_.size(); ++i) {
      labels[i] = within_threshold(scoring_[i], p1) ? 1 : 0;
    }
    Matrix3<S> frame = Matrix3<S>::Identity();
    frame.col(0) = p1;
    p1 = directions_alone(scoring_, labels, frame, model_).directions.col(0);
    for (std::size_t i = 0; i < scoring_.size(); ++i) {
      in_first_[i] = within_threshold(scoring_[i], p1);
    }
    const auto seconds = circle_peaks(scoring_, p1, pi<S>() / 2, in_first_, -1, model_, options_,
                                      S(options_.min_second_votes), options_.peaks_per_histogram);
    for (const Vector3<S>& p2 : seconds) {
      Matrix3<S> r;
      r << p1, p2, p1.cross(p2);  // eqs. 33 and 21
      r = orthonormalize<S>(r).as_matrix();
      const S cost = evidence_cost(scoring_, r, model_, S(options_.refinement.inlier_prior));
      hypotheses_.push_back({r, cost, from_try});
      if (cost < hypotheses_[best_].cost) best_ = hypotheses_.size() - 1;
    }
    return !seconds.empty();
  }

  /// Whether the best hypothesis has been found from enough different tries
  /// (agreement within 1° modulo the octahedral group).
  bool confirmed() const {
    if (hypotheses_.empty()) return false;
    const auto& octahedral = FiniteGroup<S>::octahedral();
    const Rotation<S> best_rotation = Rotation<S>::from_matrix(hypotheses_[best_].r);
    std::vector<int> confirming;
    for (const Hypothesis<S>& h : hypotheses_) {
      if (std::find(confirming.begin(), confirming.end(), h.from_try) == confirming.end() &&
          octahedral.distance(best_rotation, Rotation<S>::from_matrix(h.r)) < kDegree) {
        confirming.push_back(h.from_try);
      }
    }
    return int(confirming.size()) >= options_.agreeing_tries;
  }

  /// Joint support: a second structure that shares a direction with the
  /// building (a fence or a path sharing its vertical) can give the strongest
  /// single directions, and the tries can agree on its frame before the
  /// building's is seen. So every direction of the best hypothesis serves
  /// once more as the first vanishing point: the pair ⊥ it that explains most
  /// evidence (the building's two horizontals, 90° apart, fold onto one peak
  /// mod π/2) then competes on the evidence of all three.
  void complete_best(int from_try) {
    if (hypotheses_.empty()) return;
    const Matrix3<S> frame = hypotheses_[best_].r;
    for (int k = 0; k < 3; ++k) second_stage(frame.col(k), from_try);
  }

  /// The best `count` distinct hypotheses (1° apart modulo the octahedral
  /// group), each refined on the scoring segments; and the best `frames`
  /// hypotheses beyond those that are other frames (kDistinctFrameDeg from
  /// every one taken), the candidates of weigh_competing_frames.
  std::vector<Mode<S>> refined_modes(int count, int frames) const {
    std::vector<Hypothesis<S>> sorted = hypotheses_;
    std::sort(sorted.begin(), sorted.end(), [](const Hypothesis<S>& a, const Hypothesis<S>& b) { return a.cost < b.cost; });
    const auto& octahedral = FiniteGroup<S>::octahedral();
    std::vector<Mode<S>> modes;
    std::vector<Rotation<S>> refined_from;
    for (const Hypothesis<S>& h : sorted) {
      if (int(refined_from.size()) >= count + frames) break;
      const Rotation<S> rot = Rotation<S>::from_matrix(h.r);
      S nearest = std::numeric_limits<S>::infinity();
      for (const Rotation<S>& s : refined_from) nearest = std::min(nearest, octahedral.distance(s, rot));
      if (nearest < kDegree) continue;
      // past the first `count`, only other frames
      if (int(refined_from.size()) >= count && !(nearest > S(kDistinctFrameDeg * kDegree))) continue;
      refined_from.push_back(rot);
      modes.push_back(refined_mode(scoring_, h.r, model_, options_.refinement));
    }
    return modes;
  }

  bool empty() const { return hypotheses_.empty(); }
  /// First vanishing points for which no second was found.
  int first_only() const { return first_only_; }

 private:
  bool within_threshold(const Observation<S>& o, const Vector3<S>& d) const {
    S z2;
    return model_.z2_at_most(o, d, model_.threshold2, z2) && admissible(o, d);
  }

  const std::vector<Observation<S>>& scoring_;
  const NoiseModel<S>& model_;
  const GroupingOptions& options_;
  std::vector<char> none_, in_first_;
  std::vector<Hypothesis<S>> hypotheses_;
  std::size_t best_ = 0;
  int first_only_ = 0;
};

}  // namespace detail

/// The camera rotation from straight segments by grouping (4.2). `io` must be
/// known. Returns a ManhattanEstimate; status says why when there is no
/// answer (fewer than four usable segments, no pronounced peak, only one
/// direction). Throws invalid_input for non-finite segments or a bad
/// interior orientation.
template <typename S = double>
BasicManhattanEstimate<S> estimate_by_grouping(const std::vector<BasicSegment<S>>& segments, const BasicInteriorOrientation<S>& io,
                                              const GroupingOptions& options = GroupingOptions()) {
  const char* where = "legoland::estimate_by_grouping";
  options.validate(where);
  using Hypotheses = detail::Hypotheses<S>;
  auto generate = [&](const std::vector<detail::Observation<S>>& scoring, const detail::NoiseModel<S>& model) {
    detail::GroupingSearch<S> search(scoring, model, options);
    const int tries = std::min<int>(options.max_first_tries, int(scoring.size()));
    for (int t = 0; t < tries; ++t) {
      search.try_first(t, t);  // scoring holds the segments longest first
      if (search.confirmed()) break;
    }
    search.complete_best(tries);
    if (search.empty()) {
      return Hypotheses{{},
                        search.first_only() > 0
                            ? detail::no_estimate<S>(Status::one_direction_only,
                                                  "found a first vanishing point but no second: the rotation about "
                                                  "it is free",
                                                  segments.size())
                            : detail::no_estimate<S>(Status::no_pronounced_peak,
                                                  "no candidate segment produced a pronounced histogram peak",
                                                  segments.size())};
    }
    // the best distinct hypotheses, refined on the scoring segments
    // (and, when competing frames are weighed, the best other frames)
    const int other_frames = options.refinement.ambiguity_z > 0 ? options.refinement.max_alternatives : 0;
    return Hypotheses{search.refined_modes(options.refined_hypotheses, other_frames), std::nullopt};
  };
  // Hypotheses come from and are ranked on the longest segments only; the
  // final refinement uses all.
  return detail::search_manhattan_frame(segments, io, S(options.min_length), options.max_scoring_segments,
                                        options.refinement, where, generate);
}

}  // namespace legoland
}  // namespace rotkit

// The precompiled mode (src/legoland/*.cpp): with
// ROTKIT_LEGOLAND_PRECOMPILED these double versions are declared extern here
// and compiled once in rotkit::legoland_precompiled.
#define ROTKIT_LEGOLAND_GROUPING_INSTANTIATIONS(EXTERN) \
  namespace rotkit { \
  namespace legoland { \
  EXTERN template ManhattanEstimate estimate_by_grouping<double>(const std::vector<Segment>&, const InteriorOrientation&, const GroupingOptions&); \
  } \
  }
#ifdef ROTKIT_LEGOLAND_PRECOMPILED
ROTKIT_LEGOLAND_GROUPING_INSTANTIATIONS(extern)
#endif
