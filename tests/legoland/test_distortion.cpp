// The division model of radial distortion (camera.hpp) and κ estimated from
// the lines jointly with the frame (distortion.hpp): the model's maps and
// Jacobians, segments and covariances carried through it, scenes seen
// through lenses of known κ (exact truth), pinhole scenes that must stay
// pinhole, and clutter that must not make a κ.

#include <rotkit/errors.hpp>
#include <rotkit/legoland/camera_estimate.hpp>
#include <rotkit/legoland/distortion.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "support/catch.hpp"
#include "support/matchers.hpp"
#include "synthetic/draws.hpp"
#include "synthetic/scene.hpp"

using namespace rotkit::legoland;
using rotkit::Vector2;
using rotkit_test::IsMatrixNear;

namespace {

constexpr int kLensWidth = 640, kLensHeight = 480;

template <typename S>
BasicInteriorOrientation<S> lens_io(double kappa) {
  BasicInteriorOrientation<S> io{Vector2<S>(S(322.5), S(236.25)), S(700), S(kappa), S(400)};
  return io;
}

/// A scene through a lens of κ, with per_direction segments per direction
/// before the lens cuts them into pieces.
rotkit_synthetic::Scene lens_scene(std::mt19937_64& rng, double kappa, int per_direction = 25, double jitter_deg = 0) {
  rotkit_synthetic::SceneOptions o;
  o.distortion = kappa;
  o.segments_per_direction = per_direction;
  o.background_segments = 30;
  o.direction_jitter_deg = jitter_deg;
  return rotkit_synthetic::make_scene(rng, o);
}

CameraPrior known_camera_of(const rotkit_synthetic::Scene& s) {
  CameraPrior prior;
  prior.principal_point = s.io.principal_point;
  prior.principal_distance = s.io.principal_distance;
  return prior;
}

double median_of(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  return x[x.size() / 2];
}

}  // namespace

TEMPLATE_TEST_CASE("the division model: undistort and distort are inverse, exact at the principal point",
                   "[legoland][distortion]", float, double) {
  using S = TestType;
  const S tol = std::is_same<S, float>::value ? S(2e-3) : S(1e-9);
  for (const double kappa : {-0.3, -0.135, -0.034, -1e-8, 0.0, 1e-8, 0.05}) {
    const BasicInteriorOrientation<S> io = lens_io<S>(kappa);
    CHECK_THAT(undistort_point<S>(io.principal_point, io), IsMatrixNear(Vector2<S>(io.principal_point), S(0)));
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> x(0, kLensWidth - 1), y(0, kLensHeight - 1);
    for (int n = 0; n < 200; ++n) {
      const Vector2<S> p(S(x(rng)), S(y(rng)));
      const Vector2<S> u = undistort_point<S>(p, io);
      CHECK_THAT(distort_point<S>(u, io), IsMatrixNear(p, tol));
      // radial: the offset keeps its direction and scales by 1 / (1 + κ ρ²/r₀²)
      const Vector2<S> d = p - io.principal_point, e = u - io.principal_point;
      const S w = 1 + S(kappa) * d.squaredNorm() / (io.distortion_radius * io.distortion_radius);
      CHECK_THAT(e, IsMatrixNear(Vector2<S>(d / w), tol));
    }
  }
  // κ = 0: the identity, bit for bit
  const BasicInteriorOrientation<S> pinhole = lens_io<S>(0);
  const Vector2<S> p(S(17.25), S(400.5));
  CHECK(undistort_point<S>(p, pinhole) == p);
  CHECK(distort_point<S>(p, pinhole) == p);
}

TEST_CASE("barrel distortion pulls the picture in: undistorted offsets are longer", "[legoland][distortion]") {
  const InteriorOrientation io = lens_io<double>(-0.135);
  const Eigen::Vector2d corner(0, 0);
  const Eigen::Vector2d u = undistort_point(corner, io);
  CHECK((u - io.principal_point).norm() > (corner - io.principal_point).norm());
  // at the half-diagonal the offset grows by 1 / (1 + κ)
  const Eigen::Vector2d edge = io.principal_point + Eigen::Vector2d(400, 0);
  CHECK((undistort_point(edge, io) - io.principal_point).norm() == Approx(400 / (1 - 0.135)).epsilon(1e-12));
}

