// The tracker (tracker.hpp) and the gravity prior (gravity.hpp) on synthetic
// sequences of one fixed world seen by a turning camera (synthetic/
// sequence.hpp: exact truth per frame): the first frame's columns kept,
// frames without a building predicted and their covariance honest, a sudden
// turn reacquired, a gyroscope and gravity fused, bad input refused.

#include <rotkit/errors.hpp>
#include <rotkit/legoland/camera_estimate.hpp>
#include <rotkit/legoland/grouping.hpp>
#include <rotkit/legoland/gravity.hpp>
#include <rotkit/legoland/tracker.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "support/catch.hpp"
#include "synthetic/scene.hpp"
#include "synthetic/sequence.hpp"

using namespace rotkit::legoland;
using rotkit::kDegree;
using rotkit::Rotationd;

namespace {

/// The noise model of exact synthetic data (endpoint σ 0.5 px, no model
/// error, exactly orthogonal), as the synthetic protocols use it.
ManhattanEstimator synthetic_estimator() {
  ManhattanEstimator e;
  RefinementOptions& r = e.grouping.refinement;
  r.endpoint_sigma = 0.5;
  r.model_sigma_deg = 0;
  r.direction_sigma_deg = 0;
  r.covariance_scale = 1;
  return e;
}

TrackerOptions synthetic_tracker() {
  TrackerOptions o;
  o.estimator = synthetic_estimator();
  return o;
}

/// The left error (rad) of an estimate against a truth, and its NEES.
double tracker_nees(const Rotationd& truth, const Rotationd& estimate, const Eigen::Matrix3d& covariance) {
  const Eigen::Vector3d d = (truth * estimate.inverse()).as_rotation_vector();
  return d.dot(covariance.ldlt().solve(d));
}

double sequence_median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

/// The fraction of NEES values beyond χ²₃'s 99.9 % quantile: a few in a
/// sequence's correlated frames, never many.
double beyond_quantile(const std::vector<double>& nees) {
  const auto n = std::count_if(nees.begin(), nees.end(), [](double x) { return !(x < 16.27); });
  return nees.empty() ? 1.0 : double(n) / double(nees.size());
}

/// One sequence tracked: per frame the status, the error (degrees) against
/// the truth in the first frame's columns (no modulo: a relabelling is an
/// error of 90° or more) and the NEES.
struct TrackedRun {
  std::vector<TrackStatus> status;
  std::vector<double> error_deg, nees, single_error_deg;
};

TrackedRun run_tracker(const rotkit_synthetic::Sequence& seq, const TrackerOptions& options,
                       const std::vector<FramePrior>& priors = {}) {
  Tracker tracker(options);
  TrackedRun run;
  Rotationd columns;
  bool started = false;
  for (std::size_t t = 0; t < seq.frames.size(); ++t) {
    const rotkit_synthetic::SequenceFrame& f = seq.frames[t];
    const TrackedEstimate e = tracker.track(f.segments, seq.io, t < priors.size() ? priors[t] : FramePrior());
    run.status.push_back(e.status);
    if (!started && e.has_rotation()) {
      columns = rotkit_synthetic::columns_of(e.rotation, f.rotation);
      started = true;
    }
    const Rotationd truth = f.rotation * columns;
    run.error_deg.push_back(started ? truth.angle_to(e.rotation) / kDegree : 180.0);
    run.nees.push_back(started ? tracker_nees(truth, e.rotation, e.covariance) : 0.0);
    if (!f.empty) {
      const ManhattanEstimate single = estimate_by_grouping(f.segments, seq.io, options.estimator.grouping);
      run.single_error_deg.push_back(single.ok() ? rotkit_synthetic::frame_error_deg(single.rotation, f.rotation) : 180.0);
    }
  }
  return run;
}

}  // namespace

