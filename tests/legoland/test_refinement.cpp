// The shared classification and refinement (4.2.2 steps 3-4, erratum 8):
// the noise model, convergence, the covariance by Monte Carlo, and the
// reduction with relabelling.

#include <rotkit/legoland/detail/search.hpp>
#include <rotkit/legoland.hpp>
#include <rotkit/legoland/detail/refinement.hpp>

#include <random>

#include "support/catch.hpp"
#include "support/matchers.hpp"
#include "synthetic/scene.hpp"

using namespace rotkit::legoland;
using namespace rotkit_test;
using namespace rotkit_synthetic;
using rotkit::kDegree;

namespace {

RefinementOptions refinement_options_for(double sigma) {
  RefinementOptions o;
  o.endpoint_sigma = sigma;
  o.model_sigma_deg = 0;  // the synthetic scenes are exactly pinhole and Manhattan
  o.direction_sigma_deg = 0;
  return o;
}

/// Columns of `estimate` matched to columns of `truth` (by |cos|).
std::array<int, 4> column_map(const rotkit::Rotationd& estimate, const rotkit::Rotationd& truth) {
  std::array<int, 4> map{{0, 0, 0, 0}};
  const Eigen::Matrix3d e = estimate.as_matrix(), t = truth.as_matrix();
  for (int k = 0; k < 3; ++k) {
    Eigen::Index best;
    (t.transpose() * e.col(k)).cwiseAbs().maxCoeff(&best);
    map[std::size_t(k + 1)] = int(best) + 1;
  }
  return map;
}

/// NEES and error (rad) of a refinement of `scene` started at its truth.
struct Trial {
  double nees, error;
};

Trial refine_from_truth(const Scene& scene, const detail::NoiseModel<double>& model, const RefinementOptions& options) {
  const auto obs = detail::prepare(scene.segments, scene.io, 1.0, "test");
  const auto refined = detail::refine(obs, scene.rotation.as_matrix(), model, options);
  REQUIRE(refined.ok);
  const Eigen::Vector3d d = (rotkit::Rotationd::from_matrix(refined.r) * scene.rotation.inverse()).as_rotation_vector();
  return {d.dot(refined.covariance.ldlt().solve(d)), d.norm()};
}

}  // namespace

TEST_CASE("the noise model's variance matches the residuals of true segments", "[legoland][refinement]") {
  // Standardised residuals of true segments at the true directions: E z² = 1.
  std::mt19937_64 rng(21);
  SceneOptions so;
  so.background_segments = 0;
  so.segments_per_direction = 20;
  const detail::NoiseModel<double> model(refinement_options_for(so.endpoint_sigma));
  double sum = 0;
  int count = 0;
  for (int s = 0; s < 200; ++s) {
    const Scene scene = make_scene(rng, so);
    const auto obs = detail::prepare(scene.segments, scene.io, 1.0, "test");
    for (const auto& o : obs) {
      sum += model.z2(o, scene.rotation.as_matrix().col(scene.labels[std::size_t(o.index)] - 1));
      ++count;
    }
  }
  CHECK_THAT(sum / count, Catch::Matchers::WithinAbs(1.0, 0.05));
}