TEST_CASE("the undistortion's Jacobian is its derivative", "[legoland][distortion]") {
  const InteriorOrientation io = lens_io<double>(-0.2);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> x(0, kLensWidth - 1), y(0, kLensHeight - 1);
  for (int n = 0; n < 100; ++n) {
    const Eigen::Vector2d p(x(rng), y(rng));
    Eigen::Matrix2d j;
    detail::undistort_point_with_jacobian<double>(p, io, &j);
    Eigen::Matrix2d numeric;
    const double h = 1e-4;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector2d step = h * Eigen::Vector2d::Unit(k);
      numeric.col(k) = (undistort_point(Eigen::Vector2d(p + step), io) - undistort_point(Eigen::Vector2d(p - step), io)) / (2 * h);
    }
    CHECK_THAT(j, IsMatrixNear(numeric, 1e-7));
  }
}

TEST_CASE("a segment is undistorted by its endpoints, its covariance carried across it", "[legoland][distortion]") {
  const InteriorOrientation io = lens_io<double>(-0.135);
  Segment s{Eigen::Vector2d(40, 60), Eigen::Vector2d(200, 30), Eigen::Matrix2d{{0.04, 0.01}, {0.01, 0.09}}};
  const Segment u = undistort_segment(s, io);
  CHECK_THAT(u.start, IsMatrixNear(undistort_point(s.start, io), 0.0));
  CHECK_THAT(u.end, IsMatrixNear(undistort_point(s.end, io), 0.0));
  REQUIRE(u.covariance);
  // far from the centre barrel's undistortion stretches: the across variances grow
  CHECK((*u.covariance)(0, 0) > (*s.covariance)(0, 0));
  CHECK((*u.covariance)(1, 1) > (*s.covariance)(1, 1));
  CHECK((*u.covariance)(0, 1) == (*u.covariance)(1, 0));
  // Monte Carlo: endpoint displacements across the segment, mapped, measured across the mapped one
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g(0, 1);
  const Eigen::Matrix2d l = s.covariance->llt().matrixL();
  const Eigen::Vector2d t = (s.end - s.start).normalized(), nu(-t.y(), t.x());
  const Eigen::Vector2d t2 = (u.end - u.start).normalized(), nu2(-t2.y(), t2.x());
  Eigen::Matrix2d sample = Eigen::Matrix2d::Zero();
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d e = l * Eigen::Vector2d(g(rng), g(rng));
    const Eigen::Vector2d a = undistort_point(Eigen::Vector2d(s.start + e(0) * nu), io) - u.start;
    const Eigen::Vector2d b = undistort_point(Eigen::Vector2d(s.end + e(1) * nu), io) - u.end;
    const Eigen::Vector2d across(nu2.dot(a), nu2.dot(b));
    sample += across * across.transpose() / n;
  }
  CHECK_THAT(sample, IsMatrixNear(*u.covariance, 0.05 * u.covariance->norm()));
  // a pinhole: the segment itself
  const Segment same = undistort_segment(s, lens_io<double>(0));
  CHECK(same.start == s.start);
  CHECK(same.end == s.end);
  CHECK(*same.covariance == *s.covariance);
}

TEST_CASE("a pixel's direction and a segment's normal are those of the undistorted image", "[legoland][distortion]") {
  const InteriorOrientation io = lens_io<double>(-0.1);
  InteriorOrientation pinhole = io;
  pinhole.distortion = 0;
  const Eigen::Vector2d p(30, 450);
  CHECK_THAT(direction(p, io), IsMatrixNear(direction(Eigen::Vector2d(undistort_point(p, io)), pinhole), 1e-15));
  const Segment s{Eigen::Vector2d(10, 10), Eigen::Vector2d(600, 40)};
  CHECK_THAT(normal(s, io), IsMatrixNear(normal(undistort_segment(s, io), pinhole), 1e-15));
}

