// estimate_atlanta and the Atlanta estimate of estimate_camera: one vertical
// and 2–4 horizontal directions at random angles (synthetic/
// atlanta_scene.hpp), level and tilted cameras, clutter. Checked: the
// horizon and its σ, c and its σ (the z of the errors over many scenes),
// the directions found, and that a Manhattan scene gives the Manhattan
// estimate unchanged.

#include <rotkit/constants.hpp>
#include <rotkit/legoland/atlanta.hpp>
#include <rotkit/legoland/camera_estimate.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "synthetic/atlanta_scene.hpp"
#include "support/catch.hpp"
#include "support/statistics.hpp"
#include "synthetic/scene.hpp"

using namespace rotkit::legoland;
using rotkit_test::median;
using rotkit_synthetic::AtlantaScene;
using rotkit_synthetic::AtlantaSceneOptions;

namespace {

/// The z of a horizon's error at the image's two edges against its band.
void horizon_z(const Horizon& found, const AtlantaScene& s, double width, std::vector<double>& z) {
  const Eigen::Vector3d truth = s.horizon();
  const double xs[2] = {0.0, width - 1};
  for (int i = 0; i < 2; ++i) {
    z.push_back(std::abs(line_height(found.line, xs[i]) - line_height(truth, xs[i])) / found.sigma[std::size_t(i)]);
  }
}

/// How many of the scene's horizontal directions the estimate found (within 1°).
int found_horizontal(const AtlantaEstimate& e, const AtlantaScene& s) {
  int found = 0;
  for (const Eigen::Vector3d& d : s.horizontal) {
    for (const SceneDirection& h : e.horizontal) {
      if (std::abs(h.direction.dot(d)) > std::cos(rotkit::kDegree)) {
        ++found;
        break;
      }
    }
  }
  return found;
}

/// The estimator with the scenes' noise model: endpoints of σ 0.7 px, and
/// exact directions (no model error, no deviation from the Atlanta world).
ManhattanEstimator synthetic_estimator() {
  ManhattanEstimator estimator;
  estimator.grouping.refinement.endpoint_sigma = AtlantaSceneOptions().endpoint_sigma;
  estimator.grouping.refinement.model_sigma_deg = 0;
  estimator.grouping.refinement.direction_sigma_deg = 0;
  return estimator;
}

}  // namespace

TEST_CASE("a Manhattan scene gives the Manhattan estimate unchanged", "[atlanta]") {
  std::mt19937_64 rng(2101);
  int compared = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const rotkit_synthetic::Scene s = rotkit_synthetic::make_scene(rng);
    const ManhattanEstimate m = estimate_by_grouping(s.segments, s.io);
    const AtlantaEstimate a = estimate_atlanta(s.segments, s.io);
    REQUIRE(a.status == m.status);
    if (!m.ok()) continue;
    ++compared;
    CHECK(a.model == Model::manhattan);
    CHECK(a.rotation.as_matrix() == m.rotation.as_matrix());
    CHECK(a.covariance == m.covariance);
    CHECK(a.horizon.line == horizon(m, s.io, 2 * s.io.principal_point.x() + 1).line);
    // the vertical's segments are labelled 1, every frame segment keeps a direction
    for (std::size_t i = 0; i < s.segments.size(); ++i) CHECK((a.labels[i] != 0) == (m.labels[i] != 0));
  }
  CHECK(compared >= 35);
}

