// GnomonicAccumulator: cell geometry, conservative line rasterisation against
// a brute-force reference, clipping, one vote per voter and cell, smoothing,
// peak search with sub-cell refinement inside the central cell.

#include <rotkit/legoland/accumulator.hpp>

#include <algorithm>
#include <cmath>
#include <vector>
#include <random>
#include <set>
#include <tuple>

#include "support/catch.hpp"
#include "support/draws.hpp"
#include "support/matchers.hpp"

using rotkit::legoland::GnomonicAccumulator;
using rotkit_test::IsMatrixNear;

namespace {

using CellSet = std::set<std::tuple<int, int, int>>;

/// The cells a segment passes through, independently of the accumulator's
/// walk: all crossings of cell boundaries along it, in long double, sorted;
/// the cells between consecutive crossings. `ambiguous` is set when two
/// crossings of different axes nearly coincide (the segment passes an edge
/// or a corner of a cell, where "passes through" is a tie).
CellSet reference_cells(const GnomonicAccumulator& acc, const Eigen::Vector3d& u0, const Eigen::Vector3d& u1,
                        bool& ambiguous) {
  using LD = long double;
  const LD h = acc.cell_size(), lo = -LD(GnomonicAccumulator::extent()) - acc.margin() * h;
  const int side = acc.side();
  std::vector<std::pair<LD, int>> crossings = {{0.0L, -1}, {1.0L, -1}};
  for (int a = 0; a < 3; ++a) {
    const LD x0 = (LD(u0(a)) - lo) / h, x1 = (LD(u1(a)) - lo) / h;
    if (x0 == x1) continue;
    for (int b = 0; b <= side; ++b) {
      const LD t = (b - x0) / (x1 - x0);
      if (t > 0 && t < 1) crossings.push_back({t, a});
    }
  }
  std::sort(crossings.begin(), crossings.end());
  const LD length = LD((u1 - u0).norm()) / h;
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
    for (int a = 0; a < 3; ++a) c(a) = int(std::floor(((LD(u0(a)) + t * (LD(u1(a)) - LD(u0(a)))) - lo) / h));
    if (acc.inside(c)) cells.insert({c.x(), c.y(), c.z()});
  }
  return cells;
}

CellSet voted_cells(const GnomonicAccumulator& acc) {
  CellSet cells;
  const int n = acc.side();
  for (int z = 0; z < n; ++z) {
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        if (acc.value(Eigen::Vector3i(x, y, z)) > 0) cells.insert({x, y, z});
      }
    }
  }
  return cells;
}

}  // namespace

TEST_CASE("cells and u map both ways", "[legoland][accumulator]") {
  const GnomonicAccumulator acc(64, 2);
  CHECK(acc.side() == 68);
  CHECK_THAT(acc.cell_size(), Catch::Matchers::WithinAbs(2 * (std::sqrt(2.0) - 1) / 64, 1e-15));
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> u(-0.44, 0.44);
  for (int n = 0; n < 10000; ++n) {
    const Eigen::Vector3d p = rotkit_test::draw<3>(u, rng);
    const Eigen::Vector3i c = acc.cell_of(p);
    REQUIRE(acc.inside(c));
    CHECK((acc.centre_of(c) - p).cwiseAbs().maxCoeff() <= 0.5 * acc.cell_size() + 1e-15);
    CHECK(acc.cell_of(acc.centre_of(c)) == c);
  }
  // the cube's faces are cell boundaries: cell `margin` starts at −(√2−1)
  CHECK(acc.cell_of(Eigen::Vector3d::Constant(-GnomonicAccumulator::extent() + 1e-12)) == Eigen::Vector3i(2, 2, 2));
}

TEST_CASE("a segment votes in exactly the cells it passes through", "[legoland][accumulator]") {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-0.5, 0.5);  // some ends outside the grid: clipping
  int compared = 0;
  for (int n = 0; n < 300; ++n) {
    GnomonicAccumulator acc(16, 1);
    const Eigen::Vector3d u0 = rotkit_test::draw<3>(u, rng), u1 = rotkit_test::draw<3>(u, rng);
    const int visited = acc.add_segment(u0, u1);
    bool ambiguous = false;
    const CellSet want = reference_cells(acc, u0, u1, ambiguous);
    if (ambiguous) continue;
    ++compared;
    CHECK(voted_cells(acc) == want);
    CHECK(visited == int(want.size()));
  }
  CHECK(compared > 250);
}

TEST_CASE("lines are clipped to the grid; outside lines vote nowhere", "[legoland][accumulator]") {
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
  GnomonicAccumulator acc(32, 0);
  const Eigen::Vector3d p(0.013, -0.021, 0.007), d(0.3, 1, -0.2);
  acc.begin_voter();
  const int first = acc.add_line(p, d);
  CHECK(first > 0);
  CHECK(acc.add_line(p, d) == 0);                               // same voter, same cells
  CHECK(acc.add_line(p + 1e-6 * Eigen::Vector3d::UnitX(), d) <= 2);  // a nearly identical line
  acc.begin_voter();
  CHECK(acc.add_line(p, d) == first);
  const Eigen::Vector3i c = acc.cell_of(p);
  CHECK(acc.value(c) == 2.0f);
}

TEST_CASE("smoothing keeps the mass and spreads a point like a Gaussian", "[legoland][accumulator]") {
  GnomonicAccumulator acc(32, 0);
  // a unit vote in one interior cell
  const Eigen::Vector3d centre = acc.centre_of(Eigen::Vector3i(15, 16, 17));
  acc.add_segment(centre, centre + Eigen::Vector3d(1e-9, 0, 0));
  REQUIRE(acc.value(Eigen::Vector3i(15, 16, 17)) == 1.0f);
  acc.smooth(1.0);
  CHECK(acc.raw_vote(Eigen::Vector3i(15, 16, 17)) == 1.0f);  // the raw votes are kept
  double mass = 0;
  for (float v : acc.values()) mass += v;
  CHECK_THAT(mass, Catch::Matchers::WithinAbs(1.0, 1e-5));
  // σ = 1: radius 3, 1D weights e^(−t²/2) for t = −3…3, normalised
  const double w0 = 1.0 / (1 + 2 * std::exp(-0.5) + 2 * std::exp(-2.0) + 2 * std::exp(-4.5));
  CHECK_THAT(double(acc.value(Eigen::Vector3i(15, 16, 17))), Catch::Matchers::WithinAbs(w0 * w0 * w0, 1e-6));
  CHECK_THAT(double(acc.value(Eigen::Vector3i(16, 16, 17))), Catch::Matchers::WithinAbs(w0 * w0 * w0 * std::exp(-0.5), 1e-6));
  CHECK(acc.value(Eigen::Vector3i(15, 17, 17)) == acc.value(Eigen::Vector3i(16, 16, 17)));
  CHECK(acc.value(Eigen::Vector3i(15, 16, 18)) == acc.value(Eigen::Vector3i(16, 16, 17)));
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
      const Eigen::Vector3d p = at + rotkit_test::draw<3>(g, rng);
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
}
