// estimate_with_principal_distance: the principal distance from the free
// vanishing points of the groups, on synthetic scenes of known c.

#include <rotkit/constants.hpp>
#include <rotkit/legoland/grouping.hpp>
#include <rotkit/legoland/estimator.hpp>
#include <rotkit/legoland/self_calibration.hpp>
#include <rotkit/legoland/sphere_clustering.hpp>

#include <algorithm>
#include <random>

#include "support/catch.hpp"
#include "support/statistics.hpp"
#include "synthetic/scene.hpp"

using namespace rotkit::legoland;
using rotkit_test::median;
using namespace rotkit_synthetic;

namespace {

using rotkit::kDegree;

const ManhattanEstimator grouping{Method::grouping};

}  // namespace

TEST_CASE("self-calibration recovers c from a wrong start", "[legoland][self_calibration]") {
  std::mt19937_64 rng(4242);
  SceneOptions so;
  so.segments_per_direction = 15;
  so.background_segments = 20;
  so.principal_point_jitter = 0;  // the principal point is known: the image centre
  for (const double start : {0.75, 1.4}) {
    std::vector<double> c_errors, r_errors;
    int estimated = 0;
    const int scenes = 100;
    for (int n = 0; n < scenes; ++n) {
      const Scene s = make_scene(rng, so);
      InteriorOrientation io{s.io.principal_point, start * s.io.principal_distance};
      PrincipalDistanceEstimate info;
      const ManhattanEstimate e = estimate_with_principal_distance(s.segments, io, grouping, info);
      REQUIRE(std::isfinite(io.principal_distance));
      REQUIRE(io.principal_distance == info.value);
      if (!info.estimated) continue;
      ++estimated;
      CHECK(info.vanishing_points >= 2);
      CHECK(info.sigma > 0);
      c_errors.push_back(std::abs(io.principal_distance / s.io.principal_distance - 1));
      r_errors.push_back(e.ok() ? rotkit::FiniteGroup<double>::octahedral().distance(e.rotation, s.rotation) / kDegree
                                : 180.0);
    }
    INFO("start " << start << " × c: estimated " << estimated << ", median |Δc|/c " << median(c_errors)
                  << ", median rotation error " << median(r_errors) << "°");
    // a vanishing point at infinity (a direction ∥ the image plane) leaves c
    // free for its pairs; most scenes have at least two finite ones
    CHECK(estimated >= 80);
    CHECK(median(c_errors) < 0.02);
    CHECK(median(r_errors) < 0.6);
  }
}

TEST_CASE("self-calibration on noise-free data is exact", "[legoland][self_calibration]") {
  std::mt19937_64 rng(77);
  SceneOptions so;
  so.segments_per_direction = 10;
  so.background_segments = 0;
  so.endpoint_sigma = 0;
  so.principal_point_jitter = 0;
  // the default noise model, so the first estimate, at a wrong c, finds the
  // groups; noise-free lines then meet exactly at their vanishing points
  GroupingOptions go;
  SelfCalibrationOptions sc;
  sc.tolerance = 1e-12;
  sc.max_iterations = 40;
  const ManhattanEstimator method{Method::grouping, go};
  int checked = 0;
  for (int n = 0; n < 20; ++n) {
    const Scene s = make_scene(rng, so);
    InteriorOrientation io{s.io.principal_point, 0.9 * s.io.principal_distance};
    PrincipalDistanceEstimate info;
    const ManhattanEstimate e = estimate_with_principal_distance(s.segments, io, method, info, sc);
    if (!info.estimated || info.vanishing_points < 3) continue;
    ++checked;
    CHECK(std::abs(io.principal_distance / s.io.principal_distance - 1) < 1e-6);
    REQUIRE(e.ok());
    CHECK(rotkit::FiniteGroup<double>::octahedral().distance(e.rotation, s.rotation) < 1e-6);
  }
  CHECK(checked >= 10);
}

