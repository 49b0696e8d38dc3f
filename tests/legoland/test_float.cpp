// Legoland in float: the estimators, the camera estimate and the horizon
// instantiate for S = float (as the core does) and agree with double on the
// same seeded scenes to float's precision of the data.

#include <rotkit/legoland.hpp>

#include <random>
#include <vector>

#include "support/catch.hpp"
#include "synthetic/scene.hpp"

using namespace rotkit::legoland;
using namespace rotkit_synthetic;

namespace {

std::vector<BasicSegment<float>> as_float(const std::vector<Segment>& segments) {
  std::vector<BasicSegment<float>> out;
  for (const Segment& s : segments) out.push_back({s.start.cast<float>(), s.end.cast<float>()});
  return out;
}

BasicInteriorOrientation<float> as_float(const InteriorOrientation& io) {
  return {io.principal_point.cast<float>(), float(io.principal_distance)};
}

rotkit::Rotationd as_double(const rotkit::Rotation<float>& r) {
  return rotkit::Rotationd::from_matrix(rotkit::orthonormalize<double>(r.as_matrix().cast<double>()).as_matrix());
}

/// The paper's protocol scenes are exactly Manhattan: the noise model says so.
RefinementOptions exact() {
  RefinementOptions o;
  o.endpoint_sigma = 0.7;
  o.model_sigma_deg = 0.05;
  o.direction_sigma_deg = 0;
  return o;
}

}  // namespace

TEST_CASE("legoland in float agrees with double on seeded scenes", "[legoland][float]") {
  std::mt19937_64 rng(2026);
  GroupingOptions grouping;
  grouping.refinement = exact();
  SphereOptions sphere;
  sphere.refinement = exact();
  int compared = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Scene scene = make_scene(rng);
    const auto segments = as_float(scene.segments);
    const auto io = as_float(scene.io);
    const ManhattanEstimate by_double = estimate_by_grouping(scene.segments, scene.io, grouping);
    const BasicManhattanEstimate<float> by_float = estimate_by_grouping(segments, io, grouping);
    const BasicManhattanEstimate<float> sphere_float = estimate_by_sphere_clustering(segments, io, sphere);
    if (!by_double.ok() || error_deg(by_double, scene) > 2) continue;  // a failure of the scene, not of float
    ++compared;
    REQUIRE(by_float.ok());
    REQUIRE(sphere_float.ok());
    // float carries the pixels to ~1e-4 px at 640 px; the estimates differ by
    // far less than their own σ (~0.1–1°)
    CHECK(frame_error_deg(as_double(by_float.rotation), by_double.rotation) < 0.01);
    CHECK(frame_error_deg(as_double(sphere_float.rotation), scene.rotation) < 2);
    CHECK(by_float.covariance.allFinite());
    CHECK(by_float.labels.size() == segments.size());
    const BasicHorizon<float> h = horizon(by_float, io, 640.0f);
    const Horizon hd = horizon(by_double, scene.io, 640.0);
    CHECK(std::abs(line_height(h.line, 320.0f) - float(line_height(hd.line, 320.0))) < 0.05f);
    // the horizon's σ by central differences at float's own step
    // (Tolerances<float>::central_difference_step; double's 1e-6 would leave
    // float's rounding, ε/h ≈ 0.1, in the derivative)
    for (int end = 0; end < 2; ++end) {
      CHECK_THAT(double(h.sigma[std::size_t(end)]),
                 Catch::Matchers::WithinRel(hd.sigma[std::size_t(end)], 0.02));
    }
  }
  CHECK(compared >= 15);
}

TEST_CASE("the camera estimate in float estimates c as double does", "[legoland][float]") {
  std::mt19937_64 rng(77);
  SceneOptions o;
  o.segments_per_direction = 12;
  int compared = 0;
  for (int trial = 0; trial < 8; ++trial) {
    const Scene scene = make_scene(rng, o);
    CameraPrior prior;
    prior.principal_point = scene.io.principal_point;
    const CameraEstimate d = estimate_camera(scene.segments, ImageSize{o.width, o.height}, prior);
    const BasicCameraEstimate<float> f = estimate_camera(as_float(scene.segments), ImageSize{o.width, o.height}, prior);
    if (!d.estimate.ok() || d.principal_distance_source == DistanceSource::assumed) continue;
    ++compared;
    REQUIRE(f.estimate.ok());
    CHECK(f.principal_distance_source == d.principal_distance_source);
    CHECK(std::abs(double(f.io.principal_distance) - d.io.principal_distance) < 1e-3 * d.io.principal_distance);
  }
  CHECK(compared >= 4);
}

TEST_CASE("the lens's kappa in float is double's", "[legoland][float][distortion]") {
  std::mt19937_64 rng(135);
  SceneOptions o;
  o.distortion = -0.135;
  o.segments_per_direction = 25;
  for (int trial = 0; trial < 4; ++trial) {
    const Scene scene = make_scene(rng, o);
    CameraPrior prior;
    prior.principal_point = scene.io.principal_point;
    prior.principal_distance = scene.io.principal_distance;
    const CameraEstimate d = estimate_camera(scene.segments, ImageSize{o.width, o.height}, prior);
    const BasicCameraEstimate<float> f = estimate_camera(as_float(scene.segments), ImageSize{o.width, o.height}, prior);
    REQUIRE(d.distortion.significant);
    REQUIRE(f.distortion.significant);
    CHECK(std::abs(double(f.io.distortion) - d.io.distortion) < 0.1 * d.distortion_sigma);
    CHECK(std::abs(double(f.distortion_sigma) / d.distortion_sigma - 1) < 0.02);
    CHECK(rotkit::FiniteGroup<double>::octahedral().distance(
              rotkit::orthonormalize<double>(Eigen::Matrix3d(f.estimate.rotation.as_matrix().cast<double>())), d.estimate.rotation) <
          0.01 * rotkit::kDegree);
  }
}

TEST_CASE("legoland's tolerances keep double's values and are within float's reach", "[legoland][float]") {
  using D = Tolerances<double>;
  using F = Tolerances<float>;
  CHECK(D::parallel_directions() == 1e-9);
  CHECK(D::at_infinity_relative() == 1e-12);
  CHECK(D::singular_relative() == 1e-12);
  CHECK(D::gauss_newton_step() == 1e-13);
  CHECK(D::finite_vanishing_point() == 1e-9);
  CHECK(D::vertical_line() == 1e-12);
  CHECK(D::circle_at_infinity2() == 1e-24);
  CHECK(D::central_difference_step() == 1e-6);
  // float: a step of a unit vector's size that float can represent, and no
  // threshold below a hundred of its ε
  CHECK(1.0f + F::gauss_newton_step() != 1.0f);
  for (const float t : {F::parallel_directions(), F::at_infinity_relative(), F::singular_relative(),
                        F::gauss_newton_step(), F::finite_vanishing_point(), F::vertical_line()}) {
    CHECK(t >= 100 * F::epsilon());
  }
  CHECK(F::central_difference_step() > 1e-4f);
}
