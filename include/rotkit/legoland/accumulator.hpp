#pragma once
// rotkit::legoland — the gnomonic accumulator of the 3-sphere clustering
// (Förstner 1999, sec. 4.3; docs/paper.md, errata 9–10).
//
// The gnomonic projection of S³ onto the tangent space at the identity maps
// q = (w, v) to the Cayley vector u = v/w: great circles become straight lines,
// and the central Voronoi cell of the octahedral group becomes the truncated
// cube |u_i| ≤ √2 − 1, |u1| + |u2| + |u3| ≤ 1 (erratum 9). The accumulator is a
// dense grid of N³ cells over the cube [−(√2−1), √2−1]³ plus a guard band of
// `margin` cells on every side, so that smoothing near the cube's faces sees
// the votes of the rotations just across them.
//
// Lines are drawn by 3D Bresenham, as in the paper (one cell per unit step
// along the line's dominant axis), or conservatively (every cell the line
// passes through); each voter adds at most once to a cell. The raw votes are
// then smoothed by a separable Gaussian into a second grid, which is searched
// for peaks inside the central cell; the raw votes place them.

#include <Eigen/Core>
#include <Eigen/Geometry>  // MatrixBase::cross, declared in Core but defined here

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "rotkit/detail/checks.hpp"

namespace rotkit {
namespace legoland {

/// How a line is drawn into the accumulator's cells.
enum class Rasterizer {
  /// 3D Bresenham: one cell per unit step along the line's dominant axis, the
  /// cell that holds the line at the middle of the step; consecutive cells
  /// are 26-connected (the paper's filling).
  bresenham,
  /// Every cell the line passes through (face-connected; 1 + the number of
  /// cell boundaries crossed, about 1.8× Bresenham's cells on average).
  conservative,
};

/// The rasterizers by their names ("bresenham", "conservative"), as the
/// command lines of the evaluation programs take them.
inline std::map<std::string, Rasterizer> rasterizers_by_name() {
  return {{"bresenham", Rasterizer::bresenham}, {"conservative", Rasterizer::conservative}};
}

class GnomonicAccumulator {
 public:
  /// √2 − 1: half the side of the cube that holds the central cell.
  static double extent() { return std::sqrt(2.0) - 1; }

  /// A peak: its position u (refined inside the cell), value, and cell.
  struct Peak {
    Eigen::Vector3d u;
    float value;
    Eigen::Vector3i cell;
  };

  /// `cells` per axis over the cube (4…1024), a guard band of `margin` cells
  /// (0…cells), and the way lines are drawn.
  explicit GnomonicAccumulator(int cells = 64, int margin = 2, Rasterizer rasterizer = Rasterizer::bresenham)
      : cells_(cells), margin_(margin), rasterizer_(rasterizer) {
    if (cells < 4 || cells > 1024) rotkit::detail::fail("GnomonicAccumulator", "cells must be in [4, 1024]");
    if (margin < 0 || margin > cells) rotkit::detail::fail("GnomonicAccumulator", "margin must be in [0, cells]");
    if (rasterizer != Rasterizer::bresenham && rasterizer != Rasterizer::conservative) {
      rotkit::detail::fail("GnomonicAccumulator", "unknown rasterizer");
    }
    side_ = cells_ + 2 * margin_;
    h_ = 2 * extent() / cells_;
    lo_ = -extent() - margin_ * h_;
    store_.assign(std::size_t(side_) * std::size_t(side_) * std::size_t(side_), Cell{0.0f, 0u});
  }

  int cells() const { return cells_; }
  int margin() const { return margin_; }
  Rasterizer rasterizer() const { return rasterizer_; }
  /// Cells per axis including the guard band.
  int side() const { return side_; }
  /// Width of a cell in u.
  double cell_size() const { return h_; }

  /// Removes every vote and the smoothed values.
  void clear() {
    std::fill(store_.begin(), store_.end(), Cell{0.0f, 0u});
    smoothed_.clear();
    voter_ = 1;
  }

  /// Starts a new voter: from now on each cell takes at most one vote until
  /// the next call.
  void begin_voter() {
    if (++voter_ == 0) {  // wrapped after 2³² voters: forget the old stamps
      for (Cell& c : store_) c.stamp = 0;
      voter_ = 1;
    }
  }

