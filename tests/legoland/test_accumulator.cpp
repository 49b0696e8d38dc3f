// GnomonicAccumulator: cell geometry; both rasterizers against brute-force
// references (the cell sets, one cell per dominant-axis step for Bresenham,
// reversal, clipping at faces, edges and corners, axis and diagonal lines);
// one vote per voter and cell; smoothing against a direct convolution; peak
// search with sub-cell refinement inside the central cell.

#include <rotkit/legoland/accumulator.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include "support/catch.hpp"
#include "synthetic/draws.hpp"
#include "support/matchers.hpp"

using rotkit::legoland::GnomonicAccumulator;
using rotkit::legoland::Rasterizer;
using rotkit_test::IsMatrixNear;

namespace {

using CellSet = std::set<std::tuple<int, int, int>>;
using LD = long double;

/// The continuous cell coordinates of u (cell c spans [c, c + 1)).
Eigen::Matrix<LD, 3, 1> cell_coordinates(const GnomonicAccumulator& acc, const Eigen::Vector3d& u) {
  const LD h = acc.cell_size(), lo = -LD(GnomonicAccumulator::extent()) - acc.margin() * h;
  Eigen::Matrix<LD, 3, 1> x;
  for (int a = 0; a < 3; ++a) x(a) = (LD(u(a)) - lo) / h;
  return x;
}

/// The cells a segment passes through, independently of the accumulator's
/// walk: all crossings of cell boundaries along it, in long double, sorted;
/// the cells between consecutive crossings. `ambiguous` is set when two
/// crossings of different axes nearly coincide (the segment passes an edge
/// or a corner of a cell, where "passes through" is a tie).
CellSet conservative_reference(const GnomonicAccumulator& acc, const Eigen::Vector3d& u0, const Eigen::Vector3d& u1,
                               bool& ambiguous) {
  const Eigen::Matrix<LD, 3, 1> x0 = cell_coordinates(acc, u0), x1 = cell_coordinates(acc, u1);
  const int side = acc.side();
  std::vector<std::pair<LD, int>> crossings = {{0.0L, -1}, {1.0L, -1}};
  for (int a = 0; a < 3; ++a) {
    if (x0(a) == x1(a)) continue;
    for (int b = 0; b <= side; ++b) {
      const LD t = (b - x0(a)) / (x1(a) - x0(a));
      if (t > 0 && t < 1) crossings.push_back({t, a});
    }
  }
  std::sort(crossings.begin(), crossings.end());
  const LD length = (x1 - x0).norm();
  for (std::size_t k = 1; k < crossings.size(); ++k) {
    if (crossings[k].second >= 0 && crossings[k - 1].second >= 0 && crossings[k].second != crossings[k - 1].second &&
        (crossings[k].first - crossings[k - 1].first) * length < 1e-6L) {
      ambiguous = true;
    }
  }
  CellSet cells;
  for (std::size_t k = 1; k < crossings.size(); ++k) {
    const LD t = 0.5L * (crossings[k - 1].first + crossings[k].first);
    Eigen::Vector3i c;
    for (int a = 0; a < 3; ++a) c(a) = int(std::floor(x0(a) + t * (x1(a) - x0(a))));
    if (acc.inside(c)) cells.insert({c.x(), c.y(), c.z()});
  }
  return cells;
}

/// The cells of a 3D Bresenham line, by brute force over every cell of the
/// grid: with M the axis along which the segment changes fastest and [s, e]
/// the range of its major coordinate inside the grid, a cell c belongs when
/// the segment's point at major coordinate clamp(c_M + ½, s, e) lies in c.
/// A point on a face of the grid belongs to the cell inside. `ambiguous` is
/// set when such a point lies within 1e-6 cell of an inner cell boundary
/// (or s or e does), where rounding decides.
CellSet bresenham_reference(const GnomonicAccumulator& acc, const Eigen::Vector3d& u0, const Eigen::Vector3d& u1,
                            bool& ambiguous) {
  const Eigen::Matrix<LD, 3, 1> x0 = cell_coordinates(acc, u0), x1 = cell_coordinates(acc, u1), d = x1 - x0;
  const int side = acc.side();
  int m = 0;
  for (int a = 1; a < 3; ++a) {
    if (std::abs(d(a)) > std::abs(d(m))) m = a;
  }
  // the part of t ∈ [0, 1] inside the box [0, side]³
  LD t0 = 0, t1 = 1;
  for (int a = 0; a < 3; ++a) {
    if (d(a) == 0) {
      if (x0(a) < 0 || x0(a) > side) return {};
      continue;
    }
    LD ta = -x0(a) / d(a), tb = (side - x0(a)) / d(a);
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (!(t0 < t1)) return {};
  const LD s = std::min(x0(m) + t0 * d(m), x0(m) + t1 * d(m)), e = std::max(x0(m) + t0 * d(m), x0(m) + t1 * d(m));
  auto near_boundary = [side](LD v) {
    return std::abs(v - std::round(v)) < 1e-6L && std::round(v) > 0 && std::round(v) < side;
  };
  if (near_boundary(s) || near_boundary(e)) ambiguous = true;
  CellSet cells;
  for (int z = 0; z < side; ++z) {
    for (int y = 0; y < side; ++y) {
      for (int x = 0; x < side; ++x) {
        const Eigen::Vector3i c(x, y, z);
        if (c(m) < int(std::floor(s)) || c(m) > int(std::floor(e))) continue;
        const LD major = std::clamp(LD(c(m)) + 0.5L, s, e);
        const LD t = (major - x0(m)) / d(m);
        bool holds = true;
        for (int a = 0; a < 3; ++a) {
          if (a == m) continue;
          const LD v = x0(a) + t * d(a);
          if (near_boundary(v)) ambiguous = true;
          holds = holds && std::clamp(int(std::floor(v)), 0, side - 1) == c(a);
        }
        if (holds) cells.insert({x, y, z});
      }
    }
  }
  return cells;
}

CellSet voted_cells(const GnomonicAccumulator& acc) {
  CellSet cells;
  const int n = acc.side();
  for (int z = 0; z < n; ++z) {
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        if (acc.raw_vote(Eigen::Vector3i(x, y, z)) > 0) cells.insert({x, y, z});
      }
    }
  }
  return cells;
}