TEST_CASE("self-calibration says when c cannot be estimated", "[legoland][self_calibration]") {
  SECTION("no estimate at all: too few segments") {
    const std::vector<Segment> segments = {{{0, 0}, {100, 0}}, {{0, 10}, {100, 10}}};
    InteriorOrientation io{{320, 240}, 600};
    PrincipalDistanceEstimate info;
    const ManhattanEstimate e = estimate_with_principal_distance(segments, io, grouping, info);
    CHECK_FALSE(e.ok());
    CHECK_FALSE(info.estimated);
    CHECK(io.principal_distance == 600);
    CHECK(info.message.find("no estimate") != std::string::npos);
  }
  SECTION("one vanishing point at infinity: the others do not pair") {
    // a frontal view: directions 1 and 2 parallel to the image plane, so only
    // the third vanishing point is finite
    const InteriorOrientation truth{{319.5, 239.5}, 700};
    std::vector<Segment> segments;
    auto add = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
      auto project = [&](const Eigen::Vector3d& x) {
        return Eigen::Vector2d(truth.principal_point + truth.principal_distance * x.head<2>() / x.z());
      };
      segments.push_back({project(p), project(q)});
    };
    for (int i = 0; i < 6; ++i) {
      const double o = 0.3 * i - 0.8;
      add({-1, o, 5}, {1, o, 5});                // along x: vanishing point at infinity
      add({o, -1, 6}, {o, 1, 6});                // along y: at infinity
      add({o, 0.5 - 0.2 * i, 4}, {o, 0.5 - 0.2 * i, 9});  // along z: finite, at the principal point
    }
    InteriorOrientation io{truth.principal_point, 500};
    PrincipalDistanceEstimate info;
    const ManhattanEstimate e = estimate_with_principal_distance(segments, io, grouping, info);
    REQUIRE(e.ok());
    CHECK_FALSE(info.estimated);
    CHECK(io.principal_distance == 500);
    CHECK(std::isnan(info.sigma));
    CHECK(info.message.find("cannot be estimated") != std::string::npos);
  }
  SECTION("a bad interior orientation is invalid input") {
    InteriorOrientation io{{320, 240}, -1};
    PrincipalDistanceEstimate info;
    CHECK_THROWS_AS(estimate_with_principal_distance(std::vector<Segment>{}, io, grouping, info),
                    rotkit::invalid_input);
  }
}

TEST_CASE("self-calibration works with the sphere estimator too", "[legoland][self_calibration]") {
  std::mt19937_64 rng(99);
  SceneOptions so;
  so.segments_per_direction = 15;
  so.background_segments = 20;
  so.principal_point_jitter = 0;
  const ManhattanEstimator sphere{Method::sphere};
  std::vector<double> c_errors;
  for (int n = 0; n < 10; ++n) {
    const Scene s = make_scene(rng, so);
    InteriorOrientation io{s.io.principal_point, 1.2 * s.io.principal_distance};
    PrincipalDistanceEstimate info;
    estimate_with_principal_distance(s.segments, io, sphere, info);
    if (info.estimated) c_errors.push_back(std::abs(io.principal_distance / s.io.principal_distance - 1));
  }
  REQUIRE(c_errors.size() >= 7);
  CHECK(median(c_errors) < 0.03);
}

TEST_CASE("self-calibration options outside their range are invalid input", "[legoland][self_calibration][errors]") {
  // (before: start_ratios = {} returned too_few_segments with an empty message for good segments)
  std::mt19937_64 rng(78);
  const Scene scene = make_scene(rng, SceneOptions());
  const ManhattanEstimator method{};
  InteriorOrientation io = scene.io;
  PrincipalDistanceEstimate info;
  SelfCalibrationOptions none;
  none.start_ratios.clear();
  CHECK_THROWS_WITH(estimate_with_principal_distance(scene.segments, io, method, info, none),
                    Catch::Contains("start_ratios"));
  SelfCalibrationOptions first;
  first.start_ratios = std::vector<double>{0.7, 1.0};
  CHECK_THROWS_WITH(estimate_with_principal_distance(scene.segments, io, method, info, first),
                    Catch::Contains("start_ratios[0]"));
  SelfCalibrationOptions range;
  range.min_ratio = 2;
  CHECK_THROWS_AS(estimate_with_principal_distance(scene.segments, io, method, info, range), rotkit::invalid_input);
  CHECK(estimate_with_principal_distance(scene.segments, io, method, info).ok());
}

