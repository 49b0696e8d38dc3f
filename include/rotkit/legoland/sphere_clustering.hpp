#pragma once
// rotkit::legoland — the rotation of a camera by clustering on the 3-sphere
// (Förstner 1999, sec. 4.3; docs/paper.md, errata 9–10).
//
// Each segment, if it belongs to a scene direction, constrains the rotation:
// some axis e_k must map into its interpretation plane, R e_k = d with d ⊥ n.
// For a candidate d and an axis k the rotations with R e_k = d form a great
// circle of S³, a straight line in the gnomonic (Cayley) coordinates; the
// segment's constraint is the ruled surface of these lines over all d. The
// lines are drawn into the accumulator (each segment voting at most once per
// cell), the accumulator is smoothed, and its peaks inside the central cell
// are candidate rotations (placed by the raw votes), refined by the same code
// as the grouping and ranked by their evidence (search.hpp, which also
// averages optima the data cannot tell apart).
//
// The candidates d must cover the full circle ⊥ n, not the half circle of
// the paper's text: the rotations with R e_k = −d are those with R e_k = d
// times a half turn g of the octahedral group, a different line, whose part
// in the central cell is not the part of the d line (new erratum, tested).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <vector>

#include "rotkit/groups.hpp"
#include "rotkit/legoland/accumulator.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/tolerances.hpp"
#include "rotkit/legoland/detail/noise_model.hpp"
#include "rotkit/legoland/detail/search.hpp"

namespace rotkit {
namespace legoland {

/// Options of estimate_by_sphere_clustering.
struct SphereOptions {
  RefinementOptions refinement;
  /// Segments shorter than this (pixels) are not used (label 0).
  double min_length = 10.0;
  /// Accumulator cells per axis over [−(√2−1), √2−1]³ (the paper needed more
  /// than 60³) and the guard band in cells.
  int grid = 64;
  int margin = 2;
  /// How the lines are drawn into the accumulator (see Rasterizer).
  Rasterizer rasterizer = Rasterizer::bresenham;
  /// Gaussian smoothing of the accumulator, σ in cells (the paper's way of
  /// accounting for the segments' uncertainty).
  double smoothing_sigma = 0.7;
  /// Step of the candidate directions d on the circle ⊥ n, in cell widths of
  /// the lines they produce (1: neighbouring lines about one cell apart).
  double sampling_step = 1.0;
  /// Voters: at most this many of the longest segments. The peaks are
  /// refined and ranked on the voters, the winner then on all segments (the
  /// cost of filling grows with the voters).
  int max_scoring_segments = 300;
  /// Peaks refined, the highest ones from starts_per_peak positions (1: the
  /// peak alone; up to 13: also nudged ±¾ and ±1½ cells along each axis);
  /// the best evidence wins. A peak needs at least min_peak_votes (smoothed votes,
  /// roughly segments).
  ///
  /// Ten peaks, six of them from 13 starts, where the conservative filling
  /// needed six and three: a Bresenham surface is one cell thick, so a noisy
  /// segment's surface misses the true rotation's cell more often (on the
  /// paper protocol's failures the true cell held 6–12 raw votes against
  /// 9–14), its peak ranks lower among the clutter's and sits less exactly.
  /// Measured on the paper protocol (4000 scenes, seeds from 40000 / 50000):
  /// six and three peaks 98.22 % / 98.47 %; ten and three 98.65 % / 98.92 %;
  /// ten and six 98.78 % / 99.00 %, as the conservative filling with six and
  /// three, in 0.7× its time.
  int peaks = 10;
  int starts_per_peak = 13;
  /// ... for the highest multistart_peaks peaks; the others from one start.
  int multistart_peaks = 6;
  int peak_separation = 3;
  double min_peak_votes = 3;
  /// A peak found on the smoothed grid is placed at the raw votes' maximum
  /// within this many cells of it.
  int placement_radius = 2;
  /// Draw the candidates of the full circle ⊥ n (true, right) or of the half
  /// circle the paper describes (false; it loses about half of the votes).
  bool full_circle = true;