/// The cells a segment votes in an empty accumulator of the given kind.
CellSet cells_of_segment(int cells, int margin, Rasterizer r, const Eigen::Vector3d& u0, const Eigen::Vector3d& u1,
                         int* voted = nullptr) {
  GnomonicAccumulator acc(cells, margin, r);
  const int n = acc.add_segment(u0, u1);
  if (voted) *voted = n;
  return voted_cells(acc);
}
CellSet cells_of_line(int cells, int margin, Rasterizer r, const Eigen::Vector3d& p, const Eigen::Vector3d& d,
                      int* voted = nullptr) {
  GnomonicAccumulator acc(cells, margin, r);
  const int n = acc.add_line(p, d);
  if (voted) *voted = n;
  return voted_cells(acc);
}

}  // namespace

TEST_CASE("cells and u map both ways", "[legoland][accumulator]") {
  const GnomonicAccumulator acc(64, 2);
  CHECK(acc.side() == 68);
  CHECK_THAT(acc.cell_size(), Catch::Matchers::WithinAbs(2 * (std::sqrt(2.0) - 1) / 64, 1e-15));
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> u(-0.44, 0.44);
  for (int n = 0; n < 10000; ++n) {
    const Eigen::Vector3d p = rotkit_synthetic::draw<3>(u, rng);
    const Eigen::Vector3i c = acc.cell_of(p);
    REQUIRE(acc.inside(c));
    CHECK((acc.centre_of(c) - p).cwiseAbs().maxCoeff() <= 0.5 * acc.cell_size() + 1e-15);
    CHECK(acc.cell_of(acc.centre_of(c)) == c);
  }
  // the cube's faces are cell boundaries: cell `margin` starts at −(√2−1)
  CHECK(acc.cell_of(Eigen::Vector3d::Constant(-GnomonicAccumulator::extent() + 1e-12)) == Eigen::Vector3i(2, 2, 2));
}