TEST_CASE("Atlanta scenes with c known: the horizon from every horizontal direction, with an honest band",
          "[atlanta]") {
  std::mt19937_64 rng(2102);
  const AtlantaSceneOptions options;
  std::vector<double> errors, z;
  int atlanta = 0, scenes = 0, all_found = 0, labelled = 0, labelled_right = 0;
  for (int trial = 0; trial < 120; ++trial) {
    AtlantaSceneOptions o = options;
    o.level = trial % 3 == 0;  // a third level, the zenith at infinity
    const AtlantaScene s = rotkit_synthetic::make_atlanta_scene(rng, o);
    AtlantaOptions atlanta_options;
    atlanta_options.estimator = synthetic_estimator();
    atlanta_options.image_width = o.width;
    const AtlantaEstimate e = estimate_atlanta(s.segments, s.io, atlanta_options);
    ++scenes;
    if (!e.ok()) {
      errors.push_back(1.0);
      continue;
    }
    atlanta += e.model == Model::atlanta;
    all_found += found_horizontal(e, s) == int(s.horizontal.size());
    // the vertical is the scene's
    CHECK(std::abs(e.vertical.direction.dot(s.vertical)) > std::cos(0.5 * rotkit::kDegree));
    errors.push_back(rotkit_synthetic::horizon_distance(e.horizon.line, s.horizon(), o.width) / o.height);
    horizon_z(e.horizon, s, o.width, z);
    // labels: the vertical 1, the horizontal directions 2 + j, each the
    // direction of the segment's own line in the scene
    for (std::size_t i = 0; i < s.segments.size(); ++i) {
      REQUIRE(e.labels[i] >= 0);
      REQUIRE(e.labels[i] <= 1 + int(e.horizontal.size()));
      if (e.labels[i] == 0 || s.labels[i] == 0) continue;
      ++labelled;
      // right: the labelled direction is the estimate's nearest to the truth's
      const Eigen::Vector3d truth = s.labels[i] == 1 ? s.vertical : s.horizontal[std::size_t(s.labels[i] - 2)];
      int nearest = 1;
      double best = std::abs(e.vertical.direction.dot(truth));
      for (std::size_t j = 0; j < e.horizontal.size(); ++j) {
        if (std::abs(e.horizontal[j].direction.dot(truth)) > best) {
          best = std::abs(e.horizontal[j].direction.dot(truth));
          nearest = 2 + int(j);
        }
      }
      labelled_right += e.labels[i] == nearest ? 1 : 0;
    }
  }
  INFO("labelled " << labelled << ", the right direction " << labelled_right);
  // measured 95.5 %: a segment near the horizon line fits every horizontal
  // direction, and a direction the estimate misses lends its segments to a
  // neighbour
  CHECK(labelled_right >= 0.94 * labelled);
  INFO("scenes " << scenes << ", atlanta " << atlanta << ", all horizontal found " << all_found);
  CHECK(median(errors) <= 0.005);
  CHECK(atlanta >= scenes / 2);
  CHECK(all_found >= scenes / 2);
  const double mz = median(z);
  INFO("median horizon error " << median(errors) << " H, median |z| " << mz);
  CHECK(mz >= 0.5);
  CHECK(mz <= 0.9);
}

TEST_CASE("Atlanta scenes with c unknown: c and the horizon from every horizontal direction, honest sigmas",
          "[atlanta]") {
  std::mt19937_64 rng(2103);
  std::vector<double> c_errors, c_z, horizon_errors, z;
  int estimated = 0, scenes = 0, atlanta = 0;
  for (int trial = 0; trial < 120; ++trial) {
    AtlantaSceneOptions o;
    o.level = trial % 4 == 0;
    const AtlantaScene s = rotkit_synthetic::make_atlanta_scene(rng, o);
    const CameraEstimate camera =
        estimate_camera_with(s.segments, ImageSize{o.width, o.height}, CameraPrior(), synthetic_estimator());
    ++scenes;
    if (!camera.estimate.ok()) {
      horizon_errors.push_back(1.0);
      continue;
    }
    atlanta += camera.atlanta.model == Model::atlanta;
    const double c_error = camera.io.principal_distance / s.io.principal_distance - 1;
    if (camera.principal_distance_source == DistanceSource::vanishing_points) {
      ++estimated;
      c_errors.push_back(std::abs(c_error));
      c_z.push_back(std::abs(camera.io.principal_distance - s.io.principal_distance) /
                    camera.principal_distance_sigma);
    }
    horizon_errors.push_back(rotkit_synthetic::horizon_distance(camera.atlanta.horizon.line, s.horizon(), o.width) /
                             o.height);
    horizon_z(camera.atlanta.horizon, s, o.width, z);
  }
  INFO("scenes " << scenes << ", c estimated " << estimated << ", atlanta " << atlanta);
  INFO("median |c error| " << median(c_errors) << ", median |z_c| " << median(c_z));
  INFO("median horizon error " << median(horizon_errors) << " H, median |z| " << median(z));
  CHECK(estimated >= scenes * 2 / 3);
  CHECK(median(c_errors) <= 0.02);
  CHECK(median(c_z) >= 0.5);
  CHECK(median(c_z) <= 0.9);
  CHECK(median(horizon_errors) <= 0.005);
  CHECK(median(z) >= 0.5);
  CHECK(median(z) <= 0.9);
}