TEST_CASE("a bad distortion is refused with a clear error", "[legoland][distortion][errors]") {
  InteriorOrientation io = lens_io<double>(-1.5);
  CHECK_THROWS_AS(direction(Eigen::Vector2d(1, 1), io), rotkit::invalid_input);
  io = lens_io<double>(std::numeric_limits<double>::quiet_NaN());
  CHECK_THROWS_WITH(direction(Eigen::Vector2d(1, 1), io), Catch::Contains("distortion κ"));
  io = lens_io<double>(-0.1);
  io.distortion_radius = 0;
  CHECK_THROWS_WITH(direction(Eigen::Vector2d(1, 1), io), Catch::Contains("distortion radius"));
  // κ > 0 beyond its reach has no preimage
  const InteriorOrientation pincushion = lens_io<double>(0.5);
  CHECK_THROWS_WITH(distort_point(Eigen::Vector2d(2000, 2000), pincushion), Catch::Contains("no pixel"));
  CameraPrior prior;
  prior.distortion = 1.0;
  CHECK_THROWS_WITH(estimate_camera({}, ImageSize{kLensWidth, kLensHeight}, prior), Catch::Contains("|κ| < 1"));
  DistortionOptions bad;
  bad.max_distortion = 1.5;
  CHECK_THROWS_AS(bad.validate("test"), rotkit::invalid_input);
}

TEST_CASE("lenses of known kappa: kappa found with an honest sigma, the rotation as a pinhole's",
          "[legoland][distortion]") {
  for (const double kappa : {-0.3, -0.135, -0.034}) {
    std::mt19937_64 rng(std::uint64_t(100 + 1000 * -kappa));
    std::vector<double> z, errors, pinhole_errors;
    int applied = 0;
    const int scenes = 30;
    for (int n = 0; n < scenes; ++n) {
      const rotkit_synthetic::Scene s = lens_scene(rng, kappa);
      CameraPrior prior = known_camera_of(s);
      const CameraEstimate e = estimate_camera(s.segments, ImageSize{kLensWidth, kLensHeight}, prior);
      prior.estimate_distortion = false;
      const CameraEstimate p = estimate_camera(s.segments, ImageSize{kLensWidth, kLensHeight}, prior);
      REQUIRE(e.estimate.ok());
      CHECK(e.distortion_source == DistortionSource::estimated);
      CHECK(e.io.distortion_radius == Approx(400));
      if (e.distortion.significant) {
        ++applied;
        CHECK(e.io.distortion == e.distortion.value);
        z.push_back(std::abs(e.distortion.value - kappa) / e.distortion_sigma);
      }
      errors.push_back(rotkit_synthetic::error_deg(e.estimate, s));
      pinhole_errors.push_back(rotkit_synthetic::error_deg(p.estimate, s));
    }
    WARN("kappa " << kappa << ": applied in " << applied << " of " << scenes << ", median |error|/sigma "
                  << median_of(z) << ", median rotation error " << median_of(errors) << " deg (as a pinhole "
                  << median_of(pinhole_errors) << ")");
    // a lens that bends this much is found in nearly every scene
    CHECK(applied >= (kappa < -0.1 ? scenes : scenes * 2 / 3));
    // honest: the median |error|/σ of a normal error is 0.67
    CHECK(median_of(z) > 0.3);
    CHECK(median_of(z) < 1.2);
    // and the rotation is that of the undistorted scene: at most the pinhole's error
    CHECK(median_of(errors) < 0.5);
    CHECK(median_of(errors) <= median_of(pinhole_errors));
  }
}

TEST_CASE("a pinhole stays a pinhole: no kappa applied, the estimate unchanged", "[legoland][distortion]") {
  std::mt19937_64 rng(77);
  int applied = 0;
  const int scenes = 60;
  for (int n = 0; n < scenes; ++n) {
    // not quite Manhattan, as real buildings: the deviation must not become a κ
    const rotkit_synthetic::Scene s = lens_scene(rng, 0, 25, 0.3);
    CameraPrior prior = known_camera_of(s);
    const CameraEstimate e = estimate_camera(s.segments, ImageSize{kLensWidth, kLensHeight}, prior);
    prior.estimate_distortion = false;
    const CameraEstimate p = estimate_camera(s.segments, ImageSize{kLensWidth, kLensHeight}, prior);
    REQUIRE(e.estimate.ok());
    if (e.distortion.significant) {
      ++applied;
      continue;
    }
    CHECK(e.io.distortion == 0);
    CHECK(e.distortion.estimated);
    CHECK(e.distortion_sigma > 0);
    CHECK(std::abs(e.distortion.value) < 3 * e.distortion_sigma);
    CHECK(e.estimate.rotation.as_matrix() == p.estimate.rotation.as_matrix());
  }
  // at the 1 % level of the test, about one scene in a hundred
  CHECK(applied <= 3);
}