TEST_CASE("conservative: a segment votes in exactly the cells it passes through", "[legoland][accumulator]") {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-0.5, 0.5);  // some ends outside the grid: clipping
  int compared = 0;
  for (int n = 0; n < 300; ++n) {
    GnomonicAccumulator acc(16, 1, Rasterizer::conservative);
    const Eigen::Vector3d u0 = rotkit_synthetic::draw<3>(u, rng), u1 = rotkit_synthetic::draw<3>(u, rng);
    const int visited = acc.add_segment(u0, u1);
    bool ambiguous = false;
    const CellSet want = conservative_reference(acc, u0, u1, ambiguous);
    if (ambiguous) continue;
    ++compared;
    CHECK(voted_cells(acc) == want);
    CHECK(visited == int(want.size()));
  }
  CHECK(compared > 250);
}

TEST_CASE("bresenham: a segment votes in the cells of the brute-force reference", "[legoland][accumulator]") {
  std::mt19937_64 rng(44);
  std::uniform_real_distribution<double> u(-0.5, 0.5);  // some ends outside the grid: clipping
  int compared = 0, clipped = 0;
  for (int n = 0; n < 300; ++n) {
    GnomonicAccumulator acc(16, 1);
    REQUIRE(acc.rasterizer() == Rasterizer::bresenham);  // the default
    const Eigen::Vector3d u0 = rotkit_synthetic::draw<3>(u, rng), u1 = rotkit_synthetic::draw<3>(u, rng);
    const int visited = acc.add_segment(u0, u1);
    bool ambiguous = false;
    const CellSet want = bresenham_reference(acc, u0, u1, ambiguous);
    if (ambiguous) continue;
    ++compared;
    clipped += acc.inside(acc.cell_of(u0)) && acc.inside(acc.cell_of(u1)) ? 0 : 1;
    CHECK(voted_cells(acc) == want);
    CHECK(visited == int(want.size()));
  }
  CHECK(compared > 280);
  CHECK(clipped > 60);
}

TEST_CASE("bresenham: one cell per step of the dominant axis, 26-connected", "[legoland][accumulator]") {
  std::mt19937_64 rng(45);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  std::normal_distribution<double> g;
  int lines = 0;
  for (int n = 0; n < 300; ++n) {
    const Eigen::Vector3d p = rotkit_synthetic::draw<3>(u, rng), d = rotkit_synthetic::draw<3>(g, rng);
    int voted = 0;
    const CellSet cells = cells_of_line(32, 2, Rasterizer::bresenham, p, d, &voted);
    if (cells.empty()) continue;
    ++lines;
    Eigen::Index m;
    d.cwiseAbs().maxCoeff(&m);
    // sorted along the dominant axis: one cell per major coordinate, a
    // contiguous run of them, neighbours differing by at most 1 on each axis
    std::map<int, Eigen::Vector3i> by_major;
    for (const auto& [x, y, z] : cells) by_major[Eigen::Vector3i(x, y, z)(m)] = Eigen::Vector3i(x, y, z);
    CHECK(by_major.size() == cells.size());
    CHECK(voted == int(cells.size()));
    CHECK(by_major.rbegin()->first - by_major.begin()->first + 1 == int(by_major.size()));
    for (auto it = std::next(by_major.begin()); it != by_major.end(); ++it) {
      CHECK((it->second - std::prev(it)->second).cwiseAbs().maxCoeff() == 1);
    }
    // about 1.8× fewer cells than the conservative walk of the same line
    CHECK(cells.size() <= cells_of_line(32, 2, Rasterizer::conservative, p, d).size());
  }
  CHECK(lines > 250);
}

