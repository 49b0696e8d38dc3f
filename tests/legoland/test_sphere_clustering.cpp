// estimate_by_sphere_clustering (4.3): the constraint surfaces, the full-circle
// erratum, noise-free recovery before and after refinement, the paper's
// protocol over 1000 scenes, two directions, agreement with grouping, errors.

#include <rotkit/constants.hpp>
#include <rotkit/legoland/grouping.hpp>
#include <rotkit/legoland.hpp>
#include <rotkit/legoland/sphere_clustering.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include "support/catch.hpp"
#include "support/matchers.hpp"
#include "support/sanitizers.hpp"
#include "synthetic/scene.hpp"

using namespace rotkit::legoland;
using namespace rotkit_test;
using namespace rotkit_synthetic;

namespace {

using rotkit::kDegree;

/// The noise model of the synthetic scenes, exactly pinhole and Manhattan:
/// no direction deviates (the defaults allow for real buildings), and the
/// model floor only covers the linearisation of the noise model (0.05°; 0
/// loses 0.1 % of the protocol's scenes).
SphereOptions sphere_options_for(double sigma) {
  SphereOptions o;
  o.refinement.endpoint_sigma = sigma;
  o.refinement.model_sigma_deg = 0.05;
  o.refinement.direction_sigma_deg = 0;
  return o;
}

/// Votes at the true rotation's cell from each segment's surfaces, full or
/// half circle.
int votes_at_truth(const Scene& scene, bool full_circle) {
  const double step = detail::surface_sampling_step(GnomonicAccumulator(64, 2));
  const auto obs = detail::prepare(scene.segments, scene.io, 1.0, "test");
  const Eigen::Vector3d u = rotkit::FiniteGroup<double>::octahedral().reduce(scene.rotation).rotation.as_cayley();
  int votes = 0;
  for (const auto& o : obs) {
    GnomonicAccumulator one(64, 2);
    for (int k = 0; k < 3; ++k) detail::draw_segment_surface(one, o.n, k, step, full_circle);
    // the surface passes through the true cell or a neighbour
    const Eigen::Vector3i c = one.cell_of(u);
    float near = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) near = std::max(near, one.raw_vote(c + Eigen::Vector3i(dx, dy, dz)));
    votes += near > 0 ? 1 : 0;
  }
  return votes;
}

}  // namespace

TEST_CASE("every surface line is a set of rotations mapping an axis into the segment's plane", "[legoland][sphere]") {
  // Points on the drawn lines (u = Cayley vectors) satisfy n · R(u) e_k = 0.
  std::mt19937_64 rng(51);
  std::normal_distribution<double> g;
  for (int t = 0; t < 20; ++t) {
    const Eigen::Vector3d n = rotkit_synthetic::draw<3>(g, rng).normalized();
    for (int k = 0; k < 3; ++k) {
      // sample the same pencil as draw_segment_surface and test points on it
      GnomonicAccumulator acc(32, 0);
      detail::draw_segment_surface(acc, n, k, 0.05, true);
      int tested = 0;
      const int side = acc.side();
      for (int z = 0; z < side && tested < 50; ++z)
        for (int y = 0; y < side && tested < 50; ++y)
          for (int x = 0; x < side && tested < 50; ++x) {
            const Eigen::Vector3i c(x, y, z);
            if (acc.raw_vote(c) == 0) continue;
            // the cell's centre is within a cell of the surface: the residual
            // is at most the angle of a cell diagonal
            const Eigen::Matrix3d r = rotkit::Rotationd::from_cayley(acc.centre_of(c)).as_matrix();
            CHECK(std::abs(n.dot(r.col(k))) < 2 * std::sqrt(3.0) * acc.cell_size());
            ++tested;
          }
      // e_k within 30° of the plane ⊥ n: the surface crosses the central cell
      if (std::abs(n(k)) < 0.5) CHECK(tested > 0);
    }
  }
}

TEST_CASE("the full circle of candidates is needed: the half circle loses about half the votes (new erratum)",
          "[legoland][sphere][erratum]") {
  std::mt19937_64 rng(52);
  SceneOptions so;
  so.endpoint_sigma = 0;
  so.background_segments = 0;
  int full = 0, half = 0, segments = 0;
  for (int s = 0; s < 20; ++s) {
    const Scene scene = make_scene(rng, so);
    full += votes_at_truth(scene, true);
    half += votes_at_truth(scene, false);
    segments += int(scene.segments.size());
  }
  INFO("segments " << segments << ", voting at the truth: full circle " << full << ", half circle " << half);
  CHECK(full == segments);
  CHECK(half < 0.75 * segments);
  CHECK(half > 0.25 * segments);
}