TEST_CASE("two streets at an angle determine c where the building alone does not", "[atlanta]") {
  // A pitched camera (the zenith finite) facing a facade square on: the
  // building's horizontal direction is the camera's x axis, its vanishing
  // point at infinity, so the building tells c nothing (a zenith and a point
  // at infinity). A street at 50° about the vertical has a finite vanishing
  // point, which with the zenith fixes c: (h − p)·(z − p) = −c².
  int told = 0, trials = 0;
  std::vector<double> errors;
  std::mt19937_64 rng(2104);
  for (int trial = 0; trial < 12; ++trial) {
    AtlantaSceneOptions o;
    o.max_roll_deg = 0;
    AtlantaScene s = rotkit_synthetic::make_atlanta_scene(rng, o);
    // replace the horizontal directions by the facade's and the street's
    const Eigen::Vector3d side = s.vertical.cross(Eigen::Vector3d(0, 0, 1)).normalized();
    const Eigen::Vector3d forward = s.vertical.cross(side).normalized();
    std::vector<Segment> segments;
    for (std::size_t i = 0; i < s.segments.size(); ++i) {
      if (s.labels[i] <= 1) segments.push_back(s.segments[i]);  // the vertical and the clutter
    }
    // segments along the facade (side) and the street (50° from it)
    const double angle = 50 * rotkit::kDegree;
    const Eigen::Vector3d street = std::cos(angle) * side + std::sin(angle) * forward;
    std::uniform_real_distribution<double> u(-1, 1);
    std::normal_distribution<double> noise(0, 0.7);
    auto project = [&](const Eigen::Vector3d& x) {
      return Eigen::Vector2d(s.io.principal_point.x() + s.io.principal_distance * x.x() / x.z(),
                             s.io.principal_point.y() + s.io.principal_distance * x.y() / x.z());
    };
    for (const Eigen::Vector3d& d : {side, street}) {
      int made = 0;
      for (int attempt = 0; made < 25 && attempt < 5000; ++attempt) {
        const Eigen::Vector3d centre(8 * u(rng), 5 * u(rng), 14 + 6 * u(rng));
        const Eigen::Vector3d a = centre - (2 + u(rng)) * d, b = centre + (2 + u(rng)) * d;
        if (a.z() < 1 || b.z() < 1) continue;
        Eigen::Vector2d p = project(a), q = project(b);
        if (!rotkit_synthetic::scene_detail::clip(p, q, o.width, o.height) || (p - q).norm() < 40) continue;
        segments.push_back({p + Eigen::Vector2d(noise(rng), noise(rng)), q + Eigen::Vector2d(noise(rng), noise(rng))});
        ++made;
      }
    }
    const CameraEstimate camera = estimate_camera(segments, ImageSize{o.width, o.height});
    if (!camera.estimate.ok()) continue;
    ++trials;
    if (camera.principal_distance_source == DistanceSource::vanishing_points) {
      ++told;
      errors.push_back(std::abs(camera.io.principal_distance / s.io.principal_distance - 1));
    }
  }
  INFO(told << " of " << trials << " told c");
  CHECK(trials >= 10);
  CHECK(told >= trials * 3 / 4);
  CHECK(median(errors) <= 0.02);
}

