// estimate_by_grouping (4.2): exact recovery, error against noise, the paper's
// protocol over 500 seeded scenes, labels, two directions, bad input.

#include <rotkit/constants.hpp>
#include <rotkit/legoland/grouping.hpp>

#include <algorithm>
#include <random>

#include "support/catch.hpp"
#include "support/matchers.hpp"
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
GroupingOptions grouping_options_for(double sigma) {
  GroupingOptions o;
  o.refinement.endpoint_sigma = sigma;
  o.refinement.model_sigma_deg = 0.05;
  o.refinement.direction_sigma_deg = 0;
  return o;
}

}  // namespace

TEST_CASE("grouping recovers a noise-free scene to 1e-9", "[legoland][grouping]") {
  std::mt19937_64 rng(31);
  SceneOptions so;
  so.endpoint_sigma = 0;
  so.segments_per_direction = 8;
  so.background_segments = 0;  // background consistent by chance moves any estimate
  GroupingOptions o = grouping_options_for(0.01);  // a noise model that matches noise-free data
  o.refinement.model_sigma_deg = 0;
  for (int s = 0; s < 50; ++s) {
    const Scene scene = make_scene(rng, so);
    const ManhattanEstimate e = estimate_by_grouping(scene.segments, scene.io, o);
    REQUIRE(e.ok());
    CHECK(error_deg(e, scene) * kDegree < 1e-9);
    CHECK(e.directions_found == 3);
  }
}

TEST_CASE("the error grows with the noise", "[legoland][grouping]") {
  SceneOptions so;
  so.segments_per_direction = 10;
  so.background_segments = 10;
  double previous = 0;
  for (double sigma : {0.1, 0.5, 2.0}) {
    so.endpoint_sigma = sigma;
    std::mt19937_64 rng(32);
    std::vector<double> errors;
    for (int s = 0; s < 60; ++s) {
      const Scene scene = make_scene(rng, so);
      errors.push_back(error_deg(estimate_by_grouping(scene.segments, scene.io, grouping_options_for(sigma)), scene));
    }
    std::sort(errors.begin(), errors.end());
    const double median = errors[errors.size() / 2];
    CAPTURE(sigma, median);
    CHECK(median > 2 * previous);
    previous = median;
  }
}

TEST_CASE("grouping on the paper's protocol: 5 lines per direction, 30 background, 0.7 px, 500 scenes", "[legoland][grouping][protocol]") {
  // Issue #4: at least 98 % within 2° modulo the octahedral group and a median
  // error ≤ 0.5° (the estimator given the true labels reaches ~0.25°).
  const std::uint64_t seed = 40000;
  CAPTURE(seed);
  SceneOptions so;  // the defaults are the protocol
  std::vector<double> errors;
  int labels_right = 0, labels_true = 0;
  for (int s = 0; s < 500; ++s) {
    std::mt19937_64 rng(seed + std::uint64_t(s));
    const Scene scene = make_scene(rng, so);
    const ManhattanEstimate e = estimate_by_grouping(scene.segments, scene.io, grouping_options_for(so.endpoint_sigma));
    const double err = error_deg(e, scene);
    errors.push_back(err);
    if (err < 2) {
      // labels, with the estimate's columns matched to the truth's
      const Eigen::Matrix3d em = e.rotation.as_matrix(), tm = scene.rotation.as_matrix();
      for (std::size_t i = 0; i < scene.segments.size(); ++i) {
        if (scene.labels[i] == 0) continue;
        ++labels_true;
        if (e.labels[i] == 0) continue;
        Eigen::Index best;
        (tm.transpose() * em.col(e.labels[i] - 1)).cwiseAbs().maxCoeff(&best);
        labels_right += int(best) + 1 == scene.labels[i] ? 1 : 0;
      }
    }
  }
  std::vector<double> sorted = errors;
  std::sort(sorted.begin(), sorted.end());
  const double within = double(std::count_if(errors.begin(), errors.end(), [](double e) { return e < 2; })) / 500;
  const double median = sorted[250];
  INFO("within 2 deg " << 100 * within << " %, median " << median << " deg, true segments labelled right "
                       << 100.0 * labels_right / labels_true << " %");
  CHECK(within >= 0.98);
  CHECK(median <= 0.5);
  CHECK(double(labels_right) / labels_true >= 0.95);
}

TEST_CASE("two directions only", "[legoland][grouping]") {
  std::mt19937_64 rng(33);
  SceneOptions so;
  so.two_directions = true;
  so.segments_per_direction = 10;
  so.background_segments = 20;
  int good = 0, with_two = 0;
  for (int s = 0; s < 100; ++s) {
    const Scene scene = make_scene(rng, so);
    const ManhattanEstimate e = estimate_by_grouping(scene.segments, scene.io, grouping_options_for(so.endpoint_sigma));
    good += error_deg(e, scene) < 2 ? 1 : 0;
    with_two += e.ok() && e.directions_found >= 2 ? 1 : 0;
  }
  INFO(good << " of 100 within 2 deg");
  CHECK(good >= 90);
  CHECK(with_two == 100);
}

