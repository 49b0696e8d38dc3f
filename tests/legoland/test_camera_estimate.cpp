// estimate_camera: the principal distance given, from the vanishing points,
// from a prior, fused, or assumed; its uncertainty in the rotation's
// covariance (by Monte Carlo); and the horizon (horizon.hpp).

#include <rotkit/constants.hpp>
#include <rotkit/groups.hpp>
#include <rotkit/legoland/camera_estimate.hpp>
#include <rotkit/legoland/horizon.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "support/catch.hpp"
#include "support/statistics.hpp"
#include "synthetic/scene.hpp"

using namespace rotkit::legoland;
using rotkit_test::median;
using rotkit::kDegree;
using rotkit::Rotationd;

namespace {

constexpr int kWidth = 640, kHeight = 480;
const Eigen::Vector2d kCentre((kWidth - 1) / 2.0, (kHeight - 1) / 2.0);

/// Segments along the three columns of r, seen with io: random 3D segments
/// in front of the camera, projected, clipped to the image, with endpoint
/// noise of σ px.
std::vector<Segment> segments_of(const Eigen::Matrix3d& r, const InteriorOrientation& io, std::mt19937_64& rng,
                                 int per_direction, double sigma, std::vector<int>* labels = nullptr) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::normal_distribution<double> noise(0, sigma);
  std::vector<Segment> out;
  auto project = [&](const Eigen::Vector3d& x) {
    return Eigen::Vector2d(io.principal_point.x() + io.principal_distance * x.x() / x.z(),
                           io.principal_point.y() + io.principal_distance * x.y() / x.z());
  };
  for (int k = 0; k < 3; ++k) {
    int made = 0;
    for (int attempt = 0; made < per_direction && attempt < 100 * per_direction; ++attempt) {
      const Eigen::Vector3d centre(6 * u(rng), 4 * u(rng), 10 + 4 * u(rng));
      const Eigen::Vector3d half = (1.5 + u(rng)) * r.col(k);
      const Eigen::Vector3d a = centre - half, b = centre + half;
      if (a.z() < 1 || b.z() < 1) continue;
      Eigen::Vector2d p = project(a), q = project(b);
      if (!rotkit_synthetic::scene_detail::clip(p, q, kWidth, kHeight) || (p - q).norm() < 30) continue;
      p += Eigen::Vector2d(noise(rng), noise(rng));
      q += Eigen::Vector2d(noise(rng), noise(rng));
      out.push_back({p, q});
      if (labels) labels->push_back(k + 1);
      ++made;
    }
  }
  return out;
}

/// The left error δ of an estimate against the truth, modulo the octahedral group.
Eigen::Vector3d left_error(const Rotationd& estimate, const Rotationd& truth) {
  const auto reduced = rotkit::FiniteGroup<double>::octahedral().reduce(estimate.inverse() * truth);
  const Rotationd aligned = estimate * reduced.rotation;  // truth · G, the closest to the estimate
  return (estimate * aligned.inverse()).as_rotation_vector();
}

}  // namespace

TEST_CASE("a given principal distance is used as is", "[legoland][camera_estimate]") {
  std::mt19937_64 rng(1);
  const InteriorOrientation io{kCentre, 700};
  const Eigen::Matrix3d r = rotkit_synthetic::random_rotation(rng).as_matrix();
  const std::vector<Segment> s = segments_of(r, io, rng, 12, 0.5);
  CameraPrior prior;
  prior.principal_distance = 700;
  prior.estimate_distortion = false;
  const CameraEstimate e = estimate_camera(s, ImageSize{kWidth, kHeight}, prior);
  REQUIRE(e.estimate.ok());
  CHECK(e.principal_distance_source == DistanceSource::given);
  CHECK(e.principal_distance_sigma == 0);
  CHECK(e.io.principal_distance == 700);
  CHECK(e.estimate.covariance == estimate_by_grouping(s, io).covariance);
  CHECK(e.io.principal_point == kCentre);
  CHECK_FALSE(e.principal_point_given);
  CHECK(e.distortion_source == DistortionSource::none);
  // κ from the lines of a pinhole: not significant, the same rotation, and
  // a covariance grown by κ's σ only
  prior.estimate_distortion = true;
  const CameraEstimate k = estimate_camera(s, ImageSize{kWidth, kHeight}, prior);
  REQUIRE(k.estimate.ok());
  CHECK(k.distortion_source == DistortionSource::estimated);
  CHECK_FALSE(k.distortion.significant);
  CHECK(k.io.distortion == 0);
  CHECK(k.distortion_sigma > 0);
  CHECK(k.estimate.rotation.as_matrix() == e.estimate.rotation.as_matrix());
  const Eigen::Matrix3d grown = k.estimate.covariance - e.estimate.covariance;
  CHECK(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(grown).eigenvalues().minCoeff() > -1e-15);
}