  /// The cell that holds u (possibly outside the grid).
  Eigen::Vector3i cell_of(const Eigen::Vector3d& u) const {
    return Eigen::Vector3i(int(std::floor((u.x() - lo_) / h_)), int(std::floor((u.y() - lo_) / h_)),
                           int(std::floor((u.z() - lo_) / h_)));
  }
  /// The centre of a cell.
  Eigen::Vector3d centre_of(const Eigen::Vector3i& c) const {
    return Eigen::Vector3d(lo_ + (c.x() + 0.5) * h_, lo_ + (c.y() + 0.5) * h_, lo_ + (c.z() + 0.5) * h_);
  }
  bool inside(const Eigen::Vector3i& c) const {
    return c.x() >= 0 && c.y() >= 0 && c.z() >= 0 && c.x() < side_ && c.y() < side_ && c.z() < side_;
  }

  /// Votes `weight` along the line p + τ d (all τ) where it crosses the grid;
  /// returns the number of cells that took the vote.
  int add_line(const Eigen::Vector3d& p, const Eigen::Vector3d& d, float weight = 1.0f) {
    // Most of a segment's lines miss the grid: a line farther from the centre
    // than the grid's circumradius cannot meet it (|p × d|² > r² |d|²), which
    // is cheaper to see than the clipping.
    const double r = (side_ * h_) * 0.8660254037844387;  // half the diagonal: √3/2 × side
    if (p.cross(d).squaredNorm() > r * r * d.squaredNorm()) return 0;
    return draw(p, d, -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(), weight);
  }

  /// Votes along the segment from u0 to u1, clipped to the grid; returns the
  /// number of cells that took the vote.
  int add_segment(const Eigen::Vector3d& u0, const Eigen::Vector3d& u1, float weight = 1.0f) {
    return draw(u0, u1 - u0, 0.0, 1.0, weight);
  }

  /// The raw votes of a cell (inside the grid).
  float raw_vote(const Eigen::Vector3i& c) const { return store_[index(c.x(), c.y(), c.z())].votes; }

  /// Separable Gaussian smoothing of the raw votes into the smoothed values,
  /// σ in cells (kernel radius 3σ rounded, at least 1), zero outside the grid;
  /// σ ≤ 0 copies the raw votes. The raw votes stay as they are. The passes
  /// along x and y run one z slice at a time into a ring of 2·radius + 1
  /// slices, from which the z pass writes each output slice: the grid is read
  /// and written once, and every inner loop runs along contiguous memory, so
  /// the compiler vectorises it.
  void smooth(double sigma_cells) {
    const std::size_t n = std::size_t(side_), slice = n * n;
    smoothed_.resize(slice * n);
    if (!(sigma_cells > 0)) {
      for (std::size_t i = 0; i < store_.size(); ++i) smoothed_[i] = store_[i].votes;
      return;
    }
    const int radius = std::max(1, int(std::lround(3 * sigma_cells)));
    // the kernel's half w[|t|], t = −radius…radius, normalised
    std::vector<float> w(std::size_t(radius) + 1);
    double sum = 0;
    for (int t = 0; t <= radius; ++t) {
      const double k = std::exp(-0.5 * t * t / (sigma_cells * sigma_cells));
      w[std::size_t(t)] = float(k);
      sum += t == 0 ? k : 2 * k;
    }
    for (float& k : w) k = float(k / sum);
    const std::size_t taps = 2 * std::size_t(radius) + 1;
    ring_.resize(taps * slice);
    planar_.resize(slice);
    padded_.assign(n + 2 * std::size_t(radius), 0.0f);
    below_.assign(std::size_t(radius) + 1, nullptr);
    above_.assign(std::size_t(radius) + 1, nullptr);
    std::size_t ready = 0;  // slices smoothed along x and y so far
    for (std::size_t z = 0; z < n; ++z) {
      for (; ready < n && ready <= z + std::size_t(radius); ++ready) {
        smooth_slice(ready, w, &ring_[(ready % taps) * slice]);
      }
      for (std::size_t t = 1; t <= std::size_t(radius); ++t) {
        below_[t] = z >= t ? &ring_[((z - t) % taps) * slice] : nullptr;
        above_[t] = z + t < n ? &ring_[((z + t) % taps) * slice] : nullptr;
      }
      weigh(&smoothed_[z * slice], &ring_[(z % taps) * slice], below_.data(), above_.data(), w, slice);
    }
  }

