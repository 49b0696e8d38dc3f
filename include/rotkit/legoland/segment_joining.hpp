#pragma once
// rotkit::legoland — the pieces of one edge joined into one line, and chains
// of pieces that turn steadily (curves) told apart from lines.
//
// A detector breaks one physical edge where its gradient dips (a joint, a
// shadow, a pixel of noise) and returns the pieces as separate segments.
// They share one error, the edge's, but an estimator would count them as
// independent observations; and a curved edge (a path, an arch) comes as a
// chain of nearly straight pieces, each of which passes the inlier test of
// some direction. Both are seen best in the image, with the refit's
// covariances (line_refit.hpp):
//
// - Two refitted pieces are candidates for one line when their edges have
//   the same polarity and nearly the same direction, the gap between their
//   nearest ends is at most `max_gap`, and the displacements (e₁, e₂) of one
//   piece's endpoints from the other's line are within their joint
//   uncertainty: eᵀ (C_j + A C_i Aᵀ)⁻¹ e ≤ χ²₂(99 %), A interpolating the
//   other's endpoint covariance C_i to the positions of these endpoints.
// - Candidates are grouped transitively, and each group is refitted as one
//   segment over its whole extent. The group is one line only when that
//   line fits the edge points about as well as the pieces' own lines do
//   (an F test of the extra residual, 2 (pieces − 1) degrees of freedom,
//   against the pieces' pooled one, Σ (points − 2): its 99 % quantile,
//   widened by the union's residual correlation as in the refit's
//   covariance); else its pieces stay apart.
// - A curve: three or more pieces end to end (gaps ≤ `max_gap`, or
//   overlaps up to the refit's extension at both ends), each
//   turning from the one before by more than three times the σ of their
//   directions and less than `max_turn_deg`, and all in the same sense. Its
//   pieces are dropped: no direction of a Manhattan or Atlanta world has
//   them.

#include <Eigen/Core>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rotkit/constants.hpp"
#include "rotkit/detail/checks.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/detail/statistics.hpp"
#include "rotkit/legoland/line_refit.hpp"

namespace rotkit {
namespace legoland {

/// Options of join_segments (segment_joining.hpp's header comment).
struct JoinOptions {
  /// Pixels between the nearest refitted ends of two pieces of one edge: a
  /// detector breaks an edge where it dips for a pixel or two, and the
  /// refit's smoothing (σ 1 px: about 2 px each side) widens that gap.
  double max_gap = 6.0;
  /// Degrees: pieces further apart in direction are not compared at all (a
  /// cheap gate; the χ² test decides).
  double max_angle_deg = 3.0;
  /// Degrees: the largest turn between consecutive pieces of a curve; more
  /// is a corner of two lines.
  double max_turn_deg = 20.0;
  /// Pieces of a chain that make it a curve (two pieces that turn are as
  /// often a slightly bent straight edge).
  int min_curve_pieces = 3;
  /// Drop the pieces of curves.
  bool drop_curves = true;
  /// Pixels: pieces this long may join even when shorter than the
  /// detector's min_length (the joined line must reach it; the OpenCV
  /// adapter refits detections from this length when it joins); shorter
  /// ones take no part and are passed through.
  double min_piece_length = 8.0;

  /// Throws invalid_input for an option outside its range.
  void validate(const char* where) const {
    using rotkit::detail::require_option;
    require_option(max_gap >= 0 && std::isfinite(max_gap), where, "JoinOptions::max_gap", max_gap, "finite and ≥ 0");
    require_option(max_angle_deg > 0 && max_angle_deg < 90, where, "JoinOptions::max_angle_deg", max_angle_deg,
                   "in (0, 90)");
    require_option(max_turn_deg > 0 && max_turn_deg < 90, where, "JoinOptions::max_turn_deg", max_turn_deg,
                   "in (0, 90)");
    require_option(min_piece_length >= 0 && std::isfinite(min_piece_length), where, "JoinOptions::min_piece_length",
                   min_piece_length, "finite and ≥ 0");
    require_option(min_curve_pieces >= 3, where, "JoinOptions::min_curve_pieces", min_curve_pieces, "at least 3");
  }
};

/// A refitted segment, the polarity of its edge and its fit's residuals
/// (LineFit's fields of the same names).
struct EdgePiece {
  Segment segment;
  double polarity = 1;
  double sigma0 = 0;
  int points = 0;