TEST_CASE("refinement converges from a few degrees off, and its covariance is consistent", "[legoland][refinement]") {
  // 20 segments per direction, no background: the estimated variance factor
  // has 57 degrees of freedom, E[NEES] = 3 · 57/55 = 3.11. Measured over 5
  // seeds of 2000 trials: 3.24-3.32 (with the true labels 3.05-3.15; the
  // classification's selection leaves ~5 % optimism), 3.37 before the
  // variance factor was corrected for the truncation at the inlier threshold.
  std::mt19937_64 rng(22);
  SceneOptions so;
  so.background_segments = 0;
  so.segments_per_direction = 20;
  const RefinementOptions options = refinement_options_for(so.endpoint_sigma);
  const detail::NoiseModel<double> model(options);
  double sum = 0;
  int supported = 0, total = 0;
  const int trials = 2000;
  for (int t = 0; t < trials; ++t) {
    const Scene scene = make_scene(rng, so);
    const auto obs = detail::prepare(scene.segments, scene.io, 1.0, "test");
    std::normal_distribution<double> off(0, 0.5 * kDegree);  // a hypothesis' precision
    const Eigen::Matrix3d start =
        rotkit::Rotationd::from_rotation_vector(rotkit_synthetic::draw<3>(off, rng)).as_matrix() *
        scene.rotation.as_matrix();
    const auto refined = detail::refine(obs, start, model, options);
    REQUIRE(refined.ok);
    const Eigen::Vector3d delta = (rotkit::Rotationd::from_matrix(refined.r) * scene.rotation.inverse()).as_rotation_vector();
    sum += delta.dot(refined.covariance.ldlt().solve(delta));
    supported += refined.support[0] + refined.support[1] + refined.support[2];
    total += int(obs.size());
  }
  CHECK_THAT(sum / trials, Catch::Matchers::WithinAbs(3.11, 0.35));
  // beyond 3σ lie 0.27 % of true segments; a few more sit on two directions' lines
  CHECK(double(supported) / total >= 0.99);
}

TEST_CASE("directions that deviate from orthogonality: the fused estimate and its covariance", "[legoland][refinement]") {
  // Each direction turned by 0.6° (σ per tangent axis) off the orthogonal
  // triple. The joint estimate, which trusts orthogonality, is overconfident;
  // fusing the directions with σ_direction = 0.6° is consistent (NEES ≈ 3)
  // and more accurate.
  std::mt19937_64 rng(24);
  SceneOptions so;
  so.background_segments = 0;
  so.segments_per_direction = 20;
  so.direction_jitter_deg = 0.6;
  RefinementOptions joint = refinement_options_for(so.endpoint_sigma), fused = joint;
  fused.direction_sigma_deg = 0.6;
  fused.test_orthogonality = false;  // the fusion itself, in every trial
  const detail::NoiseModel<double> model(joint);
  double nees_joint = 0, nees_fused = 0, error_joint = 0, error_fused = 0;
  const int trials = 1000;
  for (int t = 0; t < trials; ++t) {
    const Scene scene = make_scene(rng, so);
    const Trial a = refine_from_truth(scene, model, joint), b = refine_from_truth(scene, model, fused);
    nees_joint += a.nees / trials;
    nees_fused += b.nees / trials;
    error_joint += a.error / trials;
    error_fused += b.error / trials;
  }
  INFO("NEES joint " << nees_joint << ", fused " << nees_fused << "; mean error joint " << error_joint / kDegree
                     << " deg, fused " << error_fused / kDegree << " deg");
  CHECK(nees_joint > 6);
  CHECK_THAT(nees_fused, Catch::Matchers::WithinAbs(3.0, 0.45));
  CHECK(error_fused < 0.85 * error_joint);
}