  /// Whether smooth() has run since the last vote or clear().
  bool smoothed() const { return !smoothed_.empty(); }
  /// The smoothed value of a cell; needs smoothed().
  float smoothed_value(const Eigen::Vector3i& c) const { return smoothed_values()[index(c.x(), c.y(), c.z())]; }
  /// The smoothed grid, x fastest, then y, then z; needs smoothed().
  const std::vector<float>& smoothed_values() const {
    if (!smoothed()) {
      rotkit::detail::fail("GnomonicAccumulator", "no smoothed values: call smooth() after the last vote");
    }
    return smoothed_;
  }

  /// Whether u lies in the central Voronoi cell of the octahedral group (the
  /// truncated cube), widened by `slack` in u.
  static bool in_central_cell(const Eigen::Vector3d& u, double slack = 0) {
    return u.cwiseAbs().maxCoeff() <= extent() + slack && u.cwiseAbs().sum() <= 1 + slack;
  }

  /// The maximum of the raw votes within `radius` cells (Chebyshev) of
  /// `cell`, with u refined by a parabola along each axis. Places a peak
  /// found on the smoothed values: smoothing damps the point where many vote
  /// surfaces meet more than the surfaces themselves, and can move the
  /// smoothed maximum by a cell or two.
  Peak maximum_near(const Eigen::Vector3i& cell, int radius) const {
    Eigen::Vector3i best = cell;
    float best_value = -1;
    for (int dz = -radius; dz <= radius; ++dz) {
      for (int dy = -radius; dy <= radius; ++dy) {
        for (int dx = -radius; dx <= radius; ++dx) {
          const Eigen::Vector3i c = cell + Eigen::Vector3i(dx, dy, dz);
          if (c.minCoeff() < 1 || c.maxCoeff() >= side_ - 1) continue;
          const float v = raw_vote(c);
          if (v > best_value) {
            best_value = v;
            best = c;
          }
        }
      }
    }
    if (best_value < 0) return {centre_of(cell), 0.0f, cell};
    return {place(best, [this](std::size_t i) { return store_[i].votes; }), best_value, best};
  }

  /// Up to `count` peaks of the smoothed values (needs smoothed()), highest
  /// first: cells inside the central cell that are not lower than any of
  /// their 26 neighbours, at least `separation` cells apart (Chebyshev), with
  /// values ≥ min_value and ≥ a quarter of the highest value; u refined by a
  /// parabola through the neighbours along each axis.
  std::vector<Peak> peaks(int count, int separation, float min_value = 0) const {
    const std::vector<float>& values = smoothed_values();
    std::vector<Peak> candidates;
    const double slack = 0.5 * h_;
    // Only cells within a factor 4 of the highest can be among the peaks that
    // matter; skipping the rest makes the 26-neighbour test rare.
    const float top = *std::max_element(values.begin(), values.end());
    min_value = std::max(min_value, 0.25f * top);
    for (int z = 1; z + 1 < side_; ++z) {
      for (int y = 1; y + 1 < side_; ++y) {
        for (int x = 1; x + 1 < side_; ++x) {
          const float v = values[index(x, y, z)];
          if (v <= 0 || v < min_value) continue;
          bool maximum = true;
          for (int dz = -1; dz <= 1 && maximum; ++dz) {
            for (int dy = -1; dy <= 1 && maximum; ++dy) {
              for (int dx = -1; dx <= 1 && maximum; ++dx) {
                if (dx == 0 && dy == 0 && dz == 0) continue;
                const float w = values[index(x + dx, y + dy, z + dz)];
                // ties go to the lower index, so a plateau gives one peak
                if (w > v || (w == v && index(x + dx, y + dy, z + dz) < index(x, y, z))) maximum = false;
              }
            }
          }
          if (!maximum) continue;
          const Eigen::Vector3i c(x, y, z);
          if (!in_central_cell(centre_of(c), slack)) continue;
          candidates.push_back({place(c, [&values](std::size_t i) { return values[i]; }), v, c});
        }
      }
    }
    std::sort(candidates.begin(), candidates.end(), [](const Peak& a, const Peak& b) { return a.value > b.value; });
    std::vector<Peak> out;
    for (const Peak& p : candidates) {
      if (int(out.size()) >= count) break;
      bool close = false;
      for (const Peak& q : out) close = close || (p.cell - q.cell).cwiseAbs().maxCoeff() < separation;
      if (!close) out.push_back(p);
    }
    return out;
  }

