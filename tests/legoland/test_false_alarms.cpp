// The false-alarm control (false_alarms.hpp) and the frame chosen by its
// joint support: random segments give no estimate; a second structure that
// shares a direction with the building neither hijacks the frame nor goes
// unreported (other_directions.hpp).

#include <rotkit/constants.hpp>
#include <rotkit/legoland/detail/false_alarms.hpp>
#include <rotkit/legoland.hpp>
#include <rotkit/legoland/grouping.hpp>
#include <rotkit/legoland/sphere_clustering.hpp>

#include <cmath>
#include <random>

#include "support/catch.hpp"
#include "synthetic/scene.hpp"

using namespace rotkit::legoland;
using namespace rotkit_synthetic;

namespace {

using rotkit::kDegree;

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) / kDegree;
}

/// The competing-structure protocol: a building of 12 segments per
/// direction, 30 background, 0.7 px, and 16 segments along a scene axis
/// turned by 10–45° about another.
SceneOptions competing_protocol() {
  SceneOptions so;
  so.segments_per_direction = 12;
  so.competing_segments = 16;
  return so;
}

/// The frame that the competing structure would make: the shared axis, the
/// competing direction and their cross product.
Eigen::Matrix3d competing_frame(const Scene& s) {
  const Eigen::Matrix3d r = s.rotation.as_matrix();
  Eigen::Index shared;
  (r.transpose() * s.competing_direction).cwiseAbs().minCoeff(&shared);  // the axis it turned about is ⊥ to it
  const Eigen::Vector3d a = r.col(shared), b = s.competing_direction.normalized();
  Eigen::Matrix3d f;
  f << a, b, a.cross(b);
  return rotkit::orthonormalize<double>(f).as_matrix();
}

}  // namespace

TEST_CASE("a random segment's likelihood ratio has mean at most 1 and close to it (the NFA's calibration)",
          "[legoland][false_alarms]") {
  // Under H0 each Λ_i has mean 1, which makes 1/B a number of false alarms.
  // A wrong normalisation of f/b (e.g. √(π/2) left out: mean 0.80) fails.
  std::mt19937_64 rng(501);
  std::uniform_real_distribution<double> u(0, 1);
  const InteriorOrientation io{{319.5, 239.5}, 600};
  const detail::NoiseModel<double> model(RefinementOptions{});
  const Eigen::Matrix3d r = random_rotation(rng).as_matrix();
  double sum = 0;
  const int n = 400000;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d m(40 + 560 * u(rng), 40 + 400 * u(rng));
    const double angle = rotkit::pi<double>() * u(rng);
    const Eigen::Vector2d h = 15 * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    const auto obs = detail::prepare(std::vector<Segment>{{m - h, m + h}}, io, 0.0, "test");
    REQUIRE(obs.size() == 1);
    sum += detail::direction_likelihood_ratio(obs[0], r.col(i % 3), model);
  }
  const double mean = sum / n;
  CAPTURE(mean);
  CHECK(mean < 1.03);  // ≤ 1 but for the Monte Carlo error (σ ≈ 0.01)
  CHECK(mean > 0.95);  // inadmissible directions count 0: a little below 1
}

TEST_CASE("structureless sets give no estimate: random segments, 50 / 200 / 1000", "[legoland][false_alarms]") {
  // Issue #10: both methods answered ok on random segments. Measured at the
  // default threshold (log10 NFA ≤ 0), the smallest log10 NFA of 300 sets:
  // grouping 0.1 / 1.0 / 1.3 for 50 / 200 / 1000 segments.
  struct Batch {
    int count, grouping_sets, sphere_sets;
  };
  for (const Batch b : {Batch{50, 100, 40}, Batch{200, 100, 30}, Batch{1000, 20, 8}}) {
    int grouping_answers = 0, sphere_answers = 0;
    for (int s = 0; s < std::max(b.grouping_sets, b.sphere_sets); ++s) {
      std::mt19937_64 rng(std::uint64_t(600000 + 1000 * b.count + s));
      const Scene scene = make_structureless(rng, b.count);
      if (s < b.grouping_sets) {
        const ManhattanEstimate e = estimate_by_grouping(scene.segments, scene.io);
        grouping_answers += e.ok() ? 1 : 0;
        if (e.status == Status::no_structure) {
          CHECK(e.log10_nfa > 0);
        }
      }
      if (s < b.sphere_sets) sphere_answers += estimate_by_sphere_clustering(scene.segments, scene.io).ok() ? 1 : 0;
    }
    CAPTURE(b.count, grouping_answers, sphere_answers);
    CHECK(grouping_answers <= (b.count == 50 ? 1 : 0));
    CHECK(sphere_answers <= (b.count == 50 ? 1 : 0));
  }
}