TEST_CASE("c from the vanishing points, with an honest sigma", "[legoland][camera_estimate]") {
  // With the noise model of these scenes (exactly Manhattan, 0.5 px
  // endpoints) σ_c is honest; the default model, which lets real buildings
  // deviate from orthogonality by σ_direction, claims a wider σ_c on them.
  GroupingOptions exact;
  exact.refinement.endpoint_sigma = 0.5;
  exact.refinement.model_sigma_deg = 0.02;
  exact.refinement.direction_sigma_deg = 0;
  const SelfCalibrationOptions calibration;
  const ManhattanEstimator grouping{Method::grouping, exact};
  std::mt19937_64 rng(2);
  std::vector<double> z, z_default, relative, relative_default;
  int from_vanishing_points = 0;
  const int scenes = 60;
  for (int n = 0; n < scenes; ++n) {
    const double c = std::uniform_real_distribution<double>(450, 1000)(rng);
    const InteriorOrientation io{kCentre, c};
    const Eigen::Matrix3d r = rotkit_synthetic::random_rotation(rng).as_matrix();
    const std::vector<Segment> s = segments_of(r, io, rng, 12, 0.5);
    const CameraEstimate e = estimate_camera_with(s, ImageSize{kWidth, kHeight}, CameraPrior(), grouping, calibration);
    const CameraEstimate d = estimate_camera(s, ImageSize{kWidth, kHeight});
    if (d.principal_distance_source == DistanceSource::vanishing_points) {
      z_default.push_back(std::abs(d.io.principal_distance - c) / d.principal_distance_sigma);
      relative_default.push_back(std::abs(d.io.principal_distance / c - 1));
    }
    if (e.principal_distance_source != DistanceSource::vanishing_points) continue;
    ++from_vanishing_points;
    REQUIRE(e.principal_distance_sigma > 0);
    z.push_back(std::abs(e.io.principal_distance - c) / e.principal_distance_sigma);
    relative.push_back(std::abs(e.io.principal_distance / c - 1));
  }
  INFO("median |z| " << median(z) << " (default model " << median(z_default) << "), median |dc|/c "
                     << median(relative) << " (default model " << median(relative_default) << ")");
  CHECK(from_vanishing_points >= scenes * 8 / 10);
  CHECK(median(relative) < 0.02);
  CHECK(median(relative_default) < 0.02);
  // |z| of a standard normal: median 0.67; an honest σ keeps it near that
  CHECK(median(z) > 0.4);
  CHECK(median(z) < 1.0);
  // the default model is conservative on exactly orthogonal scenes
  CHECK(median(z_default) < median(z));
}

TEST_CASE("a level camera: c from the two horizontal vanishing points, the vertical one at infinity",
          "[legoland][camera_estimate]") {
  std::mt19937_64 rng(3);
  for (const double yaw_deg : {25.0, 40.0, 60.0}) {
    // camera y down = the scene's vertical; the two horizontal directions
    // turned by the yaw about it: their vanishing points are finite, on the
    // row y0, and (v1 − x0)·(v2 − x0) = −c² (paper 4.1.2)
    const double yaw = yaw_deg * kDegree;
    Eigen::Matrix3d r;
    r << std::cos(yaw), 0, std::sin(yaw), 0, 1, 0, -std::sin(yaw), 0, std::cos(yaw);
    const InteriorOrientation io{kCentre, 620};
    const CameraEstimate e = estimate_camera(segments_of(r, io, rng, 15, 0.3), ImageSize{kWidth, kHeight});
    REQUIRE(e.estimate.ok());
    CHECK(e.principal_distance_source == DistanceSource::vanishing_points);
    CHECK(std::abs(e.io.principal_distance / 620 - 1) < 0.02);
    const Horizon h = horizon(e.estimate, e.io, kWidth, e.principal_distance_sigma);
    // level: the horizon is the row y0 = 239.5, within its 3σ band
    REQUIRE(h.sigma[0] > 0);
    REQUIRE(h.sigma[1] > 0);
    CHECK(std::abs(line_height(h.line, 0) - kCentre.y()) < 3 * h.sigma[0]);
    CHECK(std::abs(line_height(h.line, kWidth - 1) - kCentre.y()) < 3 * h.sigma[1]);
    CHECK(h.sigma[0] < 10);
  }
}