 private:
  std::size_t index(int x, int y, int z) const {
    return (std::size_t(z) * std::size_t(side_) + std::size_t(y)) * std::size_t(side_) + std::size_t(x);
  }

  /// The position of a maximum at cell c of the values value(index). A
  /// plateau (neighbours of exactly the same value, as the raw votes of
  /// noise-free data have: every cell near the point where the surfaces meet
  /// gets every vote) is placed at the centroid of its cells within
  /// kPlateauRadius, the point the surfaces bound; taking its first cell
  /// instead was up to two cells off. A strict maximum is refined by a
  /// parabola through its neighbours along each axis.
  template <typename Value>
  Eigen::Vector3d place(const Eigen::Vector3i& c, const Value& value) const {
    constexpr int kPlateauRadius = 4;
    constexpr int kBox = 2 * kPlateauRadius + 1;
    const float v = value(index(c.x(), c.y(), c.z()));
    // most maxima are strict, and skip the plateau search and its allocations
    bool tied = false;
    for (int dz = -1; dz <= 1 && !tied; ++dz) {
      for (int dy = -1; dy <= 1 && !tied; ++dy) {
        for (int dx = -1; dx <= 1 && !tied; ++dx) {
          const Eigen::Vector3i q = c + Eigen::Vector3i(dx, dy, dz);
          tied = q != c && inside(q) && value(index(q.x(), q.y(), q.z())) == v;
        }
      }
    }
    if (!tied) return parabola(c, v, value);
    // the plateau: cells of value v connected to c (26-neighbourhood)
    std::vector<Eigen::Vector3i> plateau{c};
    std::vector<bool> seen(std::size_t(kBox * kBox * kBox), false);
    auto slot = [&](const Eigen::Vector3i& q) {
      const Eigen::Vector3i r = q - c + Eigen::Vector3i::Constant(kPlateauRadius);
      return std::size_t((r.z() * kBox + r.y()) * kBox + r.x());
    };
    seen[slot(c)] = true;
    for (std::size_t next = 0; next < plateau.size(); ++next) {
      const Eigen::Vector3i p = plateau[next];
      for (int dz = -1; dz <= 1; ++dz) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const Eigen::Vector3i q = p + Eigen::Vector3i(dx, dy, dz);
            if ((q - c).cwiseAbs().maxCoeff() > kPlateauRadius || !inside(q) || seen[slot(q)]) continue;
            seen[slot(q)] = true;
            if (value(index(q.x(), q.y(), q.z())) == v) plateau.push_back(q);
          }
        }
      }
    }
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3i& p : plateau) sum += centre_of(p);
    return sum / double(plateau.size());
  }

  /// A strict maximum v at cell c, refined by a parabola along each axis.
  template <typename Value>
  Eigen::Vector3d parabola(const Eigen::Vector3i& c, float v, const Value& value) const {
    Eigen::Vector3d u = centre_of(c);
    for (int axis = 0; axis < 3; ++axis) {
      Eigen::Vector3i lo = c, hi = c;
      lo(axis) -= 1;
      hi(axis) += 1;
      if (!inside(lo) || !inside(hi)) continue;
      const double a = value(index(lo.x(), lo.y(), lo.z())), d = value(index(hi.x(), hi.y(), hi.z()));
      const double curvature = a - 2 * double(v) + d;
      if (curvature < 0) u(axis) += std::clamp(0.5 * (a - d) / curvature, -0.5, 0.5) * h_;
    }
    return u;
  }

  /// One weighted sum of smooth(): out[x] = w[0] centre[x] + Σ_{t=1…r}
  /// w[t] (below[t][x] + above[t][x]) for x < count, r = w.size() − 1; a
  /// null below[t] or above[t] is a row outside the grid (zero). Kernels of
  /// radius ≤ 3 with every row present (all but the grid's borders) take a
  /// loop with the taps unrolled, which writes each output once.
  static void weigh(float* out, const float* centre, const float* const* below, const float* const* above,
                    const std::vector<float>& w, std::size_t count) {
    const std::size_t radius = w.size() - 1;
    bool complete = true;
    for (std::size_t t = 1; t <= radius; ++t) complete = complete && below[t] && above[t];
    if (complete && radius == 1) return weigh_unrolled<1>(out, centre, below, above, w.data(), count);
    if (complete && radius == 2) return weigh_unrolled<2>(out, centre, below, above, w.data(), count);
    if (complete && radius == 3) return weigh_unrolled<3>(out, centre, below, above, w.data(), count);
    for (std::size_t x = 0; x < count; ++x) out[x] = w[0] * centre[x];
    for (std::size_t t = 1; t <= radius; ++t) {
      const float k = w[t];
      const float *lo = below[t], *hi = above[t];
      if (lo && hi) {
        for (std::size_t x = 0; x < count; ++x) out[x] += k * (lo[x] + hi[x]);
      } else if (lo || hi) {
        const float* one = lo ? lo : hi;
        for (std::size_t x = 0; x < count; ++x) out[x] += k * one[x];
      }
    }
  }
  template <int R>
  static void weigh_unrolled(float* out, const float* centre, const float* const* below, const float* const* above,
                             const float* w, std::size_t count) {
    const float* lo[R + 1];
    const float* hi[R + 1];
    float k[R + 1];
    for (int t = 0; t <= R; ++t) {
      lo[t] = below[t];
      hi[t] = above[t];
      k[t] = w[t];
    }
    for (std::size_t x = 0; x < count; ++x) {
      float sum = k[0] * centre[x];
      for (int t = 1; t <= R; ++t) sum += k[t] * (lo[t][x] + hi[t][x]);
      out[x] = sum;
    }
  }

  /// The x and y passes of smooth() over slice z of the raw votes, into out.
  void smooth_slice(std::size_t z, const std::vector<float>& w, float* out) {
    const std::size_t n = std::size_t(side_), slice = n * n, radius = w.size() - 1;
    const Cell* raw = &store_[z * slice];
    float* pad = padded_.data() + radius;  // zeros on both sides stay zeros
    for (std::size_t t = 1; t <= radius; ++t) {
      below_[t] = pad - t;
      above_[t] = pad + t;
    }
    for (std::size_t y = 0; y < n; ++y) {  // x: each row through a zero-padded copy
      for (std::size_t x = 0; x < n; ++x) pad[x] = raw[y * n + x].votes;
      weigh(&planar_[y * n], pad, below_.data(), above_.data(), w, n);
    }
    for (std::size_t y = 0; y < n; ++y) {  // y: whole rows, zero beyond the grid
      for (std::size_t t = 1; t <= radius; ++t) {
        below_[t] = y >= t ? &planar_[(y - t) * n] : nullptr;
        above_[t] = y + t < n ? &planar_[(y + t) * n] : nullptr;
      }
      weigh(out + y * n, &planar_[y * n], below_.data(), above_.data(), w, n);
    }
  }

  /// The part of a line inside the grid, in continuous cell coordinates
  /// (cell c spans [c, c + 1) on each axis): the dominant axis m and the
  /// minor axes i, j; the major coordinate runs from sm to em (ascending),
  /// where the minor coordinates are (si, sj) and (ei, ej); the minor
  /// coordinates change by slope_i, slope_j (|·| ≤ 1) per unit of major.
  struct Clipped {
    int m, i, j;
    double sm, em, si, sj, ei, ej, slope_i, slope_j;
  };

  /// Clips p + τ d, τ ∈ [t0, t1], to the box shrunk by a millionth of a cell,
  /// so that every coordinate of the result lies in (0, side): truncation is
  /// then ⌊·⌋, and no cell index needs clamping. False if nothing is left.
  bool clip(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double t0, double t1, Clipped& out) const {
    const double inset = 1e-6 * h_, box_lo = lo_ + inset, box_hi = lo_ + side_ * h_ - inset;
    for (int a = 0; a < 3; ++a) {  // slab method
      if (d(a) == 0) {
        if (p(a) < box_lo || p(a) > box_hi) return false;
        continue;
      }
      double ta = (box_lo - p(a)) / d(a), tb = (box_hi - p(a)) / d(a);
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (!(t0 < t1)) return false;
    Eigen::Index major;
    d.cwiseAbs().maxCoeff(&major);
    out.m = int(major);
    out.i = (out.m + 1) % 3;
    out.j = (out.m + 2) % 3;
    const double inv_h = 1 / h_;
    const Eigen::Vector3d a0 = (p + t0 * d - Eigen::Vector3d::Constant(lo_)) * inv_h;
    const Eigen::Vector3d a1 = (p + t1 * d - Eigen::Vector3d::Constant(lo_)) * inv_h;
    const bool ascending = d(out.m) > 0;
    const Eigen::Vector3d& s = ascending ? a0 : a1;
    const Eigen::Vector3d& e = ascending ? a1 : a0;
    out.sm = s(out.m);
    out.em = e(out.m);
    out.si = s(out.i);
    out.sj = s(out.j);
    out.ei = e(out.i);
    out.ej = e(out.j);
    out.slope_i = d(out.i) / d(out.m);  // the same for either direction of d
    out.slope_j = d(out.j) / d(out.m);
    return true;
  }

  /// Votes along p + τ d, τ ∈ [t0, t1], with the accumulator's rasterizer.
  int draw(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double t0, double t1, float weight) {
    if (!p.allFinite() || !d.allFinite()) return 0;
    smoothed_.clear();  // the smoothed values no longer describe the votes
    if (d.squaredNorm() == 0) {  // a point: its cell, if inside
      const Eigen::Vector3i c = cell_of(p);
      if (!inside(c) || !(t0 <= t1)) return 0;
      return vote(index(c.x(), c.y(), c.z()), weight);
    }
    Clipped c;
    if (!clip(p, d, t0, t1, c)) return 0;
    return rasterizer_ == Rasterizer::bresenham ? draw_bresenham(c, weight) : draw_conservative(c, weight);
  }

  /// One vote of the current voter into the cell at `at`; 1 if it took it.
  int vote(std::size_t at, float weight) {
    Cell& cell = store_[at];
    if (cell.stamp == voter_) return 0;
    cell.stamp = voter_;
    cell.votes += weight;
    return 1;
  }

  /// The strides of the dominant and the minor axes in store_.
  struct Strides {
    std::size_t m, i, j;
  };
  Strides strides(const Clipped& c) const {
    const std::size_t along[3] = {1, std::size_t(side_), std::size_t(side_) * std::size_t(side_)};
    return {along[c.m], along[c.i], along[c.j]};
  }

  /// 3D Bresenham: for each major cell k from ⌊sm⌋ to ⌊em⌋, the cell that
  /// holds the line at major coordinate k + ½ (clamped to the clipped ends).
  /// Between the end cells the minor coordinates advance by their slopes in
  /// 32.32 fixed point: the integer part is the cell and the fraction is
  /// Bresenham's error term, which carries into the cell when it passes 1 —
  /// one addition per axis and step, and exact to 2⁻³² cell per step (a
  /// millionth of a cell over the longest line, within the clipping's
  /// inset). Because |slope| ≤ 1, consecutive cells are 26-connected.
  int draw_bresenham(const Clipped& c, float weight) {
    const Strides s = strides(c);
    const long first = long(c.sm), last = long(c.em);
    auto cell_at = [&](long k, double major) {
      const double di = c.si + (major - c.sm) * c.slope_i, dj = c.sj + (major - c.sm) * c.slope_j;
      return std::size_t(k) * s.m + std::size_t(di) * s.i + std::size_t(dj) * s.j;
    };
    int voted = vote(cell_at(first, std::clamp(double(first) + 0.5, c.sm, c.em)), weight);
    if (last == first) return voted;
    constexpr double kOne = 4294967296.0;  // 2³²: the fixed point's unit
    const double start = double(first) + 1.5;
    std::int64_t fi = std::int64_t((c.si + (start - c.sm) * c.slope_i) * kOne);
    std::int64_t fj = std::int64_t((c.sj + (start - c.sm) * c.slope_j) * kOne);
    const std::int64_t step_i = std::llround(c.slope_i * kOne), step_j = std::llround(c.slope_j * kOne);
    std::size_t at_major = std::size_t(first + 1) * s.m;
    for (long k = first + 1; k < last; ++k) {
      voted += vote(at_major + std::size_t(fi >> 32) * s.i + std::size_t(fj >> 32) * s.j, weight);
      fi += step_i;
      fj += step_j;
      at_major += s.m;
    }
    return voted + vote(cell_at(last, std::min(double(last) + 0.5, c.em)), weight);
  }

  /// Votes in every cell the line passes through (a conservative
  /// rasterisation: a surface crossing a cell always votes there). The line
  /// is cut into slabs of the dominant axis; within a slab it crosses at most
  /// one boundary of each minor axis, so each slab holds 1 to 3 cells, found
  /// from the minor coordinates at the slab's two ends in the order of the
  /// crossings. Each slab is computed from its index alone — no chain of
  /// dependent comparisons from cell to cell, as in the classic voxel walk
  /// (Amanatides & Woo 1987), which visits the same cells.
  int draw_conservative(const Clipped& c, float weight) {
    const Strides s = strides(c);
    int voted = 0;
    auto at = [&](long k, long ci, long cj) {
      voted += vote(std::size_t(k) * s.m + std::size_t(ci) * s.i + std::size_t(cj) * s.j, weight);
    };
    // One slab: from minor coordinates (ai, aj) to (bi, bj), cells in the
    // order of the boundary crossings.
    auto slab = [&](long k, double ai, double aj, double bi, double bj, long ci0, long cj0, long ci1, long cj1) {
      at(k, ci0, cj0);
      if (ci0 != ci1 && cj0 != cj1) {
        const double ti = (double(std::max(ci0, ci1)) - ai) / (bi - ai);
        const double tj = (double(std::max(cj0, cj1)) - aj) / (bj - aj);
        if (ti <= tj) at(k, ci1, cj0);
        if (tj <= ti) at(k, ci0, cj1);
        at(k, ci1, cj1);
      } else if (ci0 != ci1) {
        at(k, ci1, cj0);
      } else if (cj0 != cj1) {
        at(k, ci0, cj1);
      }
    };
    // the minor coordinates at the start of each slab, carried from the end
    // of the previous one; slab k ends at major coordinate k + 1
    const long first = long(c.sm), last = long(c.em);
    double ai = c.si, aj = c.sj;
    long ci0 = long(ai), cj0 = long(aj);
    for (long k = first; k < last; ++k) {
      const double bi = c.si + (double(k + 1) - c.sm) * c.slope_i, bj = c.sj + (double(k + 1) - c.sm) * c.slope_j;
      const long ci1 = long(bi), cj1 = long(bj);
      slab(k, ai, aj, bi, bj, ci0, cj0, ci1, cj1);
      ai = bi;
      aj = bj;
      ci0 = ci1;
      cj0 = cj1;
    }
    slab(last, ai, aj, c.ei, c.ej, ci0, cj0, long(c.ei), long(c.ej));  // the last slab ends at the exit
    return voted;
  }

  int cells_, margin_;
  Rasterizer rasterizer_;
  int side_;
  double h_, lo_;

  /// The votes of a cell and the last voter that added to it, side by side:
  /// a vote touches one cache line, not two (lines along z stride by side²).
  struct Cell {
    float votes;
    std::uint32_t stamp;
  };
  std::vector<Cell> store_;
  std::vector<float> smoothed_;  // empty unless smooth() has run since the last vote
  // smoothing's buffers, kept between calls
  std::vector<float> ring_, planar_, padded_;
  std::vector<const float*> below_, above_;  // the rows of each tap of the pass running
  std::uint32_t voter_ = 1;  // stamps start at 0: the first voter needs no begin_voter()
};

}  // namespace legoland
}  // namespace rotkit