TEST_CASE("Tracker: a smooth turn is tracked in every frame with the first frame's columns, more precisely than each frame alone, with an honest covariance") {
  std::vector<double> errors, singles, nees;
  int not_tracked = 0, beyond_half = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    std::mt19937_64 rng(seed);
    const rotkit_synthetic::Sequence seq = rotkit_synthetic::make_sequence(rng);
    const TrackedRun run = run_tracker(seq, synthetic_tracker());
    INFO("seed " << seed);
    CHECK(run.status.front() == TrackStatus::reacquired);
    for (std::size_t t = 1; t < run.status.size(); ++t) {
      INFO("frame " << t);
      // a frame whose own estimate contradicts the track is held: predicted
      CHECK((run.status[t] == TrackStatus::tracked || run.status[t] == TrackStatus::predicted));
      not_tracked += run.status[t] == TrackStatus::tracked ? 0 : 1;
      CHECK(run.error_deg[t] < 1.0);
      beyond_half += run.error_deg[t] < 0.5 ? 0 : 1;
    }
    errors.insert(errors.end(), run.error_deg.begin(), run.error_deg.end());
    singles.insert(singles.end(), run.single_error_deg.begin(), run.single_error_deg.end());
    nees.insert(nees.end(), run.nees.begin(), run.nees.end());
  }
  // measured (GCC): every frame tracked and within 0.5°, median 0.081°
  // against 0.103° for each frame alone, NEES 2.2; clang's rounding holds
  // three of the 290 frames (a frame's wrong optimum), one beyond 0.5°
  CHECK(not_tracked <= 6);
  CHECK(beyond_half <= 3);
  CHECK(sequence_median(errors) < 0.9 * sequence_median(singles));
  CHECK(sequence_median(nees) > 1.2);
  CHECK(sequence_median(nees) < 3.5);
}

TEST_CASE("Tracker: frames without a building are predicted, their covariance covering the error, and the track goes on in the same columns") {
  rotkit_synthetic::SequenceOptions o;
  o.empty_frames = {10, 11, 12, 13};
  std::vector<double> all_nees;
  for (std::uint64_t seed = 11; seed <= 15; ++seed) {
    std::mt19937_64 rng(seed);
    const rotkit_synthetic::Sequence seq = rotkit_synthetic::make_sequence(rng, o);
    const TrackedRun run = run_tracker(seq, synthetic_tracker());
    INFO("seed " << seed);
    for (std::size_t t = 1; t < run.status.size(); ++t) {
      INFO("frame " << t);
      const bool empty = seq.frames[t].empty;
      if (empty) CHECK(run.status[t] == TrackStatus::predicted);
      CHECK((run.status[t] == TrackStatus::tracked || run.status[t] == TrackStatus::predicted));
      all_nees.push_back(run.nees[t]);
      CHECK(run.error_deg[t] < 1.0);
    }
  }
  // χ²₃'s 99.9 % quantile: measured 0 (GCC) and 1 (clang) of 145 frames beyond
  CHECK(beyond_quantile(all_nees) <= 0.02);
}

TEST_CASE("Tracker: more than max_predicted frames without structure are lost, and the next building is tracked again in the first frame's columns") {
  rotkit_synthetic::SequenceOptions o;
  o.frames = 16;
  o.empty_frames = {5, 6, 7, 8, 9};
  TrackerOptions options = synthetic_tracker();
  options.max_predicted = 2;
  std::mt19937_64 rng(21);
  const rotkit_synthetic::Sequence seq = rotkit_synthetic::make_sequence(rng, o);
  const TrackedRun run = run_tracker(seq, options);
  CHECK(run.status[5] == TrackStatus::predicted);
  CHECK(run.status[6] == TrackStatus::predicted);
  CHECK(run.status[7] == TrackStatus::lost);
  CHECK(run.status[9] == TrackStatus::lost);
  for (std::size_t t = 10; t < run.status.size(); ++t) {
    INFO("frame " << t);
    CHECK((run.status[t] == TrackStatus::tracked || run.status[t] == TrackStatus::reacquired));
    CHECK(run.error_deg[t] < 0.5);
  }
}