TEST_CASE("one finite vanishing point tells no c: the prior stands in, else an assumed c with a wide sigma",
          "[legoland][camera_estimate]") {
  std::mt19937_64 rng(4);
  // looking straight along one scene axis: the other two vanish at infinity
  const Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  const InteriorOrientation io{kCentre, 600};
  const std::vector<Segment> s = segments_of(r, io, rng, 15, 0.3);
  const CameraEstimate assumed = estimate_camera(s, ImageSize{kWidth, kHeight});
  CHECK(assumed.principal_distance_source == DistanceSource::assumed);
  CHECK(assumed.io.principal_distance == kInitialDistanceRatio * kWidth);
  CHECK(assumed.principal_distance_sigma == kAssumedDistanceRelativeSigma * kWidth);
  CameraPrior prior;
  prior.distance_prior = DistancePrior{610, 30};
  const CameraEstimate from_prior = estimate_camera(s, ImageSize{kWidth, kHeight}, prior);
  CHECK(from_prior.principal_distance_source == DistanceSource::exif);
  CHECK(from_prior.io.principal_distance == 610);
  CHECK(from_prior.principal_distance_sigma == 30);
}

TEST_CASE("a prior is fused with the vanishing points, one that disagrees does not win on fewer segments",
          "[legoland][camera_estimate]") {
  std::mt19937_64 rng(5);
  int fused = 0, rejected = 0;
  for (int n = 0; n < 10; ++n) {
    const InteriorOrientation io{kCentre, 700};
    const Eigen::Matrix3d r = rotkit_synthetic::random_rotation(rng).as_matrix();
    const std::vector<Segment> s = segments_of(r, io, rng, 12, 0.5);
    // the vanishing points' own c, as estimate_camera computes it (from
    // the larger image side, default options)
    InteriorOrientation start{kCentre, kInitialDistanceRatio * kWidth};
    PrincipalDistanceEstimate vp;
    estimate_with_principal_distance(
        s, start, ManhattanEstimator{},
        vp);
    if (!vp.estimated) continue;
    // inverse-variance fusion of independent estimates: tighter than
    // either, between the two
    auto fuse = [&](double c, double sigma) {
      const double wv = 1 / (vp.sigma * vp.sigma), wp = 1 / (sigma * sigma);
      return DistancePrior{(wv * vp.value + wp * c) / (wv + wp), std::sqrt(1 / (wv + wp))};
    };
    // without a prior, the assumed c (the larger side, σ 30 %) is a weak one
    const CameraEstimate alone = estimate_camera(s, ImageSize{kWidth, kHeight});
    if (alone.principal_distance_source != DistanceSource::vanishing_points) continue;
    const DistancePrior weak = fuse(kInitialDistanceRatio * kWidth, kAssumedDistanceRelativeSigma * kWidth);
    CHECK(std::abs(alone.io.principal_distance - weak.value) < 1e-9);
    CHECK(std::abs(alone.principal_distance_sigma - weak.sigma) < 1e-9);
    CHECK(alone.principal_distance_sigma < vp.sigma);
    CameraPrior good;
    good.distance_prior = DistancePrior{710, 35};
    const CameraEstimate both = estimate_camera(s, ImageSize{kWidth, kHeight}, good);
    INFO("the vanishing points' c " << vp.value << " ± " << vp.sigma << "; with the prior " << both.io.principal_distance
                                    << " ± " << both.principal_distance_sigma << " (" << both.principal_distance_note << ")");
    if (both.principal_distance_source == DistanceSource::exif_and_vanishing_points) {
      ++fused;
      const DistancePrior expected = fuse(710, 35);
      CHECK(both.principal_distance_sigma < std::min(vp.sigma, 35.0));
      CHECK(both.io.principal_distance >= std::min(vp.value, 710.0) - 1e-9);
      CHECK(both.io.principal_distance <= std::max(vp.value, 710.0) + 1e-9);
      CHECK(std::abs(both.io.principal_distance - expected.value) < 1e-9);
      CHECK(std::abs(both.principal_distance_sigma - expected.sigma) < 1e-9);
    }
    CameraPrior wrong;
    wrong.distance_prior = DistancePrior{1400, 70};  // twice the truth, "σ 5 %"
    const CameraEstimate against = estimate_camera(s, ImageSize{kWidth, kHeight}, wrong);
    if (against.principal_distance_source == DistanceSource::vanishing_points) {
      ++rejected;
      CHECK(std::abs(against.io.principal_distance / 700 - 1) < 0.05);
    }
  }
  CHECK(fused >= 8);
  CHECK(rejected >= 8);
}