TEST_CASE("both rasterizers: a reversed line or segment votes the same cells", "[legoland][accumulator]") {
  std::mt19937_64 rng(46);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (Rasterizer r : {Rasterizer::bresenham, Rasterizer::conservative}) {
    int nonempty = 0;
    for (int n = 0; n < 200; ++n) {
      const Eigen::Vector3d u0 = rotkit_synthetic::draw<3>(u, rng), u1 = rotkit_synthetic::draw<3>(u, rng);
      const CellSet forward = cells_of_segment(16, 1, r, u0, u1);
      nonempty += forward.empty() ? 0 : 1;
      CHECK(forward == cells_of_segment(16, 1, r, u1, u0));
      CHECK(cells_of_line(16, 1, r, u0, u1 - u0) == cells_of_line(16, 1, r, u1, u0 - u1));
    }
    CHECK(nonempty > 100);
  }
}

TEST_CASE("both rasterizers: lines along an axis, a diagonal, a grid edge and through a corner cell",
          "[legoland][accumulator]") {
  const GnomonicAccumulator geometry(16, 1);
  const int side = geometry.side();  // 18
  const double h = geometry.cell_size();
  // u at continuous cell coordinates (a Vector3d, not an expression of temporaries)
  auto at = [&](double x, double y, double z) -> Eigen::Vector3d {
    return Eigen::Vector3d::Constant(-GnomonicAccumulator::extent() - h) + h * Eigen::Vector3d(x, y, z);
  };
  for (Rasterizer r : {Rasterizer::bresenham, Rasterizer::conservative}) {
    CAPTURE(int(r));
    // along z through the centres of the row x = 3, y = 7: every cell of it
    CellSet row;
    for (int z = 0; z < side; ++z) row.insert({3, 7, z});
    CHECK(cells_of_line(16, 1, r, at(3.5, 7.5, 0.2), Eigen::Vector3d(0, 0, 1)) == row);
    CHECK(cells_of_line(16, 1, r, at(3.5, 7.5, 0.2), Eigen::Vector3d(0, 0, -2)) == row);
    // along a grid edge, just inside it; just outside it, nothing
    CellSet edge;
    for (int x = 0; x < side; ++x) edge.insert({x, 0, side - 1});
    CHECK(cells_of_line(16, 1, r, at(5, 0.01, side - 0.01), Eigen::Vector3d(1, 0, 0)) == edge);
    CHECK(cells_of_line(16, 1, r, at(5, -0.01, side - 0.01), Eigen::Vector3d(1, 0, 0)).empty());
    CHECK(cells_of_line(16, 1, r, at(5, 0.01, side + 0.01), Eigen::Vector3d(1, 0, 0)).empty());
    // across a corner of the grid: only the corner cell
    const CellSet corner{{side - 1, side - 1, 0}};
    CHECK(cells_of_line(16, 1, r, at(side - 0.5, side - 0.5, 0.5), Eigen::Vector3d(1, -1, 0.3)) == corner);
    CHECK(cells_of_line(16, 1, r, at(side + 0.2, side + 0.2, 0.5), Eigen::Vector3d(1, -1, 0)).empty());
  }
  // the main diagonal through the cell centres: Bresenham takes (k, k, k);
  // it passes the cells' corners, where the conservative walk has ties
  CellSet diagonal;
  for (int k = 0; k < side; ++k) diagonal.insert({k, k, k});
  int voted = 0;
  CHECK(cells_of_line(16, 1, Rasterizer::bresenham, at(0.5, 0.5, 0.5), Eigen::Vector3d(1, 1, 1), &voted) == diagonal);
  CHECK(voted == side);
  // a diagonal in the xy plane off the corners (y = x − 0.3): Bresenham one
  // cell per x, the conservative walk 1 + its 2 (side − 1) crossings
  const Eigen::Vector3d p = at(1.0, 0.7, 4.5), d(1, 1, 0);
  CellSet stairs;
  for (int x = 0; x < side; ++x) stairs.insert({x, x == 0 ? 0 : int(std::floor(x + 0.5 - 0.3)), 4});
  CHECK(cells_of_line(16, 1, Rasterizer::bresenham, p, d) == stairs);
  CHECK(cells_of_line(16, 1, Rasterizer::conservative, p, d, &voted).size() == std::size_t(2 * side - 1));
  CHECK(voted == 2 * side - 1);
}