TEST_CASE("estimate_atlanta rejects bad options and interior orientations", "[atlanta]") {
  std::mt19937_64 rng(2105);
  const AtlantaScene s = rotkit_synthetic::make_atlanta_scene(rng);
  AtlantaOptions bad;
  bad.image_width = -1;
  CHECK_THROWS_AS(estimate_atlanta(s.segments, s.io, bad), rotkit::invalid_input);
  CHECK_THROWS_AS(estimate_atlanta(s.segments, InteriorOrientation{s.io.principal_point, -5}), rotkit::invalid_input);
}

TEST_CASE("segments shorter than the estimator's min_length take no part in the Atlanta estimate", "[atlanta]") {
  // Each scene again with short copies of its directions' segments
  // (with_short_copies, 30 px; min_length 40): the estimator does not see
  // them, so the Atlanta estimate must be the same, bit for bit, with the
  // copies labelled background.
  std::mt19937_64 rng(2111);
  AtlantaSceneOptions o;
  o.horizontal_min = o.horizontal_max = 3;
  ManhattanEstimator estimator = synthetic_estimator();
  estimator.grouping.min_length = 40;
  AtlantaOptions options;
  options.estimator = estimator;
  int compared = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const AtlantaScene s = rotkit_synthetic::make_atlanta_scene(rng, o);
    const std::vector<Segment> more = rotkit_synthetic::with_short_copies(s.segments, s.labels, 40);
    const AtlantaEstimate alone = estimate_atlanta(s.segments, s.io, options);
    const AtlantaEstimate with = estimate_atlanta(more, s.io, options);
    REQUIRE(alone.status == with.status);
    if (!alone.ok()) continue;
    ++compared;
    CHECK(alone.rotation.as_matrix() == with.rotation.as_matrix());
    CHECK(alone.covariance == with.covariance);
    CHECK(alone.horizon.line == with.horizon.line);
    REQUIRE(alone.horizontal.size() == with.horizontal.size());
    for (std::size_t j = 0; j < alone.horizontal.size(); ++j) {
      CHECK(alone.horizontal[j].direction == with.horizontal[j].direction);
    }
    for (std::size_t i = s.segments.size(); i < more.size(); ++i) CHECK(with.labels[i] == 0);
  }
  CHECK(compared >= 15);
}

TEST_CASE("atlanta_from and estimate_atlanta validate what they are given", "[atlanta]") {
  std::mt19937_64 rng(2106);
  const AtlantaScene s = rotkit_synthetic::make_atlanta_scene(rng);
  const ManhattanEstimate e = estimate_by_grouping(s.segments, s.io);
  REQUIRE(e.has_rotation());
  RefinementOptions bad;
  bad.direction_sigma_deg = -1;
  CHECK_THROWS_WITH(atlanta_from(e, s.segments, s.io, bad, 1152.0), Catch::Contains("atlanta_from"));
  CHECK_THROWS_AS(atlanta_from(e, s.segments, s.io, RefinementOptions(), -1.0), rotkit::invalid_input);
  CHECK_THROWS_AS(atlanta_from(e, s.segments, s.io, RefinementOptions(), 1152.0, -2.0), rotkit::invalid_input);
  CHECK_THROWS_AS(atlanta_from(e, s.segments, InteriorOrientation{s.io.principal_point, 0}, RefinementOptions(), 1152.0),
                  rotkit::invalid_input);
  const std::vector<Segment> fewer(s.segments.begin(), s.segments.end() - 1);
  CHECK_THROWS_WITH(atlanta_from(e, fewer, s.io, RefinementOptions(), 1152.0), Catch::Contains("labels"));
  AtlantaOptions bad_estimator;
  bad_estimator.estimator.grouping.min_length = -3;
  CHECK_THROWS_WITH(estimate_atlanta(s.segments, s.io, bad_estimator), Catch::Contains("min_length"));
}