TEST_CASE("grouping reports why there is no answer, and rejects malformed input", "[legoland][grouping][errors]") {
  const InteriorOrientation io{Eigen::Vector2d(320, 240), 600};
  CHECK(estimate_by_grouping({}, io).status == Status::too_few_segments);
  // the message gives the minimum length as a user wrote it, not "10.000000"
  CHECK(estimate_by_grouping({}, io).message == "need at least 4 segments of at least 10 px, got 0");
  const std::vector<Segment> three = {{Eigen::Vector2d(0, 0), Eigen::Vector2d(100, 0)},
                                      {Eigen::Vector2d(0, 10), Eigen::Vector2d(100, 12)},
                                      {Eigen::Vector2d(0, 50), Eigen::Vector2d(0, 150)}};
  const ManhattanEstimate few = estimate_by_grouping(three, io);
  CHECK(few.status == Status::too_few_segments);
  CHECK_THAT(few.message, Catch::Contains("at least 4 segments"));
  CHECK(few.labels.size() == 3);
  // all parallel in the image and the world: one direction
  std::vector<Segment> parallel;
  for (int i = 0; i < 20; ++i) parallel.push_back({Eigen::Vector2d(10 + 25 * i, 100), Eigen::Vector2d(10 + 25 * i, 300)});
  const ManhattanEstimate one = estimate_by_grouping(parallel, io);
  CHECK_FALSE(one.ok());
  CHECK((one.status == Status::one_direction_only || one.status == Status::no_pronounced_peak));
  // zero-length and short segments are skipped, not fatal
  std::vector<Segment> with_junk = three;
  with_junk.push_back({Eigen::Vector2d(5, 5), Eigen::Vector2d(5, 5)});
  CHECK(estimate_by_grouping(with_junk, io).status == Status::too_few_segments);
  // non-finite input is malformed
  std::vector<Segment> bad = three;
  bad.push_back({Eigen::Vector2d(std::nan(""), 5), Eigen::Vector2d(5, 5)});
  CHECK_THROWS_WITH(estimate_by_grouping(bad, io), Catch::Contains("segment 3 has a non-finite coordinate"));
  CHECK_THROWS_AS(estimate_by_grouping(three, InteriorOrientation{Eigen::Vector2d(0, 0), -1}), rotkit::invalid_input);
}

TEST_CASE("duplicated segments do not break the estimate", "[legoland][grouping]") {
  std::mt19937_64 rng(34);
  const Scene scene = make_scene(rng, SceneOptions());
  std::vector<Segment> doubled = scene.segments;
  doubled.insert(doubled.end(), scene.segments.begin(), scene.segments.end());
  const ManhattanEstimate e = estimate_by_grouping(doubled, scene.io, grouping_options_for(0.7));
  REQUIRE(e.ok());
  CHECK(e.labels.size() == doubled.size());
  // as accurate as on the scene itself: a duplicate adds no information, so
  // the estimate stays where the single copy puts it
  const ManhattanEstimate single = estimate_by_grouping(scene.segments, scene.io, grouping_options_for(0.7));
  REQUIRE(single.ok());
  CAPTURE(error_deg(e, scene), error_deg(single, scene));
  CHECK(error_deg(e, scene) < 1.0);
  CHECK(rotkit::FiniteGroup<double>::octahedral().distance(e.rotation, single.rotation) / kDegree < 0.2);
  // each copy has the label of its original
  for (std::size_t i = 0; i < scene.segments.size(); ++i) CHECK(e.labels[i] == e.labels[i + scene.segments.size()]);
}

TEST_CASE("options outside their range are invalid input naming the option, not a status", "[legoland][grouping][errors]") {
  // (before: inlier_prior = 1 and bin_deg = 0 silently gave no_structure)
  std::mt19937_64 rng(5);
  const rotkit_synthetic::Scene scene = rotkit_synthetic::make_scene(rng);
  GroupingOptions prior;
  prior.refinement.inlier_prior = 1;
  CHECK_THROWS_WITH(estimate_by_grouping(scene.segments, scene.io, prior), Catch::Contains("inlier_prior"));
  GroupingOptions bins;
  bins.bin_deg = 0;
  CHECK_THROWS_WITH(estimate_by_grouping(scene.segments, scene.io, bins), Catch::Contains("bin_deg"));
  GroupingOptions tries;
  tries.max_first_tries = 0;
  CHECK_THROWS_AS(estimate_by_grouping(scene.segments, scene.io, tries), rotkit::invalid_input);
  GroupingOptions nan_sigma;
  nan_sigma.refinement.model_sigma_deg = std::nan("");
  CHECK_THROWS_WITH(estimate_by_grouping(scene.segments, scene.io, nan_sigma), Catch::Contains("model_sigma_deg"));
  CHECK(estimate_by_grouping(scene.segments, scene.io, GroupingOptions()).ok());
}