TEST_CASE("no_structure withdraws the answer and says why, an estimate carries its evidence", "[legoland][false_alarms]") {
  std::mt19937_64 rng(602);
  const Scene noise = make_structureless(rng, 200);
  const ManhattanEstimate none = estimate_by_grouping(noise.segments, noise.io);
  REQUIRE(none.status == Status::no_structure);
  CHECK(std::string(to_string(none.status)) == "no_structure");
  CHECK(none.message.find("NFA") != std::string::npos);
  CHECK(std::isfinite(none.log10_nfa));
  CHECK(none.log10_nfa > 0);
  CHECK(none.rotation.angle() == 0);
  CHECK(std::isnan(none.covariance(0, 0)));
  CHECK(std::count(none.labels.begin(), none.labels.end(), 0) == long(noise.segments.size()));
  CHECK(none.other_directions.empty());

  SceneOptions so;
  so.segments_per_direction = 10;
  const Scene scene = make_scene(rng, so);
  const ManhattanEstimate e = estimate_by_grouping(scene.segments, scene.io);
  REQUIRE(e.ok());
  CHECK(e.log10_nfa <= 0);
  for (double v : e.direction_log10_nfa) CHECK(v < 0);
  // a stricter threshold than the evidence turns the same answer down
  GroupingOptions strict;
  strict.refinement.max_log10_nfa = e.log10_nfa - 1;
  CHECK(estimate_by_grouping(scene.segments, scene.io, strict).status == Status::no_structure);
}

TEST_CASE("a competing structure: the building's frame wins, the other direction is reported",
          "[legoland][false_alarms][protocol]") {
  // Issue #10: grouping picked the competing frame in 4.3 % of such scenes
  // (measured on 1000); by its joint support now 0.3 % (seeds 40000…) and
  // 0.2 % (90000…); sphere clustering 0 % and 0.2 %.
  const SceneOptions so = competing_protocol();
  const int grouping_scenes = 150, sphere_scenes = 50;
  int grouping_wrong = 0, sphere_wrong = 0, reported = 0;
  for (int s = 0; s < grouping_scenes; ++s) {
    std::mt19937_64 rng(std::uint64_t(610000 + s));
    const Scene scene = make_scene(rng, so);
    // the scene has an answer: the building explains more than the competing frame
    const detail::NoiseModel<double> model(RefinementOptions{});
    const auto obs = detail::prepare(scene.segments, scene.io, 10.0, "test");
    REQUIRE(detail::evidence_cost(obs, scene.rotation.as_matrix(), model, 0.5) <
            detail::evidence_cost(obs, competing_frame(scene), model, 0.5));
    const ManhattanEstimate e = estimate_by_grouping(scene.segments, scene.io);
    grouping_wrong += error_deg(e, scene) < 2 ? 0 : 1;
    for (const OtherDirection& d : e.other_directions) {
      if (angle_deg(d.direction, scene.competing_direction) < 2) {
        ++reported;
        CHECK(d.log10_nfa <= 0);
        CHECK(d.segments.size() >= 8);
        break;
      }
    }
    if (s < sphere_scenes) sphere_wrong += error_deg(estimate_by_sphere_clustering(scene.segments, scene.io), scene) < 2 ? 0 : 1;
  }
  CAPTURE(grouping_wrong, sphere_wrong, reported);
  CHECK(grouping_wrong <= 2);
  CHECK(sphere_wrong <= 1);
  CHECK(reported >= grouping_scenes - 5);  // measured: 992 of 1000
}

TEST_CASE("no other direction is invented on an exactly Manhattan scene", "[legoland][false_alarms]") {
  SceneOptions so;  // the paper's protocol: 5 per direction, 30 background
  int invented = 0;
  for (int s = 0; s < 150; ++s) {
    std::mt19937_64 rng(std::uint64_t(620000 + s));
    const Scene scene = make_scene(rng, so);
    invented += int(estimate_by_grouping(scene.segments, scene.io).other_directions.size());
  }
  CAPTURE(invented);
  // measured: 3 in 1000 scenes (seeds 80000…); a direction's NFA ≤ 1 allows
  // about one false alarm in a hundred images of this kind
  CHECK(invented <= 3);
}
