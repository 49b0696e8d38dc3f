#pragma once
// rotkit::legoland — the gnomonic accumulator of the 3-sphere clustering
// (Förstner 1999, sec. 4.3; PAPER.md errata 9–10).
//
// The gnomonic projection of S³ onto the tangent space at the identity maps
// q = (w, v) to the Cayley vector u = v/w: great circles become straight lines,
// and the central Voronoi cell of the octahedral group becomes the truncated
// cube |u_i| ≤ √2 − 1, |u1| + |u2| + |u3| ≤ 1 (erratum 9). The accumulator is a
// dense grid of N³ cells over the cube [−(√2−1), √2−1]³ plus a guard band of
// `margin` cells on every side, so that smoothing near the cube's faces sees
// the votes of the rotations just across them. Lines are rasterised
// conservatively (every cell a line passes through: the voxel walk that
// generalises the paper's Bresenham lines), each voter adding at most once to
// a cell; the grid is then smoothed by a
// separable Gaussian and searched for peaks inside the central cell.

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "rotkit/detail/checks.hpp"

namespace rotkit {
namespace legoland {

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

  /// `cells` per axis over the cube (≥ 4), and a guard band of `margin` cells.
  explicit GnomonicAccumulator(int cells = 64, int margin = 2) : cells_(cells), margin_(margin) {
    if (cells < 4 || cells > 1024) rotkit::detail::fail("GnomonicAccumulator", "cells must be in [4, 1024]");
    if (margin < 0 || margin > cells) rotkit::detail::fail("GnomonicAccumulator", "margin must be in [0, cells]");
    side_ = cells_ + 2 * margin_;
    h_ = 2 * extent() / cells_;
    lo_ = -extent() - margin_ * h_;
    const std::size_t n = std::size_t(side_) * std::size_t(side_) * std::size_t(side_);
    store_.assign(n, Cell{0.0f, 0u});
    grid_.assign(n, 0.0f);
  }

  int cells() const { return cells_; }
  int margin() const { return margin_; }
  /// Cells per axis including the guard band.
  int side() const { return side_; }
  /// Width of a cell in u.
  double cell_size() const { return h_; }