TEST_CASE("Tracker: a sudden turn that the prediction cannot explain reacquires when the next frame confirms it, the columns kept") {
  rotkit_synthetic::SequenceOptions o;
  o.frames = 20;
  o.jump_frame = 10;
  o.jump_deg = 15;
  for (std::uint64_t seed = 31; seed <= 35; ++seed) {
    std::mt19937_64 rng(seed);
    const rotkit_synthetic::Sequence seq = rotkit_synthetic::make_sequence(rng, o);
    const TrackedRun run = run_tracker(seq, synthetic_tracker());
    INFO("seed " << seed);
    // the first frame after the turn is held (predicted: one frame does
    // not outweigh the track), the second confirms it
    CHECK(run.status[10] == TrackStatus::predicted);
    CHECK(run.status[11] == TrackStatus::reacquired);
    for (std::size_t t = 1; t < run.status.size(); ++t) {
      INFO("frame " << t);
      if (t != 10 && t != 11) CHECK(run.status[t] == TrackStatus::tracked);
      if (t != 10) CHECK(run.error_deg[t] < 0.5);
    }
  }
}

TEST_CASE("Tracker: a gyroscope with bias and noise carries the track through frames without lines, better than the gyroscope alone, its NEES honest") {
  rotkit_synthetic::SequenceOptions o;
  o.empty_frames = {8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19};
  const double noise_deg = 0.02, bias_deg = 0.01;  // per frame, per axis
  double fused_worst = 0, gyro_worst = 0, lines_worst = 0;
  std::vector<double> gap_nees, all_nees;
  for (std::uint64_t seed = 41; seed <= 45; ++seed) {
    std::mt19937_64 rng(seed);
    const rotkit_synthetic::Sequence seq = rotkit_synthetic::make_sequence(rng, o);
    std::normal_distribution<double> g(0, noise_deg * kDegree);
    const Eigen::Vector3d bias = bias_deg * kDegree * rotkit_synthetic::draw<3>(g, rng).normalized();
    std::vector<FramePrior> priors(seq.frames.size());
    Rotationd dead_reckoning = seq.frames[0].rotation;
    std::vector<double> gyro_error{0};
    for (std::size_t t = 1; t < seq.frames.size(); ++t) {
      // the body rotation R_{t−1} R_tᵀ, seen with bias and noise
      const Rotationd body = seq.frames[t - 1].rotation * seq.frames[t].rotation.inverse();
      const Rotationd measured =
          Rotationd::from_rotation_vector(bias + rotkit_synthetic::draw<3>(g, rng)) * body;
      priors[t].gyro = measured;
      const double sigma = std::hypot(noise_deg, bias_deg) * kDegree;
      priors[t].gyro_covariance = sigma * sigma * Eigen::Matrix3d::Identity();
      dead_reckoning = measured.inverse() * dead_reckoning;
      gyro_error.push_back(dead_reckoning.angle_to(seq.frames[t].rotation) / kDegree);
    }
    TrackerOptions options = synthetic_tracker();
    const TrackedRun fused = run_tracker(seq, options, priors);
    const TrackedRun lines = run_tracker(seq, options);
    INFO("seed " << seed);
    for (std::size_t t = 1; t < seq.frames.size(); ++t) {
      INFO("frame " << t);
      // a frame whose own estimate is rejected is predicted too (seeds 43, 44: one each)
      if (seq.frames[t].empty) CHECK(fused.status[t] == TrackStatus::predicted);
      CHECK((fused.status[t] == TrackStatus::tracked || fused.status[t] == TrackStatus::predicted));
      all_nees.push_back(fused.nees[t]);
      fused_worst = std::max(fused_worst, fused.error_deg[t]);
      gyro_worst = std::max(gyro_worst, gyro_error[t]);
      if (seq.frames[t].empty) {
        lines_worst = std::max(lines_worst, lines.error_deg[t]);
        gap_nees.push_back(fused.nees[t]);
      }
    }
  }
  // A constant bias accumulates over the gap as n b, faster than the white
  // noise √n σ the filter takes the gyro's covariance for: the gap's NEES
  // runs above 3 (median 4.1 with clang), and its tail is checked.
  CHECK(beyond_quantile(all_nees) <= 0.03);
  CHECK(beyond_quantile(gap_nees) <= 0.05);
  CHECK(fused_worst < gyro_worst);
  CHECK(fused_worst < lines_worst);
}