TEST_CASE("lines are clipped to the grid, outside lines vote nowhere", "[legoland][accumulator]") {
  GnomonicAccumulator acc(32, 2);
  CHECK(acc.add_line(Eigen::Vector3d(2, 2, 2), Eigen::Vector3d(1, 0, 0)) == 0);
  CHECK(acc.add_segment(Eigen::Vector3d(0.6, 0, 0), Eigen::Vector3d(0.9, 0.1, 0)) == 0);
  CHECK(acc.add_line(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 0, 0)) == 1);  // a point: its cell
  CHECK(acc.add_segment(Eigen::Vector3d(0.1, 0.1, 0.1), Eigen::Vector3d(0.1, 0.1, 0.1)) == 1);
  // an axis-parallel line through the grid crosses all `side` cells
  acc.begin_voter();
  CHECK(acc.add_line(Eigen::Vector3d(0.01, 0.02, 0), Eigen::Vector3d(0, 0, 1)) == acc.side());
  CHECK(acc.add_line(Eigen::Vector3d(std::nan(""), 0, 0), Eigen::Vector3d(0, 0, 1)) == 0);
}

TEST_CASE("each voter adds at most once to a cell", "[legoland][accumulator]") {
  for (Rasterizer r : {Rasterizer::bresenham, Rasterizer::conservative}) {
  GnomonicAccumulator acc(32, 0, r);
  const Eigen::Vector3d p(0.013, -0.021, 0.007), d(0.3, 1, -0.2);
  acc.begin_voter();
  const int first = acc.add_line(p, d);
  CHECK(first > 0);
  CHECK(acc.add_line(p, d) == 0);                               // same voter, same cells
  CHECK(acc.add_line(p + 1e-6 * Eigen::Vector3d::UnitX(), d) <= 2);  // a nearly identical line
  acc.begin_voter();
  CHECK(acc.add_line(p, d) == first);
  const Eigen::Vector3i c = acc.cell_of(p);
  CHECK(acc.raw_vote(c) == 2.0f);
  }
}

TEST_CASE("smoothing keeps the mass and spreads a point like a Gaussian", "[legoland][accumulator]") {
  GnomonicAccumulator acc(32, 0);
  // a unit vote in one interior cell
  const Eigen::Vector3d centre = acc.centre_of(Eigen::Vector3i(15, 16, 17));
  acc.add_segment(centre, centre + Eigen::Vector3d(1e-9, 0, 0));
  REQUIRE(acc.raw_vote(Eigen::Vector3i(15, 16, 17)) == 1.0f);
  acc.smooth(1.0);
  CHECK(acc.raw_vote(Eigen::Vector3i(15, 16, 17)) == 1.0f);  // the raw votes are kept
  double mass = 0;
  for (float v : acc.smoothed_values()) mass += v;
  CHECK_THAT(mass, Catch::Matchers::WithinAbs(1.0, 1e-5));
  // σ = 1: radius 3, 1D weights e^(−t²/2) for t = −3…3, normalised
  const double w0 = 1.0 / (1 + 2 * std::exp(-0.5) + 2 * std::exp(-2.0) + 2 * std::exp(-4.5));
  const auto value = [&](int x, int y, int z) { return double(acc.smoothed_value(Eigen::Vector3i(x, y, z))); };
  CHECK_THAT(value(15, 16, 17), Catch::Matchers::WithinAbs(w0 * w0 * w0, 1e-6));
  CHECK_THAT(value(16, 16, 17), Catch::Matchers::WithinAbs(w0 * w0 * w0 * std::exp(-0.5), 1e-6));
  // the same along every axis, to float rounding (the passes add in different orders)
  CHECK_THAT(value(15, 17, 17), Catch::Matchers::WithinAbs(value(16, 16, 17), 1e-6 * value(16, 16, 17)));
  CHECK_THAT(value(15, 16, 18), Catch::Matchers::WithinAbs(value(16, 16, 17), 1e-6 * value(16, 16, 17)));
  CHECK(value(15, 16, 21) == 0.0);  // beyond the kernel's radius
}