  /// Throws invalid_input for an option outside its range.
  void validate(const char* where) const {
    using rotkit::detail::require_option;
    refinement.validate(where);
    require_option(min_length >= 0 && std::isfinite(min_length), where, "SphereOptions::min_length", min_length,
                   "finite and ≥ 0");
    require_option(grid >= 8, where, "SphereOptions::grid", grid, "at least 8 cells per axis");
    require_option(margin >= 0, where, "SphereOptions::margin", margin, "≥ 0");
    require_option(smoothing_sigma >= 0 && std::isfinite(smoothing_sigma), where, "SphereOptions::smoothing_sigma",
                   smoothing_sigma, "finite and ≥ 0");
    require_option(sampling_step > 0 && std::isfinite(sampling_step), where, "SphereOptions::sampling_step",
                   sampling_step, "finite and positive");
    require_option(max_scoring_segments >= 3, where, "SphereOptions::max_scoring_segments", max_scoring_segments, "at least 3");
    require_option(peaks >= 1, where, "SphereOptions::peaks", peaks, "at least 1");
    require_option(starts_per_peak >= 1 && starts_per_peak <= 13, where, "SphereOptions::starts_per_peak",
                   starts_per_peak, "from 1 to 13");
    require_option(multistart_peaks >= 0, where, "SphereOptions::multistart_peaks", multistart_peaks, "≥ 0");
    require_option(peak_separation >= 0, where, "SphereOptions::peak_separation", peak_separation, "≥ 0");
    require_option(min_peak_votes >= 0 && std::isfinite(min_peak_votes), where, "SphereOptions::min_peak_votes",
                   min_peak_votes, "finite and ≥ 0");
    require_option(placement_radius >= 0, where, "SphereOptions::placement_radius", placement_radius, "≥ 0");
  }
};

namespace detail {

/// The quaternion of a rotation matrix with columns (e1, e2, e3), as wxyz.
template <typename S = double>
Vector4<S> wxyz_of_frame(const Vector3<S>& e1, const Vector3<S>& e2, const Vector3<S>& e3) {
  Matrix3<S> m;
  m << e1, e2, e3;
  const Quaternion<S> q = Rotation<S>::from_matrix(orthonormalize<S>(m).as_matrix()).quaternion();
  return Vector4<S>(q.w(), q.x(), q.y(), q.z());
}

/// Hamilton product of quaternions given as (w, x, y, z).
template <typename S = double>
Vector4<S> multiply(const Vector4<S>& p, const Vector4<S>& q) {
  const Vector3<S> pv = p.template tail<3>(), qv = q.template tail<3>();
  Vector4<S> r;
  r(0) = p(0) * q(0) - pv.dot(qv);
  r.template tail<3>() = p(0) * qv + q(0) * pv + pv.cross(qv);
  return r;
}

/// Draws the constraint surface of one segment (normal n) for scene axis k:
/// for d(φ) = cos φ e1 + sin φ e2 on the circle ⊥ n, the rotations with
/// R e_k = d(φ) are q(φ, t) = q_d(φ) (cos t/2, sin t/2 e_k), with
/// q_d(φ) = q_F q_z(φ) q_P, F = [e1, n × e1, n] and P taking e_k to e_x. So
/// the great circle is spanned by A(φ) = cos(φ/2) A0 + sin(φ/2) A1 and
/// B(φ) = A(φ) e_k, A0 = q_F q_P, A1 = q_F e_z q_P: a few multiply-adds per
/// line. The line in u = v/w: rotate the basis so that B has w = 0; then
/// u = A_v/A_w + τ B_v/A_w.
template <typename S = double>
void draw_segment_surface(GnomonicAccumulator& acc, const Vector3<S>& n, int k, S step,
                                 bool full_circle) {
  const Vector3<S> e1 = n.unitOrthogonal();
  const Vector4<S> qf = wxyz_of_frame(e1, n.cross(e1), n);
  // P_k: e_x → e_x, e_y → e_x (−90° about z), e_z → e_x (+90° about y)
  const S h = std::sqrt(S(0.5));
  const Vector4<S> qp = k == 0 ? Vector4<S>(1, 0, 0, 0)
                                    : (k == 1 ? Vector4<S>(h, 0, 0, -h) : Vector4<S>(h, 0, h, 0));
  const Vector4<S> ez(0, 0, 0, 1);
  Vector4<S> ek = Vector4<S>::Zero();
  ek(1 + k) = 1;
  const Vector4<S> a0 = multiply(qf, qp), a1 = multiply(multiply(qf, ez), qp);
  const Vector4<S> b0 = multiply(a0, ek), b1 = multiply(a1, ek);
  const S span = full_circle ? 2 * pi<S>() : pi<S>();
  const int samples = std::max(8, int(std::ceil(span / step)));
  const S half_step = S(0.5) * span / S(samples);
  // (cos, sin) of φ/2 by the angle-addition recurrence, renormalised now and
  // then against drift.
  const S cd = std::cos(half_step), sd = std::sin(half_step);
  S c = 1, si = 0;
  for (int s = 0; s < samples; ++s) {
    if (s % 64 == 63) {
      const S n = 1 / std::sqrt(c * c + si * si);
      c *= n;
      si *= n;
    }
    const S aw = c * a0(0) + si * a1(0), bw = c * b0(0) + si * b1(0);
    const S rho2 = aw * aw + bw * bw;
    if (rho2 > Tolerances<S>::circle_at_infinity2()) {  // else the circle lies at infinity
      // rotate the span so that B has w = 0: A' = aw A + bw B, B' = −bw A + aw B
      // (both scaled by ρ); then u = A'_v/ρ² + τ B'_v/ρ²
      const S inv = 1 / rho2;
      Vector3<S> point, direction;
      for (int j = 1; j <= 3; ++j) {
        const S av = c * a0(j) + si * a1(j), bv = c * b0(j) + si * b1(j);
        point(j - 1) = (aw * av + bw * bv) * inv;
        direction(j - 1) = (aw * bv - bw * av) * inv;
      }
      acc.add_line(point.template cast<double>(), direction.template cast<double>());  // the grid is in double
    }
    const S cn = c * cd - si * sd;
    si = si * cd + c * sd;
    c = cn;
  }
}

/// The largest |u|² in the central cell of the octahedral group, in Cayley
/// coordinates u: the cube |u_i| ≤ √2 − 1 cut by |u_1| + |u_2| + |u_3| ≤ 1,
/// reached at the vertices (√2 − 1, √2 − 1, 3 − 2√2): 0.372.
constexpr double kCentralCellU2 = 0.37;

/// The step (radians) of the candidate directions d on the circle ⊥ n that
/// draws a segment's surface with lines `cells` cell widths apart: a change
/// of d by Δφ moves the line by about Δφ/2 (1 + |u|²) in u.
inline double surface_sampling_step(const GnomonicAccumulator& acc, double cells = 1) {
  return cells * acc.cell_size() * 2 / (1 + kCentralCellU2);
}

/// 4.3 before the refinement: each voter draws its three surfaces into the
/// (empty) accumulator, the votes are smoothed, and the peaks are found on
/// the smoothed values and placed by the raw votes (maximum_near).
template <typename S = double>
std::vector<GnomonicAccumulator::Peak> vote_and_find_peaks(GnomonicAccumulator& acc,
                                                                   const std::vector<Observation<S>>& voters,
                                                                   const SphereOptions& options) {
  const S step = S(surface_sampling_step(acc, options.sampling_step));
  for (const Observation<S>& o : voters) {
    acc.begin_voter();
    for (int k = 0; k < 3; ++k) draw_segment_surface(acc, o.n, k, step, options.full_circle);
  }
  acc.smooth(options.smoothing_sigma);
  std::vector<GnomonicAccumulator::Peak> peaks =
      acc.peaks(options.peaks, options.peak_separation, float(options.min_peak_votes));
  for (auto& p : peaks) p.u = acc.maximum_near(p.cell, options.placement_radius).u;
  return peaks;
}

}  // namespace detail

/// The camera rotation from straight segments by clustering on the 3-sphere
/// (4.3). `io` must be known. Returns a ManhattanEstimate (as
/// estimate_by_grouping); status says why when there is no answer. Throws
/// invalid_input for non-finite segments, a bad interior orientation or
/// bad options.
template <typename S = double>
BasicManhattanEstimate<S> estimate_by_sphere_clustering(const std::vector<BasicSegment<S>>& segments,
                                                       const BasicInteriorOrientation<S>& io,
                                                       const SphereOptions& options = SphereOptions()) {
  const char* where = "legoland::estimate_by_sphere_clustering";
  options.validate(where);
  using Hypotheses = detail::Hypotheses<S>;
  auto generate = [&](const std::vector<detail::Observation<S>>& scoring, const detail::NoiseModel<S>& model) {
    GnomonicAccumulator acc(options.grid, options.margin, options.rasterizer);
    const std::vector<GnomonicAccumulator::Peak> peaks = detail::vote_and_find_peaks(acc, scoring, options);
    if (peaks.empty()) {
      return Hypotheses{{},
                        detail::no_estimate<S>(Status::no_pronounced_peak,
                                            "the accumulator has no peak of at least " +
                                                detail::number_text(options.min_peak_votes) + " votes",
                                            segments.size())};
    }
    // Each peak is refined from its position and, for the highest peaks, from
    // starts nudged by ±¾ and ±1½ cells along each axis: a peak is good to
    // about a cell, and an optimum's basin can be narrower.
    Hypotheses out;
    const S nudge = S(0.75 * acc.cell_size());
    for (std::size_t rank = 0; rank < peaks.size(); ++rank) {
      const int starts =
          int(rank) < options.multistart_peaks ? std::min(13, std::max(1, options.starts_per_peak)) : 1;
      for (int start = 0; start < starts; ++start) {
        Vector3<S> u = peaks[rank].u.template cast<S>();
        if (start > 0) u(((start - 1) / 2) % 3) += (start % 2 ? 1 : -1) * nudge * (start > 6 ? 2 : 1);
        out.modes.push_back(
            detail::refined_mode(scoring, Rotation<S>::from_cayley(u).as_matrix(), model, options.refinement));
      }
    }
    return out;
  };
  // the voters are the longest segments
  return detail::search_manhattan_frame(segments, io, S(options.min_length), options.max_scoring_segments, options.refinement,
                                        where, generate);
}

}  // namespace legoland
}  // namespace rotkit

// The precompiled mode (src/legoland/*.cpp): with
// ROTKIT_LEGOLAND_PRECOMPILED these double versions are declared extern here
// and compiled once in rotkit::legoland_precompiled.
#define ROTKIT_LEGOLAND_SPHERE_CLUSTERING_INSTANTIATIONS(EXTERN) \
  namespace rotkit { \
  namespace legoland { \
  EXTERN template ManhattanEstimate estimate_by_sphere_clustering<double>(const std::vector<Segment>&, const InteriorOrientation&, const SphereOptions&); \
  } \
  }
#ifdef ROTKIT_LEGOLAND_PRECOMPILED
ROTKIT_LEGOLAND_SPHERE_CLUSTERING_INSTANTIATIONS(extern)
#endif