  /// The piece of a successful refit.
  static EdgePiece of(const LineFit& fit) { return EdgePiece{*fit.segment, fit.polarity, fit.sigma0, fit.points}; }
};

/// What join_segments made of its pieces.
struct JoinedSegments {
  std::vector<Segment> segments;  ///< the joined lines, then the pieces left as they were
  int pieces_joined = 0;          ///< input pieces that went into joined lines
  int lines_joined = 0;           ///< joined lines made of them
  int curve_pieces = 0;           ///< input pieces dropped as parts of curves
};

namespace detail {


/// The piece's unit direction, and its unit normal signed by the edge's
/// polarity (the gradient's direction).
struct PieceFrame {
  Eigen::Vector2d t, gradient_normal;
  double length;
};

inline PieceFrame frame_of(const EdgePiece& p) {
  const Eigen::Vector2d d = p.segment.end - p.segment.start;
  PieceFrame f;
  f.length = d.norm();
  f.t = d / f.length;
  f.gradient_normal = p.polarity * Eigen::Vector2d(-f.t.y(), f.t.x());
  return f;
}

/// Whether piece j lies on piece i's line within their joint uncertainty
/// and within max_gap of its extent (the first test of the header comment).
inline bool on_one_line(const EdgePiece& pi, const PieceFrame& fi, const EdgePiece& pj, double max_gap,
                        double chi2_limit) {
  const Eigen::Vector2d nu(-fi.t.y(), fi.t.x());
  const Eigen::Vector2d rel1 = pj.segment.start - pi.segment.start, rel2 = pj.segment.end - pi.segment.start;
  const double s1 = rel1.dot(fi.t), s2 = rel2.dot(fi.t);
  const double gap = std::max(std::min(s1, s2) - fi.length, -std::max(s1, s2));
  if (gap > max_gap) return false;
  const Eigen::Vector2d e(rel1.dot(nu), rel2.dot(nu));
  // i's line at arc length s moves by (1 − λ) e_start + λ e_end, λ = s / L
  const double l1 = s1 / fi.length, l2 = s2 / fi.length;
  Eigen::Matrix2d a;
  a << 1 - l1, l1, 1 - l2, l2;
  const Eigen::Matrix2d sigma = *pj.segment.covariance + a * *pi.segment.covariance * a.transpose();
  const double det = sigma.determinant();
  if (!(det > 0)) return false;
  return e.dot(sigma.inverse() * e) <= chi2_limit;
}

inline int find_root(std::vector<int>& parent, int i) {
  while (parent[std::size_t(i)] != i) {
    parent[std::size_t(i)] = parent[std::size_t(parent[std::size_t(i)])];
    i = parent[std::size_t(i)];
  }
  return i;
}

/// The σ² of a piece's direction (radians²) from its endpoint covariance.
inline double direction_variance(const EdgePiece& p, double length) {
  const Eigen::Matrix2d& c = *p.segment.covariance;
  return (c(0, 0) + c(1, 1) - 2 * c(0, 1)) / (length * length);
}

/// The pieces of one edge, as join_segments sees them: each piece's frame,
/// and whether it can be judged (it has a covariance and a length).
struct PieceSet {
  const std::vector<EdgePiece>& pieces;
  std::vector<PieceFrame> frames;
  std::vector<char> usable;