TEST_CASE("fuse_gravity: at 1 degree the vertical's error is that of both sources fused, the other columns follow, a contradicting gravity is not used") {
  ManhattanEstimator estimator = synthetic_estimator();
  rotkit_synthetic::SceneOptions so;
  so.segments_per_direction = 4;
  so.background_segments = 10;
  estimator.grouping.refinement.endpoint_sigma = so.endpoint_sigma;
  std::mt19937_64 rng(51);
  std::normal_distribution<double> g(0, 1.0 * kDegree);
  double lines2 = 0, gravity2 = 0, fused2 = 0, expected2 = 0;
  int used = 0, applied = 0;
  for (int n = 0; n < 200; ++n) {
    const rotkit_synthetic::Scene s = rotkit_synthetic::make_scene(rng, so);
    const Eigen::Vector3d up = s.rotation.as_matrix().col(1);
    const Eigen::Vector3d tangent = up.unitOrthogonal(), other = up.cross(tangent);
    const Eigen::Vector2d e = rotkit_synthetic::draw<2>(g, rng);
    const Gravity gravity{-(Rotationd::from_rotation_vector(e.x() * tangent + e.y() * other) * up), 1.0};
    ManhattanEstimate m = estimator(s.segments, s.io);
    if (!m.ok()) continue;
    Rotationd r = m.rotation;
    Eigen::Matrix3d c = m.covariance;
    const GravityFit fit = fuse_gravity(r, c, gravity);
    ++used;
    if (!fit.applied) continue;
    ++applied;
    const Eigen::Vector3d before = m.rotation.as_matrix().col(fit.column), after = r.as_matrix().col(fit.column);
    auto angle2 = [&](const Eigen::Vector3d& a) {
      const double x = std::atan2(a.cross(up).norm(), std::abs(a.dot(up)));
      return x * x;
    };
    lines2 += angle2(before);
    gravity2 += angle2(gravity.direction.normalized());
    fused2 += angle2(after);
    // the fused variance of the vertical (both tangent axes): c's share of it
    const Eigen::Matrix3d cross = rotkit::skew(Eigen::Vector3d(after));
    expected2 += (cross * c * cross.transpose()).trace();
    // the rotation stays a rotation, and its covariance shrinks
    CHECK(c.determinant() < m.covariance.determinant());
    CHECK(c.allFinite());
  }
  REQUIRE(used > 150);
  CHECK(applied >= used - 2);
  CHECK(fused2 < lines2);
  CHECK(fused2 < gravity2);
  CHECK(fused2 < 1.5 * expected2);
  CHECK(fused2 > 0.5 * expected2);

  // gravity 30° off the vertical: rejected, nothing changes
  std::mt19937_64 rng2(52);
  const rotkit_synthetic::Scene s = rotkit_synthetic::make_scene(rng2);
  const ManhattanEstimate m = estimator(s.segments, s.io);
  REQUIRE(m.ok());
  Rotationd r = m.rotation;
  Eigen::Matrix3d c = m.covariance;
  const Eigen::Vector3d up = r.as_matrix().col(0);
  const Gravity wrong{Rotationd::from_axis_angle(up.unitOrthogonal(), 30 * kDegree) * up, 1.0};
  const GravityFit fit = fuse_gravity(r, c, wrong);
  CHECK_FALSE(fit.applied);
  CHECK(fit.column == 0);
  CHECK(fit.chi2 > kGravityChi2Quantile999);
  CHECK(std::abs(fit.angle_deg - 30) < 1e-9);
  CHECK(r.angle_to(m.rotation) == 0);
  CHECK(c == m.covariance);
}