TEST_CASE("smoothing equals the direct 3D convolution with zeros outside the grid", "[legoland][accumulator]") {
  // Random votes everywhere, the faces included, on a grid smaller and
  // larger than the ring of slices; against the triple sum in double.
  std::mt19937_64 rng(47);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  for (const auto& [cells, sigma] : std::vector<std::pair<int, double>>{{4, 0.7}, {8, 0.7}, {8, 1.4}, {12, 0.35}}) {
    CAPTURE(cells, sigma);
    GnomonicAccumulator acc(cells, 1);
    for (int v = 0; v < 40; ++v) {
      acc.begin_voter();
      acc.add_segment(rotkit_synthetic::draw<3>(u, rng), rotkit_synthetic::draw<3>(u, rng), float(1 + v % 3));
    }
    acc.smooth(sigma);
    const int n = acc.side(), radius = std::max(1, int(std::lround(3 * sigma)));
    std::vector<double> w(std::size_t(2 * radius + 1));
    double sum = 0;
    for (int t = -radius; t <= radius; ++t) sum += w[std::size_t(t + radius)] = std::exp(-0.5 * t * t / (sigma * sigma));
    for (double& k : w) k /= sum;
    double worst = 0, top = 0;
    for (int z = 0; z < n; ++z) {
      for (int y = 0; y < n; ++y) {
        for (int x = 0; x < n; ++x) {
          double want = 0;
          for (int dz = -radius; dz <= radius; ++dz) {
            for (int dy = -radius; dy <= radius; ++dy) {
              for (int dx = -radius; dx <= radius; ++dx) {
                const Eigen::Vector3i c(x + dx, y + dy, z + dz);
                if (!acc.inside(c)) continue;
                want += w[std::size_t(dx + radius)] * w[std::size_t(dy + radius)] * w[std::size_t(dz + radius)] *
                        acc.raw_vote(c);
              }
            }
          }
          worst = std::max(worst, std::abs(want - acc.smoothed_value(Eigen::Vector3i(x, y, z))));
          top = std::max(top, want);
        }
      }
    }
    CHECK(top > 0.5);
    CHECK(worst < 1e-6 * top);
  }
}

TEST_CASE("the smoothed values belong to the votes they were smoothed from", "[legoland][accumulator][errors]") {
  GnomonicAccumulator acc(16, 1);
  CHECK_FALSE(acc.smoothed());
  CHECK_THROWS_WITH(acc.peaks(1, 3), Catch::Contains("call smooth() after the last vote"));
  acc.add_line(Eigen::Vector3d(0.01, 0.02, 0.03), Eigen::Vector3d(0, 0, 1));
  acc.smooth(0);  // σ = 0: the raw votes themselves
  REQUIRE(acc.smoothed());
  const Eigen::Vector3i c = acc.cell_of(Eigen::Vector3d(0.01, 0.02, 0.03));
  CHECK(acc.smoothed_value(c) == 1.0f);
  acc.begin_voter();
  acc.add_line(Eigen::Vector3d(0.01, 0.02, 0.03), Eigen::Vector3d(1, 0, 0));
  CHECK_FALSE(acc.smoothed());  // a later vote makes them stale: an error, not old values
  CHECK_THROWS_AS(acc.smoothed_value(c), rotkit::invalid_input);
  acc.smooth(0);
  CHECK(acc.smoothed_value(c) == 2.0f);
  acc.clear();
  CHECK_FALSE(acc.smoothed());
  CHECK(acc.raw_vote(c) == 0.0f);
}