TEST_CASE("the self-calibration takes its noise model from the estimator", "[legoland][self_calibration]") {
  std::mt19937_64 rng(9);
  SceneOptions so;
  so.segments_per_direction = 15;
  so.principal_point_jitter = 0;
  const Scene s = make_scene(rng, so);
  ManhattanEstimator vague{Method::grouping};
  vague.grouping.refinement.endpoint_sigma = 2.0;        // four times the default σ
  vague.grouping.refinement.direction_sigma_deg = 2.0;  // and 3.3 times σ_direction
  PrincipalDistanceEstimate a, b;
  InteriorOrientation io_a{s.io.principal_point, 1.2 * s.io.principal_distance}, io_b = io_a;
  REQUIRE(estimate_with_principal_distance(s.segments, io_a, grouping, a).ok());
  REQUIRE(estimate_with_principal_distance(s.segments, io_b, vague, b).ok());
  REQUIRE(a.estimated);
  REQUIRE(b.estimated);
  // the free points' precision, and so σ_c, follow the estimator's noise
  // model (the same options in SelfCalibrationOptions before gave one σ_c)
  CHECK(b.sigma > 1.5 * a.sigma);
}

TEST_CASE("segments shorter than the estimator's min_length take no part in the self-calibration",
          "[legoland][self_calibration]") {
  // Each scene again with short copies of its directions' segments
  // (with_short_copies, 30 px; min_length 40): the estimator does not see
  // them, so neither may the fit of c.
  std::mt19937_64 rng(4250);
  SceneOptions so;
  so.segments_per_direction = 15;
  so.principal_point_jitter = 0;
  ManhattanEstimator estimator{Method::grouping};
  estimator.grouping.min_length = 40;
  int compared = 0;
  for (int n = 0; n < 20; ++n) {
    const Scene s = make_scene(rng, so);
    const std::vector<Segment> more = with_short_copies(s.segments, s.labels, 40);
    InteriorOrientation a{s.io.principal_point, 1.2 * s.io.principal_distance}, b = a;
    PrincipalDistanceEstimate ia, ib;
    const ManhattanEstimate ea = estimate_with_principal_distance(s.segments, a, estimator, ia);
    const ManhattanEstimate eb = estimate_with_principal_distance(more, b, estimator, ib);
    REQUIRE(ia.estimated == ib.estimated);
    if (!ia.estimated) continue;
    ++compared;
    CHECK(a.principal_distance == b.principal_distance);
    CHECK(ia.sigma == ib.sigma);
    CHECK(ea.rotation.as_matrix() == eb.rotation.as_matrix());
  }
  CHECK(compared >= 15);
}

TEST_CASE("a free point's direction, covariance and variance factor describe the same segments",
          "[legoland][self_calibration]") {
  // Half of direction 1's segments seed the point (label 1); the other half
  // is background the refit may take in (label 0), or another group's that
  // it may not (label 7). After one round the point is the seed half's fit
  // in both cases: its variance factor (the segments are noisier than the
  // model says, so it exceeds 1) must not count members added after the
  // fit. Over many rounds the background half joins and the point tightens.
  SceneOptions so;
  so.background_segments = 0;
  so.segments_per_direction = 40;
  so.endpoint_sigma = 1.5;
  RefinementOptions ro;
  ro.endpoint_sigma = 1.0;
  ro.model_sigma_deg = 0;
  ro.direction_sigma_deg = 0;
  const detail::NoiseModel<double> model(ro);
  std::mt19937_64 rng(5);
  for (int s = 0; s < 20; ++s) {
    const Scene scene = make_scene(rng, so);
    const auto obs = detail::prepare(scene.segments, scene.io, 1.0, "test");
    std::vector<int> absorbable(obs.size()), foreign(obs.size());
    int seeds = 0;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const int label = scene.labels[std::size_t(obs[i].index)];
      absorbable[i] = foreign[i] = label;
      if (label == 1 && seeds++ % 2 == 1) {
        absorbable[i] = 0;
        foreign[i] = 7;
      }
    }
    const Eigen::Vector3d d0 = scene.rotation.as_matrix().col(0);
    detail::FreePoint<double> a, b, all, seeded;
    REQUIRE(detail::free_point(obs, absorbable, 0, d0, model, a, 1));
    REQUIRE(detail::free_point(obs, foreign, 0, d0, model, b, 1));
    CHECK((a.direction - b.direction).norm() < 1e-12);
    CHECK((a.covariance - b.covariance).norm() < 1e-9 * b.covariance.norm());
    REQUIRE(detail::free_point(obs, absorbable, 0, d0, model, all));
    REQUIRE(detail::free_point(obs, foreign, 0, d0, model, seeded));
    CHECK(all.covariance.trace() < 0.8 * seeded.covariance.trace());
  }
}