TEST_CASE("noise-free: the peak is within a cell of the truth, the refined estimate within 1e-6", "[legoland][sphere]") {
  std::mt19937_64 rng(53);
  SceneOptions so;
  so.endpoint_sigma = 0;
  so.background_segments = 0;
  SphereOptions o = sphere_options_for(0.05);
  o.refinement.model_sigma_deg = 0;
  for (int s = 0; s < 30; ++s) {
    const Scene scene = make_scene(rng, so);
    // the best peak, as the estimator finds and places it
    GnomonicAccumulator acc(o.grid, o.margin);
    const auto peaks = detail::vote_and_find_peaks(acc, detail::prepare(scene.segments, scene.io, 1.0, "test"), o);
    REQUIRE(!peaks.empty());
    // a cell is ~1.5° at 64³: the rotation of a cell's half diagonal
    const double bound = 2 * std::atan(std::sqrt(3.0) * acc.cell_size());
    CHECK(rotkit::FiniteGroup<double>::octahedral().distance(rotkit::Rotationd::from_cayley(peaks[0].u), scene.rotation) <
          bound);
    const ManhattanEstimate e = estimate_by_sphere_clustering(scene.segments, scene.io, o);
    REQUIRE(e.ok());
    CHECK(error_deg(e, scene) * kDegree < 1e-6);
  }
}

TEST_CASE("sphere clustering on the paper's protocol: 5 lines per direction, 30 background, 0.7 px, 1000 scenes", "[legoland][sphere][protocol]") {
  // Issue #5: at least 99 % within 2° modulo the octahedral group (the paper:
  // > 98 %) and a median ≤ 0.5° after refinement. Measured over 4000 scenes
  // (seeds 40000-43999), Bresenham filling: 99.42 %, median 0.264° (these
  // 1000: 99.2 %); blocks of 500 vary from 99.0 to 100 %, so this runs 1000.
  // Under a sanitizer (8x slower) 100 scenes exercise the same code; the
  // statistics are the release build's.
  const std::uint64_t seed = 40000;
  CAPTURE(seed);
  SceneOptions so;
  const int scenes = rotkit_test::kUnderSanitizer ? 100 : 1000;
  std::vector<double> errors;
  for (int s = 0; s < scenes; ++s) {
    std::mt19937_64 rng(seed + std::uint64_t(s));
    const Scene scene = make_scene(rng, so);
    errors.push_back(error_deg(estimate_by_sphere_clustering(scene.segments, scene.io, sphere_options_for(so.endpoint_sigma)), scene));
  }
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  const double within = double(std::count_if(errors.begin(), errors.end(), [](double e) { return e < 2; })) / scenes;
  INFO("within 2 deg " << 100 * within << " %, median " << sorted[std::size_t(scenes / 2)] << " deg");
  // Under a sanitizer the 100 scenes must still be nearly all right: at most
  // 5 misses (measured: 2 in seeds 40000-40099, 40031 and 40070; a miss is
  // 180° when there is no estimate, so the finiteness check this replaces
  // could not fail).
  const long misses = std::count_if(errors.begin(), errors.end(), [](double e) { return !(e < 2); });
  CAPTURE(misses);
  if (rotkit_test::kUnderSanitizer) CHECK(misses <= 5);
  if (!rotkit_test::kUnderSanitizer) {
    CHECK(within >= 0.99);
    CHECK(sorted[std::size_t(scenes / 2)] <= 0.5);
  }
}

TEST_CASE("two directions only, and agreement with grouping", "[legoland][sphere]") {
  std::mt19937_64 rng(54);
  SceneOptions so;
  so.two_directions = true;
  so.segments_per_direction = 10;
  so.background_segments = 20;
  GroupingOptions g;
  g.refinement.endpoint_sigma = so.endpoint_sigma;
  int good = 0, agree = 0;
  for (int s = 0; s < 60; ++s) {
    const Scene scene = make_scene(rng, so);
    const ManhattanEstimate e = estimate_by_sphere_clustering(scene.segments, scene.io, sphere_options_for(so.endpoint_sigma));
    const ManhattanEstimate eg = estimate_by_grouping(scene.segments, scene.io, g);
    good += error_deg(e, scene) < 2 ? 1 : 0;
    if (e.ok() && eg.ok()) {
      agree += rotkit::FiniteGroup<double>::octahedral().distance(e.rotation, eg.rotation) < 0.5 * kDegree ? 1 : 0;
    }
  }
  INFO(good << " of 60 within 2 deg, " << agree << " agree with grouping within 0.5 deg");
  CHECK(good >= 54);
  CHECK(agree >= 50);
}

TEST_CASE("sphere clustering reports why there is no answer, and rejects malformed input", "[legoland][sphere][errors]") {
  const InteriorOrientation io{Eigen::Vector2d(320, 240), 600};
  CHECK(estimate_by_sphere_clustering({}, io).status == Status::too_few_segments);
  std::vector<Segment> parallel;
  for (int i = 0; i < 20; ++i) parallel.push_back({Eigen::Vector2d(10 + 25 * i, 100), Eigen::Vector2d(10 + 25 * i, 300)});
  const ManhattanEstimate one = estimate_by_sphere_clustering(parallel, io);
  CHECK_FALSE(one.ok());
  CHECK(one.labels.size() == parallel.size());
  std::vector<Segment> bad = parallel;
  bad[3].end.x() = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(estimate_by_sphere_clustering(bad, io), Catch::Contains("segment 3"));
  SphereOptions o;
  o.sampling_step = 0;
  CHECK_THROWS_WITH(estimate_by_sphere_clustering(parallel, io, o), Catch::Contains("sampling_step"));
  o = SphereOptions();
  o.grid = 3;
  CHECK_THROWS_AS(estimate_by_sphere_clustering(parallel, io, o), rotkit::invalid_input);
}