  explicit PieceSet(const std::vector<EdgePiece>& p) : pieces(p), frames(p.size()), usable(p.size(), 0) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      usable[i] = p[i].segment.covariance.has_value() && p[i].segment.length() > 0;
      if (usable[i]) frames[i] = frame_of(p[i]);
    }
  }
  std::size_t size() const { return pieces.size(); }
};

/// The groups of pieces on one line: pairs within max_angle_deg of each
/// other (compared within bins of the gradient's direction) that each find
/// the other on their line are joined, transitively (union–find).
inline std::vector<std::vector<int>> collinear_groups(const PieceSet& set, const JoinOptions& options) {
  const std::size_t n = set.size();
  const double cos_gate = std::cos(options.max_angle_deg * kDegree);
  const double chi2_2 = chi2_quantile(2, kNormalQuantile99);
  const int bins = std::max(1, int(std::floor(360 / options.max_angle_deg)));
  std::vector<std::vector<int>> by_angle{std::size_t(bins)};
  auto bin_of = [&](std::size_t i) {
    const Eigen::Vector2d& gn = set.frames[i].gradient_normal;
    const double angle = std::atan2(gn.y(), gn.x()) + kPi;  // [0, 2π]
    return std::min(bins - 1, int(angle / (2 * kPi) * bins));
  };
  for (std::size_t i = 0; i < n; ++i) {
    if (set.usable[i]) by_angle[std::size_t(bin_of(i))].push_back(int(i));
  }
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!set.usable[i]) continue;
    const int b = bin_of(i);
    for (int db = -1; db <= 1; ++db) {
      for (int j : by_angle[std::size_t((b + db + bins) % bins)]) {
        if (j <= int(i)) continue;
        const std::size_t uj = std::size_t(j);
        if (set.frames[i].gradient_normal.dot(set.frames[uj].gradient_normal) < cos_gate) continue;
        if (on_one_line(set.pieces[i], set.frames[i], set.pieces[uj], options.max_gap, chi2_2) &&
            on_one_line(set.pieces[uj], set.frames[uj], set.pieces[i], options.max_gap, chi2_2)) {
          parent[std::size_t(find_root(parent, int(i)))] = find_root(parent, j);
        }
      }
    }
  }
  std::vector<std::vector<int>> groups(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (set.usable[i]) groups[std::size_t(find_root(parent, int(i)))].push_back(int(i));
  }
  return groups;
}

/// The group's pieces refitted as one segment along the longest piece's
/// direction over the group's extent, when the joined fit's residuals are
/// no worse than the pieces' own (an F test at 99 %, widened for the
/// correlation of neighbouring gradient samples); else nothing.
template <typename T>
std::optional<Segment> joined_segment(const GradientView<T>& g, const PieceSet& set, const std::vector<int>& group,
                                      const RefitOptions& refit) {
  int longest = group[0];
  for (int i : group) {
    if (set.frames[std::size_t(i)].length > set.frames[std::size_t(longest)].length) longest = i;
  }
  const EdgePiece& base = set.pieces[std::size_t(longest)];
  const Eigen::Vector2d t = set.frames[std::size_t(longest)].t;
  double lo = 0, hi = 0;
  for (int i : group) {
    const EdgePiece& p = set.pieces[std::size_t(i)];
    for (const Eigen::Vector2d& q : {p.segment.start, p.segment.end}) {
      const double s = (q - base.segment.start).dot(t);
      lo = std::min(lo, s);
      hi = std::max(hi, s);
    }
  }
  const Segment span{base.segment.start + lo * t, base.segment.start + hi * t};
  const LineFit joined = refit_segment(g, span, refit);
  if (!joined.segment) return std::nullopt;
  double rss = 0, dof = 0;
  for (int i : group) {
    const EdgePiece& p = set.pieces[std::size_t(i)];
    rss += p.sigma0 * p.sigma0 * (p.points - 2);
    dof += p.points - 2;
  }
  if (!(dof > 0)) return std::nullopt;
  const double rss_joined = joined.sigma0 * joined.sigma0 * (joined.points - 2);
  const double extra_dof = 2.0 * double(group.size() - 1);
  const double pooled = rss / dof;
  const double f = pooled > 0 ? std::max(0.0, rss_joined - rss) / extra_dof / pooled : 0;
  const double widening = (1 + joined.rho) / (1 - joined.rho);
  if (f > widening * f_quantile(extra_dof, dof, kNormalQuantile99)) return std::nullopt;
  return joined.segment;
}