TEST_CASE("with c free the rotation's covariance is true (Monte Carlo)", "[legoland][camera_estimate][slow]") {
  // Scenes estimated without c: the NEES of the rotation against its
  // covariance with c's uncertainty included is χ²(3) (median 2.37). (On
  // these scenes c's share is small: the median NEES without it, as if c
  // were exact, is within 1 % of it.)
  std::mt19937_64 rng(6);
  std::vector<double> with_c, without_c;
  // the noise model of these scenes: exactly Manhattan, 0.7 px endpoints
  GroupingOptions exact;
  exact.refinement.endpoint_sigma = 0.7;
  exact.refinement.model_sigma_deg = 0.02;
  exact.refinement.direction_sigma_deg = 0;
  const ManhattanEstimator grouping{Method::grouping, exact};
  for (int n = 0; n < 120; ++n) {
    const InteriorOrientation io{kCentre, std::uniform_real_distribution<double>(500, 900)(rng)};
    const Rotationd truth = rotkit_synthetic::random_rotation(rng);
    const std::vector<Segment> s = segments_of(truth.as_matrix(), io, rng, 10, 0.7);
    const SelfCalibrationOptions calibration;
    const CameraEstimate e = estimate_camera_with(s, ImageSize{kWidth, kHeight}, CameraPrior(), grouping, calibration);
    if (!e.estimate.ok() || e.principal_distance_source != DistanceSource::vanishing_points) continue;
    const Eigen::Vector3d d = left_error(e.estimate.rotation, truth);
    with_c.push_back(d.dot(e.estimate.covariance.ldlt().solve(d)));
    const ManhattanEstimate fixed = grouping(s, e.io);  // the same c, taken as exact
    if (fixed.ok()) without_c.push_back(d.dot(fixed.covariance.ldlt().solve(d)));
  }
  REQUIRE(with_c.size() >= 80);
  // χ²(3): median 2.37
  INFO("median NEES with c's uncertainty " << median(with_c) << ", without " << median(without_c));
  CHECK(median(with_c) > 1.2);
  CHECK(median(with_c) < 4.0);
}

TEST_CASE("one camera, many images: the joint c is the robust weighted mean, its sigma shrinks as 1/sqrt(n)",
          "[legoland][camera_estimate]") {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0, 1);
  const double truth = 675;
  std::vector<DistancePrior> estimates;
  for (int n = 0; n < 40; ++n) estimates.push_back({truth + 20 * noise(rng), 20});
  const JointDistance all = joint_principal_distance(estimates);
  CHECK(all.used == 40);
  CHECK(std::abs(all.value - truth) < 3 * 20 / std::sqrt(40.0));
  CHECK(std::abs(all.sigma - 20 / std::sqrt(40.0)) < 0.3 * 20 / std::sqrt(40.0));
  // wrong estimates (a c that fell into another optimum) are left out
  std::vector<DistancePrior> with_outliers = estimates;
  for (int n = 0; n < 6; ++n) with_outliers.push_back({1.6 * truth, 15});
  const JointDistance robust = joint_principal_distance(with_outliers);
  CHECK(robust.used == 40);
  CHECK(std::abs(robust.value - all.value) < 1e-9);
  // estimates that scatter twice as much as their σ says: the σ of the mean says so
  std::vector<DistancePrior> optimistic;
  for (const DistancePrior& e : estimates) optimistic.push_back({truth + 2 * (e.value - truth), 20});
  const JointDistance scaled = joint_principal_distance(optimistic);
  CHECK(scaled.sigma > 1.3 * all.sigma);
  CHECK_THROWS_AS(joint_principal_distance({}), rotkit::invalid_input);
  CHECK_THROWS_AS(joint_principal_distance({{600, 0}}), rotkit::invalid_input);
}

TEST_CASE("a given principal distance known to a sigma: its uncertainty enters the covariance",
          "[legoland][camera_estimate]") {
  std::mt19937_64 rng(8);
  const InteriorOrientation io{kCentre, 650};
  const std::vector<Segment> s = segments_of(rotkit_synthetic::random_rotation(rng).as_matrix(), io, rng, 12, 0.5);
  CameraPrior exact;
  exact.principal_distance = 650;
  CameraPrior known = exact;
  known.principal_distance_sigma = 20;
  const CameraEstimate a = estimate_camera(s, ImageSize{kWidth, kHeight}, exact);
  const CameraEstimate b = estimate_camera(s, ImageSize{kWidth, kHeight}, known);
  REQUIRE(a.estimate.ok());
  REQUIRE(b.estimate.ok());
  CHECK(b.principal_distance_source == DistanceSource::given);
  CHECK(b.principal_distance_sigma == 20);
  CHECK(b.estimate.rotation.angle_to(a.estimate.rotation) == 0);
  CHECK(b.estimate.covariance.trace() > a.estimate.covariance.trace());
  known.principal_distance_sigma = -1;
  CHECK_THROWS_AS(estimate_camera(s, ImageSize{kWidth, kHeight}, known), rotkit::invalid_input);
}