TEST_CASE("Tracker: gravity at 1 degree in a sequence keeps the vertical within the fused expectation") {
  rotkit_synthetic::SequenceOptions o;
  double fused2 = 0, lines2 = 0;
  int frames = 0;
  std::vector<double> nees;
  for (std::uint64_t seed = 61; seed <= 65; ++seed) {
    std::mt19937_64 rng(seed);
    const rotkit_synthetic::Sequence seq = rotkit_synthetic::make_sequence(rng, o);
    std::normal_distribution<double> g(0, 1.0 * kDegree);
    std::vector<FramePrior> priors(seq.frames.size());
    for (std::size_t t = 0; t < seq.frames.size(); ++t) {
      const Eigen::Vector3d up = seq.frames[t].rotation.as_matrix().col(2);
      const Eigen::Vector3d tangent = up.unitOrthogonal(), other = up.cross(tangent);
      const Eigen::Vector2d e = rotkit_synthetic::draw<2>(g, rng);
      priors[t].gravity = Gravity{Rotationd::from_rotation_vector(e.x() * tangent + e.y() * other) * up, 1.0};
    }
    const TrackedRun fused = run_tracker(seq, synthetic_tracker(), priors);
    const TrackedRun lines = run_tracker(seq, synthetic_tracker());
    for (std::size_t t = 1; t < seq.frames.size(); ++t) {
      INFO("seed " << seed << " frame " << t);
      CHECK(fused.status[t] == TrackStatus::tracked);
      nees.push_back(fused.nees[t]);
      fused2 += fused.error_deg[t] * fused.error_deg[t];
      lines2 += lines.error_deg[t] * lines.error_deg[t];
      ++frames;
    }
  }
  CHECK(frames > 100);
  CHECK(fused2 < lines2);
  // measured: 3 of 145 frames beyond (the frames' errors are correlated:
  // the same edges in every frame, which the filter takes as independent)
  CHECK(beyond_quantile(nees) <= 0.03);
  CHECK(sequence_median(nees) > 1.0);
  CHECK(sequence_median(nees) < 3.5);
}

TEST_CASE("Tracker: float tracks as double does") {
  rotkit_synthetic::SequenceOptions o;
  o.frames = 8;
  std::mt19937_64 rng(71);
  const rotkit_synthetic::Sequence seq = rotkit_synthetic::make_sequence(rng, o);
  Tracker d(synthetic_tracker());
  BasicTracker<float> f(synthetic_tracker());
  const BasicInteriorOrientation<float> io{seq.io.principal_point.cast<float>(), float(seq.io.principal_distance)};
  for (const rotkit_synthetic::SequenceFrame& frame : seq.frames) {
    std::vector<BasicSegment<float>> segments;
    for (const Segment& s : frame.segments) segments.push_back({s.start.cast<float>(), s.end.cast<float>()});
    const TrackedEstimate ed = d.track(frame.segments, seq.io);
    const BasicTrackedEstimate<float> ef = f.track(segments, io);
    CHECK(ef.status == ed.status);
    CHECK(ed.rotation.angle_to(ef.rotation.cast<double>()) < 0.01 * kDegree);
  }
}