/// Each end of the pieces left (not `consumed`) linked to the nearest end
/// of another within `reach` whose edge turns by less than max_turn_deg:
/// neighbour[2i + k] is the piece linked at end k (0 start, 1 end) of piece
/// i, or −1. The ends lie in a grid of cells `reach` wide: an end's links
/// are in its cell and the eight around it.
inline std::vector<int> end_links(const PieceSet& set, const std::vector<char>& consumed, double reach,
                                  const JoinOptions& options) {
  const std::size_t n = set.size();
  const double cos_turn = std::cos(options.max_turn_deg * kDegree);
  std::vector<int> neighbour(2 * n, -1);
  const double cell = std::max(reach, 1.0);
  auto cell_of = [&](const Eigen::Vector2d& q) {
    return std::make_pair(long(std::floor(q.x() / cell)), long(std::floor(q.y() / cell)));
  };
  std::vector<std::pair<std::pair<long, long>, int>> ends;  // (cell, 2 piece + end)
  for (std::size_t i = 0; i < n; ++i) {
    if (!set.usable[i] || consumed[i]) continue;
    ends.push_back({cell_of(set.pieces[i].segment.start), int(2 * i)});
    ends.push_back({cell_of(set.pieces[i].segment.end), int(2 * i + 1)});
  }
  std::sort(ends.begin(), ends.end());
  auto end_point = [&](int e) {
    const Segment& s = set.pieces[std::size_t(e / 2)].segment;
    return e % 2 == 0 ? s.start : s.end;
  };
  for (const auto& [c, e] : ends) {
    const std::size_t i = std::size_t(e / 2);
    const Eigen::Vector2d end_i = end_point(e);
    double best = reach;
    for (long dx = -1; dx <= 1; ++dx) {
      for (long dy = -1; dy <= 1; ++dy) {
        const std::pair<long, long> key{c.first + dx, c.second + dy};
        auto it = std::lower_bound(ends.begin(), ends.end(), std::make_pair(key, -1));
        for (; it != ends.end() && it->first == key; ++it) {
          const std::size_t j = std::size_t(it->second / 2);
          if (j == i || set.frames[i].gradient_normal.dot(set.frames[j].gradient_normal) < cos_turn) continue;
          const double d = (end_point(it->second) - end_i).norm();
          if (d <= best) {
            best = d;
            neighbour[std::size_t(e)] = int(j);
          }
        }
      }
    }
  }
  return neighbour;
}

/// The chains of mutually linked pieces (end_links), each walked from one
/// of its ends; a piece is in at most one chain.
inline std::vector<std::vector<int>> linked_chains(const PieceSet& set, const std::vector<char>& consumed,
                                                   const std::vector<int>& neighbour) {
  const std::size_t n = set.size();
  std::vector<std::vector<int>> chains;
  std::vector<char> walked(n, 0);
  auto linked = [&](std::size_t a, int b) { return neighbour[2 * a] == b || neighbour[2 * a + 1] == b; };
  for (std::size_t first = 0; first < n; ++first) {
    if (!set.usable[first] || consumed[first] || walked[first]) continue;
    // an end of a chain: at most one mutual link
    int links = 0;
    for (int k = 0; k < 2; ++k) {
      const int j = neighbour[2 * first + std::size_t(k)];
      links += j >= 0 && linked(std::size_t(j), int(first)) ? 1 : 0;
    }
    if (links == 2) continue;
    std::vector<int> chain{int(first)};
    walked[first] = 1;
    for (;;) {
      const std::size_t last = std::size_t(chain.back());
      int next = -1;
      for (int k = 0; k < 2; ++k) {
        const int j = neighbour[2 * last + std::size_t(k)];
        if (j >= 0 && !walked[std::size_t(j)] && linked(std::size_t(j), int(last))) next = j;
      }
      if (next < 0) break;
      walked[std::size_t(next)] = 1;
      chain.push_back(next);
    }
    chains.push_back(std::move(chain));
  }
  return chains;
}