TEST_CASE("finish reduces to the central cell and renumbers labels with the columns", "[legoland][refinement]") {
  std::mt19937_64 rng(23);
  SceneOptions so;
  so.background_segments = 10;
  const RefinementOptions options = refinement_options_for(so.endpoint_sigma);
  const detail::NoiseModel<double> model(options);
  int right_all = 0, labelled_all = 0;
  for (int t = 0; t < 100; ++t) {
    const Scene scene = make_scene(rng, so);
    const auto obs = detail::prepare(scene.segments, scene.io, 1.0, "test");
    const auto refined = detail::refine(obs, scene.rotation.as_matrix(), model, options);
    const ManhattanEstimate e = detail::finish(refined, obs, scene.segments.size(), scene.io);
    REQUIRE(e.ok());
    CHECK(e.rotation.angle() <= 62.7994 * kDegree + 1e-9);
    CHECK(e.directions_found == 3);
    // every label k refers to column k of the reported rotation
    const auto map = column_map(e.rotation, scene.rotation);
    int right = 0, labelled = 0;
    for (std::size_t i = 0; i < scene.segments.size(); ++i) {
      if (scene.labels[i] == 0) continue;
      ++labelled;
      right += e.labels[i] > 0 && map[std::size_t(e.labels[i])] == scene.labels[i] ? 1 : 0;
    }
    right_all += right;
    labelled_all += labelled;
    // vanishing points are the columns seen through K
    for (int k = 0; k < 3; ++k) {
      CHECK_THAT(direction_from_vanishing_point(e.vanishing_points[std::size_t(k)], scene.io),
                 IsMatrixNear(Eigen::Vector3d(e.rotation.as_matrix().col(k) *
                                              (e.rotation.as_matrix()(2, k) < 0 ? -1.0 : 1.0)),
                              1e-12));
    }
  }
  CHECK(double(right_all) / labelled_all >= 0.98);
}

TEST_CASE("one supported direction is not an estimate", "[legoland][refinement]") {
  std::mt19937_64 rng(24);
  SceneOptions so;
  so.background_segments = 0;
  const Scene scene = make_scene(rng, so);
  std::vector<Segment> one;
  for (std::size_t i = 0; i < scene.segments.size(); ++i) {
    if (scene.labels[i] == 1) one.push_back(scene.segments[i]);
  }
  const RefinementOptions options = refinement_options_for(so.endpoint_sigma);
  const auto obs = detail::prepare(one, scene.io, 1.0, "test");
  const auto refined = detail::refine(obs, scene.rotation.as_matrix(), detail::NoiseModel<double>(options), options);
  CHECK_FALSE(refined.ok);
  const ManhattanEstimate e = detail::finish(refined, obs, one.size(), scene.io);
  CHECK(e.status == Status::one_direction_only);
  CHECK(e.directions_found == 1);
  CHECK(std::string(to_string(e.status)) == "one_direction_only");
  CHECK(e.covariance.hasNaN());
}

TEST_CASE("the orthogonality test: honest on exactly orthogonal scenes, overconfident on real-like ones",
          "[legoland][refinement]") {
  // σ_direction = 0.6° as shipped. On exactly orthogonal directions the
  // misclosure test keeps the joint estimate in ~95 % of the trials, and the
  // covariance is consistent, where fusing always makes it pessimistic (the
  // median NEES 0.5 of the synthetic protocol). But 0.6° of deviation often
  // passes the test, and the joint estimate is then overconfident: that is
  // why the test is off by default (real buildings deviate).
  SceneOptions so;
  so.background_segments = 0;
  so.segments_per_direction = 20;
  RefinementOptions tested = refinement_options_for(so.endpoint_sigma), always = tested;
  tested.direction_sigma_deg = always.direction_sigma_deg = 0.6;
  tested.test_orthogonality = true;
  always.test_orthogonality = false;
  const detail::NoiseModel<double> model(tested);
  for (const double jitter : {0.0, 0.6}) {
    so.direction_jitter_deg = jitter;
    std::mt19937_64 rng(25);
    double nees_tested = 0, nees_always = 0;
    const int trials = 600;
    for (int t = 0; t < trials; ++t) {
      const Scene scene = make_scene(rng, so);
      nees_tested += refine_from_truth(scene, model, tested).nees / trials;
      nees_always += refine_from_truth(scene, model, always).nees / trials;
    }
    CAPTURE(jitter, nees_tested, nees_always);
    if (jitter == 0) {
      CHECK_THAT(nees_tested, Catch::Matchers::WithinAbs(3.0, 0.45));
      CHECK(nees_always < 1.5);
    } else {
      CHECK_THAT(nees_always, Catch::Matchers::WithinAbs(3.0, 0.45));
      CHECK(nees_tested > 6);  // measured: 24
    }
  }
}