  void clear() {
    std::fill(store_.begin(), store_.end(), Cell{0.0f, 0u});
    std::fill(grid_.begin(), grid_.end(), 0.0f);
    voter_ = 1;
    stale_ = false;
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
  /// The value of a cell: its votes, or after smooth() the smoothed votes.
  float value(const Eigen::Vector3i& c) const { return grid()[index(c.x(), c.y(), c.z())]; }
  const std::vector<float>& values() const { return grid(); }

  /// Votes `weight` along the line p + τ d (all τ) where it crosses the grid;
  /// returns the number of cells that took the vote.
  int add_line(const Eigen::Vector3d& p, const Eigen::Vector3d& d, float weight = 1.0f) {
    // Most of a segment's lines miss the grid: a line farther from the centre
    // than the grid's circumradius cannot meet it (|p × d|² > r² |d|²), which
    // is cheaper to see than the clipping.
    const double r = (side_ * h_) * 0.8660254037844387;  // half the diagonal: √3/2 × side
    if (p.cross(d).squaredNorm() > r * r * d.squaredNorm()) return 0;
    return traverse(p, d, -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(), weight);
  }

  /// Votes along the segment from u0 to u1, clipped to the grid.
  int add_segment(const Eigen::Vector3d& u0, const Eigen::Vector3d& u1, float weight = 1.0f) {
    return traverse(u0, u1 - u0, 0.0, 1.0, weight);
  }

  /// Separable Gaussian smoothing of the votes into values(), σ in cells
  /// (kernel radius 3σ rounded, at least 1), zero outside the grid; σ ≤ 0
  /// does nothing. The raw votes stay available (raw_vote, maximum_near);
  /// a vote added afterwards makes values() the raw votes again. Every pass
  /// runs along contiguous memory, so the compiler vectorises it.
  void smooth(double sigma_cells) {
    if (!(sigma_cells > 0)) return;
    const int radius = std::max(1, int(std::lround(3 * sigma_cells)));
    std::vector<float> kernel(std::size_t(2 * radius + 1));
    float sum = 0;
    for (int t = -radius; t <= radius; ++t) {
      kernel[std::size_t(t + radius)] = float(std::exp(-0.5 * t * t / (sigma_cells * sigma_cells)));
      sum += kernel[std::size_t(t + radius)];
    }
    for (float& k : kernel) k /= sum;
    std::vector<float>& votes = const_cast<std::vector<float>&>(grid());
    scratch_.resize(votes.size());
    const std::size_t n = std::size_t(side_);
    // x: each row copied into a zero-padded buffer, then convolved
    std::vector<float> padded(n + 2 * std::size_t(radius), 0.0f);
    for (std::size_t row = 0; row < n * n; ++row) {
      std::copy(&votes[row * n], &votes[row * n] + n, padded.begin() + radius);
      float* out = &scratch_[row * n];
      std::fill(out, out + n, 0.0f);
      for (int t = 0; t <= 2 * radius; ++t) {
        const float k = kernel[std::size_t(t)];
        const float* in = padded.data() + t;
        for (std::size_t x = 0; x < n; ++x) out[x] += k * in[x];
      }
    }
    // y and z: whole rows at a time
    auto pass = [&](const std::vector<float>& in, std::vector<float>& out, std::size_t stride) {
      std::fill(out.begin(), out.end(), 0.0f);
      for (std::size_t outer = 0; outer < votes.size(); outer += n * stride) {
        for (std::size_t j = 0; j < n; ++j) {
          float* dst = &out[outer + j * stride];
          const int lo = std::max(-radius, -int(j)), hi = std::min(radius, int(n) - 1 - int(j));
          for (int t = lo; t <= hi; ++t) {
            const float k = kernel[std::size_t(t + radius)];
            const float* src = &in[outer + std::size_t(int(j) + t) * stride];
            for (std::size_t x = 0; x < stride; ++x) dst[x] += k * src[x];
          }
        }
      }
    };
    pass(scratch_, votes, n);      // y: stride n within each z slice
    pass(votes, scratch_, n * n);  // z: stride n² over the volume
    votes.swap(scratch_);
  }

  /// Whether u lies in the central Voronoi cell of the octahedral group (the
  /// truncated cube), widened by `slack` in u.
  static bool in_central_cell(const Eigen::Vector3d& u, double slack = 0) {
    return u.cwiseAbs().maxCoeff() <= extent() + slack && u.cwiseAbs().sum() <= 1 + slack;
  }

  /// The raw votes of a cell (before any smoothing).
  float raw_vote(const Eigen::Vector3i& c) const { return store_[index(c.x(), c.y(), c.z())].votes; }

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

  /// Up to `count` peaks, highest first: cells inside the central cell that
  /// are not lower than any of their 26 neighbours, at least `separation`
  /// cells apart (Chebyshev), with values ≥ min_value and ≥ a quarter of the
  /// highest value; u refined by a parabola through the neighbours along
  /// each axis.
  std::vector<Peak> peaks(int count, int separation, float min_value = 0) const {
    std::vector<Peak> candidates;
    const double slack = 0.5 * h_;
    // Only cells within a factor 4 of the highest can be among the peaks that
    // matter; skipping the rest makes the 26-neighbour test rare.
    const std::vector<float>& values = grid();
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
          const Eigen::Vector3d centre = centre_of(c);
          if (!in_central_cell(centre, slack)) continue;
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
  /// ⌊x⌋ for |x| < 2³¹ without a libm call (the x86-64 baseline has no
  /// rounding instruction, and std::floor is a call there).
  static int floor_to_int(double x) {
    const int i = int(x);
    return i - (x < double(i) ? 1 : 0);
  }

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
    // the plateau: cells of value v connected to c (26-neighbourhood); most
    // maxima are strict, and skip the search and its allocations
    bool tied = false;
    for (int dz = -1; dz <= 1 && !tied; ++dz) {
      for (int dy = -1; dy <= 1 && !tied; ++dy) {
        for (int dx = -1; dx <= 1 && !tied; ++dx) {
          const Eigen::Vector3i q = c + Eigen::Vector3i(dx, dy, dz);
          tied = q != c && inside(q) && value(index(q.x(), q.y(), q.z())) == v;
        }
      }
    }
    std::vector<Eigen::Vector3i> plateau{c};
    if (!tied) return parabola(c, v, value);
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

  /// Votes in every cell that p + τ d, τ ∈ [t0, t1], passes through, clipped
  /// to the grid (a conservative rasterisation: a surface crossing a cell
  /// always votes there). The line is cut into slabs of the dominant axis M
  /// (the one along which d changes fastest); within a slab it crosses at
  /// most one boundary of each other axis, so each slab holds 1 to 3 cells,
  /// found from the minor coordinates at the slab's two ends in the order of
  /// the crossings. Each slab is computed from its index alone — no chain of
  /// dependent comparisons from cell to cell, as in the classic voxel walk
  /// (Amanatides & Woo 1987), which visits the same cells.
  int traverse(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double t0, double t1, float weight) {
    if (!p.allFinite() || !d.allFinite()) return 0;
    if (d.squaredNorm() == 0) {  // a point: its cell, if inside
      const Eigen::Vector3i c = cell_of(p);
      if (!inside(c) || !(t0 <= t1)) return 0;
      Cell& cell = store_[index(c.x(), c.y(), c.z())];
      stale_ = true;
      if (cell.stamp == voter_) return 0;
      cell.stamp = voter_;
      cell.votes += weight;
      return 1;
    }
    // Clip to the box shrunk by a millionth of a cell, so that every cell
    // coordinate below lies in [0, side): truncation is then ⌊·⌋, and no
    // index needs clamping.
    const double inset = 1e-6 * h_, box_lo = lo_ + inset, box_hi = lo_ + side_ * h_ - inset;
    for (int a = 0; a < 3; ++a) {  // slab method
      if (d(a) == 0) {
        if (p(a) < box_lo || p(a) > box_hi) return 0;
        continue;
      }
      double ta = (box_lo - p(a)) / d(a), tb = (box_hi - p(a)) / d(a);
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (!(t0 < t1)) return 0;
    Eigen::Index major;
    d.cwiseAbs().maxCoeff(&major);
    const int m = int(major), i = (m + 1) % 3, j = (m + 2) % 3;
    const double inv_h = 1 / h_;
    // continuous cell coordinates of the clipped ends, major ascending
    const Eigen::Vector3d a0 = (p + t0 * d - Eigen::Vector3d::Constant(lo_)) * inv_h;
    const Eigen::Vector3d a1 = (p + t1 * d - Eigen::Vector3d::Constant(lo_)) * inv_h;
    const bool ascending = a0(m) <= a1(m);
    const double sm = ascending ? a0(m) : a1(m), em = ascending ? a1(m) : a0(m);
    const double si = ascending ? a0(i) : a1(i), ei = ascending ? a1(i) : a0(i);
    const double sj = ascending ? a0(j) : a1(j), ej = ascending ? a1(j) : a0(j);
    const double span = em - sm;
    const double slope_i = span > 0 ? (ei - si) / span : 0, slope_j = span > 0 ? (ej - sj) / span : 0;
    const int first = int(sm), last = int(em);
    const long side = side_;
    const long stride_m = m == 0 ? 1 : (m == 1 ? side : side * side);
    const long stride_i = i == 0 ? 1 : (i == 1 ? side : side * side);
    const long stride_j = j == 0 ? 1 : (j == 1 ? side : side * side);
    int visited = 0;
    Cell* cells = store_.data();
    const std::uint32_t voter = voter_;
    stale_ = true;
    auto vote = [&](long k, long ci, long cj) {
      Cell& c = cells[k * stride_m + ci * stride_i + cj * stride_j];
      if (c.stamp != voter) {
        c.stamp = voter;
        c.votes += weight;
        ++visited;
      }
    };
    // One slab: from minor coordinates (ai, aj) to (bi, bj), cells in the
    // order of the boundary crossings.
    auto slab = [&](long k, double ai, double aj, double bi, double bj, long ci0, long cj0, long ci1, long cj1) {
      vote(k, ci0, cj0);
      if (ci0 != ci1 && cj0 != cj1) {
        const double ti = (double(std::max(ci0, ci1)) - ai) / (bi - ai);
        const double tj = (double(std::max(cj0, cj1)) - aj) / (bj - aj);
        if (ti <= tj) vote(k, ci1, cj0);
        if (tj <= ti) vote(k, ci0, cj1);
        vote(k, ci1, cj1);
      } else if (ci0 != ci1) {
        vote(k, ci1, cj0);
      } else if (cj0 != cj1) {
        vote(k, ci0, cj1);
      }
    };
    // the minor coordinates at the start of each slab, carried from the end
    // of the previous one; slab k ends at major coordinate k + 1
    double ai = si, aj = sj;
    long ci0 = long(ai), cj0 = long(aj);
    for (long k = first; k < last; ++k) {
      const double bi = si + (double(k + 1) - sm) * slope_i, bj = sj + (double(k + 1) - sm) * slope_j;
      const long ci1 = long(bi), cj1 = long(bj);
      slab(k, ai, aj, bi, bj, ci0, cj0, ci1, cj1);
      ai = bi;
      aj = bj;
      ci0 = ci1;
      cj0 = cj1;
    }
    slab(last, ai, aj, ei, ej, ci0, cj0, long(ei), long(ej));  // the last slab ends at the exit
    return visited;
  }

  int cells_, margin_, side_;
  double h_, lo_;

  /// The votes of a cell and the last voter that added to it, side by side:
  /// a vote touches one cache line, not two (lines along z stride by side²).
  struct Cell {
    float votes;
    std::uint32_t stamp;
  };
  /// The float grid of the votes (for smoothing and peak search), gathered
  /// from the cells when they have changed since.
  const std::vector<float>& grid() const {
    if (stale_) {
      for (std::size_t i = 0; i < store_.size(); ++i) grid_[i] = store_[i].votes;
      stale_ = false;
    }
    return grid_;
  }
  std::vector<Cell> store_;
  mutable std::vector<float> grid_;
  mutable bool stale_ = false;
  std::vector<float> scratch_;  // smoothing's buffer, kept between calls
  std::uint32_t voter_ = 1;  // stamps start at 0: the first voter needs no begin_voter()
};

}  // namespace legoland
}  // namespace rotkit