/// Whether a chain of pieces is a curve: oriented along the chain, each
/// piece turns from the one before by more than 3σ of the two directions,
/// always the same way.
inline bool turns_steadily(const PieceSet& set, const std::vector<int>& chain) {
  int sense = 0;
  Eigen::Vector2d previous_t = Eigen::Vector2d::Zero();
  for (std::size_t c = 0; c < chain.size(); ++c) {
    const std::size_t i = std::size_t(chain[c]);
    const Segment& si = set.pieces[i].segment;
    // towards the next piece's midpoint; the last piece along the one before
    const Eigen::Vector2d towards =
        c + 1 < chain.size() ? Eigen::Vector2d((set.pieces[std::size_t(chain[c + 1])].segment.start +
                                                set.pieces[std::size_t(chain[c + 1])].segment.end) / 2 -
                                               (si.start + si.end) / 2)
                             : previous_t;
    const Eigen::Vector2d ti = set.frames[i].t.dot(towards) < 0 ? Eigen::Vector2d(-set.frames[i].t) : set.frames[i].t;
    if (c > 0) {
      const std::size_t p = std::size_t(chain[c - 1]);
      const double turn = std::atan2(previous_t.x() * ti.y() - previous_t.y() * ti.x(), previous_t.dot(ti));
      const double sigma = std::sqrt(direction_variance(set.pieces[p], set.frames[p].length) +
                                     direction_variance(set.pieces[i], set.frames[i].length));
      const int s = turn > 0 ? 1 : -1;
      if (!(std::abs(turn) > 3 * sigma) || (sense != 0 && s != sense)) return false;
      sense = s;
    }
    previous_t = ti;
  }
  return true;
}

}  // namespace detail

/// Joins the refitted pieces of edges and drops curves (the header
/// comment): `pieces` are the refit's outcomes (those without a covariance
/// are passed through untouched), `g` the gradient they were refitted on.
template <typename T>
JoinedSegments join_segments(const GradientView<T>& g, const std::vector<EdgePiece>& pieces,
                             const RefitOptions& refit, const JoinOptions& options) {
  const char* where = "legoland::join_segments";
  options.validate(where);
  refit.validate(where);
  const detail::PieceSet set(pieces);
  const std::size_t n = set.size();
  JoinedSegments out;
  // 1: joined into a line; 2: shorter than min_piece_length, no part
  std::vector<char> consumed(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (pieces[i].segment.length() < options.min_piece_length) consumed[i] = 2;
  }
  for (const std::vector<int>& found : detail::collinear_groups(set, options)) {
    std::vector<int> group;
    for (int i : found) {
      if (consumed[std::size_t(i)] == 0) group.push_back(i);
    }
    if (group.size() < 2) continue;
    const std::optional<Segment> joined = detail::joined_segment(g, set, group, refit);
    if (!joined) continue;
    out.segments.push_back(*joined);
    out.pieces_joined += int(group.size());
    ++out.lines_joined;
    for (int i : group) consumed[std::size_t(i)] = 1;
  }
  // Curves among the pieces left. The refit extends each piece up to
  // `extension` beyond its detected end while the edge goes on, so the
  // refitted pieces of a chain overlap by up to twice that: ends are linked
  // within max_gap plus it.
  const double reach = options.max_gap + 2 * refit.extension;
  const std::vector<int> neighbour = detail::end_links(set, consumed, reach, options);
  std::vector<char> curve(n, 0);
  for (const std::vector<int>& chain : detail::linked_chains(set, consumed, neighbour)) {
    if (int(chain.size()) < options.min_curve_pieces || !detail::turns_steadily(set, chain)) continue;
    for (int i : chain) curve[std::size_t(i)] = 1;
    out.curve_pieces += int(chain.size());
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (consumed[i] == 1 || (options.drop_curves && curve[i])) continue;
    out.segments.push_back(pieces[i].segment);
  }
  return out;
}

}  // namespace legoland
}  // namespace rotkit