TEST_CASE("peaks: highest first, separated, inside the central cell, refined within a cell", "[legoland][accumulator]") {
  GnomonicAccumulator acc(48, 2);
  // clusters of line intersections spread around a point (σ 0.7 cells), of
  // different strength; the third lies outside the central cell (a corner of
  // the cube, |u|₁ > 1) and must not be reported
  const Eigen::Vector3d a(0.1012, -0.0531, 0.2007), b(-0.2503, 0.1498, -0.0302), outside(0.39, 0.38, 0.37);
  std::mt19937_64 rng(43);
  std::normal_distribution<double> g(0, 0.7 * acc.cell_size());
  auto cluster = [&](const Eigen::Vector3d& at, int voters) {
    for (int v = 0; v < voters; ++v) {
      acc.begin_voter();
      const Eigen::Vector3d p = at + rotkit_synthetic::draw<3>(g, rng);
      for (int axis = 0; axis < 3; ++axis) acc.add_line(p, Eigen::Vector3d::Unit(axis));
    }
  };
  cluster(a, 200);
  cluster(b, 120);
  cluster(outside, 400);
  acc.smooth(1.0);
  const auto peaks = acc.peaks(5, 3, 1.0f);
  REQUIRE(peaks.size() >= 2);
  CHECK(peaks[0].value > peaks[1].value);
  CHECK((peaks[0].u - a).cwiseAbs().maxCoeff() < 0.3 * acc.cell_size());
  CHECK((peaks[1].u - b).cwiseAbs().maxCoeff() < 0.3 * acc.cell_size());
  for (const auto& p : peaks) CHECK(GnomonicAccumulator::in_central_cell(p.u, acc.cell_size()));
  // maximum_near finds the raw maximum around a cell, near the cluster
  const auto near = acc.maximum_near(peaks[0].cell + Eigen::Vector3i(1, 1, 0), 2);
  CHECK((near.u - a).cwiseAbs().maxCoeff() < 2 * acc.cell_size());
  CHECK(near.value == acc.raw_vote(near.cell));
}

TEST_CASE("a single voxel peak is placed within its cell", "[legoland][accumulator]") {
  GnomonicAccumulator acc(48, 2);
  const Eigen::Vector3d a(0.1012, -0.0531, 0.2007);
  for (int v = 0; v < 10; ++v) {
    acc.begin_voter();
    for (int axis = 0; axis < 3; ++axis) acc.add_line(a, Eigen::Vector3d::Unit(axis));
  }
  acc.smooth(0.8);
  const auto peaks = acc.peaks(1, 3, 1.0f);
  REQUIRE(peaks.size() == 1);
  CHECK(peaks[0].cell == acc.cell_of(a));
  CHECK((peaks[0].u - a).cwiseAbs().maxCoeff() <= 0.5 * acc.cell_size());
}

TEST_CASE("a plateau of equal votes is placed at its centre, not its first cell", "[legoland][accumulator]") {
  // Noise-free surfaces give every cell near their meeting point all the
  // votes; the peak is the middle of that plateau.
  GnomonicAccumulator acc(48, 2);
  const Eigen::Vector3d a(0.1012, -0.0531, 0.2007);
  const Eigen::Vector3d start = acc.centre_of(acc.cell_of(a) - Eigen::Vector3i(2, 0, 0));
  const Eigen::Vector3d end = acc.centre_of(acc.cell_of(a) + Eigen::Vector3i(2, 0, 0));
  for (int v = 0; v < 7; ++v) {
    acc.begin_voter();
    CHECK(acc.add_segment(start, end) == 5);  // five cells along x, every voter in each
  }
  acc.smooth(0);  // the raw votes
  const auto peaks = acc.peaks(1, 3, 1.0f);
  REQUIRE(peaks.size() == 1);
  const Eigen::Vector3d middle = acc.centre_of(acc.cell_of(a));
  CHECK((peaks[0].u - middle).cwiseAbs().maxCoeff() < 1e-12);
  const auto near = acc.maximum_near(acc.cell_of(start), 1);
  CHECK((near.u - middle).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(near.value == 7.0f);
}

TEST_CASE("the accumulator rejects bad sizes", "[legoland][accumulator][errors]") {
  CHECK_THROWS_AS(GnomonicAccumulator(2, 1), rotkit::invalid_input);
  CHECK_THROWS_AS(GnomonicAccumulator(64, -1), rotkit::invalid_input);
  CHECK_THROWS_AS(GnomonicAccumulator(5000, 1), rotkit::invalid_input);
  CHECK_THROWS_AS(GnomonicAccumulator(64, 2, Rasterizer(7)), rotkit::invalid_input);
}