TEST_CASE("Tracker: bad priors and options are refused with their reasons, and the track goes on as before") {
  std::mt19937_64 rng(81);
  rotkit_synthetic::SequenceOptions o;
  o.frames = 3;
  const rotkit_synthetic::Sequence seq = rotkit_synthetic::make_sequence(rng, o);
  Tracker tracker(synthetic_tracker());
  const TrackedEstimate first = tracker.track(seq.frames[0].segments, seq.io);
  REQUIRE(first.status == TrackStatus::reacquired);
  FramePrior bad_gyro;
  bad_gyro.gyro = Rotationd::identity();
  bad_gyro.gyro_covariance(0, 1) = 1;  // not symmetric
  CHECK_THROWS_WITH(tracker.track(seq.frames[1].segments, seq.io, bad_gyro),
                    Catch::Contains("gyro covariance must be finite, symmetric"));
  bad_gyro.gyro_covariance.setConstant(std::nan(""));
  CHECK_THROWS_AS(tracker.track(seq.frames[1].segments, seq.io, bad_gyro), rotkit::invalid_input);
  FramePrior bad_gravity;
  bad_gravity.gravity = Gravity{Eigen::Vector3d::Zero(), 1.0};
  CHECK_THROWS_WITH(tracker.track(seq.frames[1].segments, seq.io, bad_gravity),
                    Catch::Contains("gravity direction must be a finite, non-zero vector"));
  bad_gravity.gravity = Gravity{Eigen::Vector3d::UnitY(), 0.0};
  CHECK_THROWS_WITH(tracker.track(seq.frames[1].segments, seq.io, bad_gravity), Catch::Contains("sigma_deg"));
  InteriorOrientation bad_io = seq.io;
  bad_io.principal_distance = -1;
  CHECK_THROWS_AS(tracker.track(seq.frames[1].segments, bad_io), rotkit::invalid_input);
  // none of them moved the track: frame 1 is still frame 1
  const TrackedEstimate second = tracker.track(seq.frames[1].segments, seq.io);
  CHECK(second.frame_index == 1);
  CHECK(second.status == TrackStatus::tracked);
  TrackerOptions bad = synthetic_tracker();
  bad.rate_noise_deg = -1;
  CHECK_THROWS_WITH(Tracker(bad), Catch::Contains("rate_noise_deg"));
  bad = synthetic_tracker();
  bad.max_predicted = -1;
  CHECK_THROWS_AS(Tracker(bad), rotkit::invalid_input);
  Rotationd r;
  Eigen::Matrix3d c = Eigen::Matrix3d::Identity();
  CHECK_THROWS_AS(fuse_gravity(r, c, Gravity{Eigen::Vector3d(std::nan(""), 0, 1), 1.0}), rotkit::invalid_input);
}

TEST_CASE("estimate_camera with CameraPrior::gravity: the vertical fused, the vanishing points moved with it, a bad vector refused") {
  rotkit_synthetic::SceneOptions so;
  so.segments_per_direction = 4;
  so.background_segments = 10;
  std::mt19937_64 rng(91);
  const rotkit_synthetic::Scene s = rotkit_synthetic::make_scene(rng, so);
  CameraPrior prior;
  prior.principal_point = s.io.principal_point;
  prior.principal_distance = s.io.principal_distance;
  prior.estimate_distortion = false;
  const CameraEstimate lines = estimate_camera(s.segments, ImageSize{640, 480}, prior);
  REQUIRE(lines.estimate.ok());
  CHECK_FALSE(lines.gravity);
  const Eigen::Vector3d up = s.rotation.as_matrix().col(2);
  prior.gravity = Gravity{up, 0.2};
  const CameraEstimate fused = estimate_camera(s.segments, ImageSize{640, 480}, prior);
  REQUIRE(fused.gravity);
  CHECK(fused.gravity->applied);
  const int k = fused.gravity->column;
  auto vertical_error = [&](const ManhattanEstimate& e) {
    return std::acos(std::min(1.0, std::abs(Eigen::Vector3d(e.rotation.as_matrix().col(k)).dot(up))));
  };
  CHECK(vertical_error(fused.estimate) < vertical_error(lines.estimate));
  CHECK(vertical_error(fused.estimate) < 0.25 * kDegree);
  const auto vp = vanishing_points_of(fused.estimate.rotation, fused.io);
  for (int j = 0; j < 3; ++j) CHECK((vp[std::size_t(j)] - fused.estimate.vanishing_points[std::size_t(j)]).norm() < 1e-9);
  CHECK(fused.estimate.covariance.determinant() < lines.estimate.covariance.determinant());
  prior.gravity = Gravity{Eigen::Vector3d::Zero(), 1.0};
  CHECK_THROWS_WITH(estimate_camera(s.segments, ImageSize{640, 480}, prior), Catch::Contains("gravity direction"));
}