TEST_CASE("clutter does not make a kappa: short random segments around a small scene", "[legoland][distortion]") {
  std::mt19937_64 rng(41);
  rotkit_synthetic::SceneOptions o;
  o.segments_per_direction = 12;
  o.background_segments = 20;
  o.endpoint_sigma = 0.5;
  rotkit_synthetic::Scene s = rotkit_synthetic::make_scene(rng, o);
  std::uniform_real_distribution<double> x(0, kLensWidth - 1), y(0, kLensHeight - 1), len(3, 15), angle(0, 2 * rotkit::kPi);
  for (int i = 0; i < 8000; ++i) {
    const Eigen::Vector2d a(x(rng), y(rng));
    const double l = len(rng), t = angle(rng);
    s.segments.push_back({a, a + l * Eigen::Vector2d(std::cos(t), std::sin(t))});
  }
  const CameraEstimate e = estimate_camera(s.segments, ImageSize{kLensWidth, kLensHeight}, known_camera_of(s));
  REQUIRE(e.estimate.ok());
  CHECK_FALSE(e.distortion.significant);
  CHECK(e.io.distortion == 0);
  CHECK(rotkit_synthetic::error_deg(e.estimate, s) < 0.5);
}

TEST_CASE("a given kappa is used as is, and no kappa is estimated when told not to", "[legoland][distortion]") {
  std::mt19937_64 rng(8);
  const rotkit_synthetic::Scene s = lens_scene(rng, -0.135);
  CameraPrior prior = known_camera_of(s);
  prior.distortion = -0.135;
  const CameraEstimate given = estimate_camera(s.segments, ImageSize{kLensWidth, kLensHeight}, prior);
  CHECK(given.distortion_source == DistortionSource::given);
  CHECK(given.io.distortion == -0.135);
  CHECK(given.distortion_sigma == 0);
  CHECK(rotkit_synthetic::error_deg(given.estimate, s) < 0.5);
  prior.distortion.reset();
  prior.estimate_distortion = false;
  const CameraEstimate none = estimate_camera(s.segments, ImageSize{kLensWidth, kLensHeight}, prior);
  CHECK(none.distortion_source == DistortionSource::none);
  CHECK(none.io.distortion == 0);
  // the lens taken for a pinhole bends the rotation
  CHECK(rotkit_synthetic::error_deg(none.estimate, s) > rotkit_synthetic::error_deg(given.estimate, s));
}

TEST_CASE("kappa with the principal distance unknown: both found", "[legoland][distortion]") {
  std::mt19937_64 rng(21);
  std::vector<double> c_errors, kappa_errors;
  for (int n = 0; n < 10; ++n) {
    const rotkit_synthetic::Scene s = lens_scene(rng, -0.135);
    CameraPrior prior;
    prior.principal_point = s.io.principal_point;
    const CameraEstimate e = estimate_camera(s.segments, ImageSize{kLensWidth, kLensHeight}, prior);
    REQUIRE(e.estimate.ok());
    c_errors.push_back(std::abs(e.io.principal_distance / s.io.principal_distance - 1));
    kappa_errors.push_back(std::abs(e.io.distortion + 0.135));
  }
  WARN("median c error " << median_of(c_errors) << ", median kappa error " << median_of(kappa_errors));
  CHECK(median_of(c_errors) < 0.05);
  CHECK(median_of(kappa_errors) < 0.02);
}

TEST_CASE("the distortion estimate of an estimate without a rotation tells nothing", "[legoland][distortion]") {
  const InteriorOrientation io = lens_io<double>(0);
  const DistortionEstimate d = estimate_distortion(std::vector<Segment>{}, ManhattanEstimate{}, io, RefinementOptions{}, 0.0);
  CHECK_FALSE(d.estimated);
  CHECK_FALSE(d.significant);
  CHECK_FALSE(d.message.empty());
}
