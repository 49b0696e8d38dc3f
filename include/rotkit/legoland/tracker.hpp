#pragma once
// rotkit::legoland — a visual compass: the camera's rotation against a
// Manhattan frame, tracked through the images of a video (or any sequence of
// one scene), with its covariance, a gyroscope's increments and gravity when
// a device has them.
//
// The filter is an error-state Kalman filter on SO(3) (the left error δ of
// R = exp([δ]×) R̂, as every legoland covariance) with, by default, a
// constant-rate model: the state is the rotation R (scene → camera: its
// columns are the scene's directions in the camera frame) and the rate ω, the
// rotation vector from one frame to the next (R_k = exp([ω]×) R_{k−1}), with
// the 6×6 covariance of (δ, ε), ω = ω̂ + ε. Per frame:
//  1. Predict: R⁻ = exp([ω̂]×) R̂ (or, with a gyroscope increment G, Gᵀ R̂),
//     the covariance grown by the process noise (TrackerOptions).
//  2. Measure near the prediction, when it is precise (gate_sigmas × its σ
//     within the refinement's first grouping tolerance): the frame's
//     segments are classified and refined from R⁻ (the refinement of both
//     estimators, refinement.hpp), the
//     result checked against chance (false_alarms.hpp) and relabelled to
//     the one of its 24 octahedral relabellings nearest R⁻: the scene's
//     directions keep their labels. No full search is needed while this
//     works, which is most of the speed.
//  3. Gate: the measurement's difference ν from R⁻ is tested against both
//     covariances, χ² = νᵀ (P⁻ + C)⁻¹ ν ≤ gate_chi2 (3 dof). Passed, the
//     Kalman update fuses it: `tracked`. A frame's covariance C is not all
//     its own: the building's departure from orthogonality (σ_direction of
//     the noise model, RefinementOptions) is the same in every image of
//     it. The update takes the segments' share (the joint estimate's
//     σ̂0² N⁻¹, Refined::statistical_covariance) as the frame's own
//     noise, and the rest, C minus it, is reported in the covariance
//     without being averaged away; without it the filter, taking σ_direction
//     for noise, smoothed far more than the frames needed and lagged behind
//     a turning camera (the rendered demo: 0.10° median error against 0.05°).
//  4. Otherwise (a vague prediction, no structure found near it, or a frame
//     that contradicts it) the frame is estimated from scratch by the
//     single-image estimator. When that estimate (or one of its
//     alternatives, relabelled to R⁻) passes the gate, it is fused:
//     `tracked`. When it does not, one frame does not outweigh the track
//     (its own estimate may be wrong: a clutter line taken for an edge):
//     the frame is `predicted` and its estimate held; when the next frame's
//     estimate also rejects the prediction but agrees with the held one
//     (the same gate, the held one's covariance grown by the restart's rate
//     σ), the camera did turn: the filter restarts from it (relabelled to
//     R⁻, its own covariance, the rate unknown), `reacquired`. A frame
//     without any estimate is `predicted` (the prediction, its covariance
//     grown) and, after max_predicted such frames in a row, `lost`.
//  5. Gravity, when given, updates the vertical column (gravity.hpp), also
//     in frames without lines.
// The first frame with an estimate starts the track (`reacquired`): its
// rotation, reduced to the central cell of the octahedral group as every
// single-image estimate, fixes the columns that every later frame keeps.

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "rotkit/constants.hpp"
#include "rotkit/detail/checks.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/legoland/estimator.hpp"
#include "rotkit/legoland/gravity.hpp"
#include "rotkit/legoland/detail/noise_model.hpp"
#include "rotkit/legoland/detail/refinement.hpp"
#include "rotkit/legoland/detail/search.hpp"
#include "rotkit/rotation.hpp"

namespace rotkit {
namespace legoland {

/// What the tracker did with a frame.
enum class TrackStatus {
  tracked,     ///< the frame's estimate agreed with the prediction and was fused with it
  reacquired,  ///< the track (re)started from the frame's own estimate: the first frame, or the second of two that agree with each other and reject the prediction
  predicted,   ///< the frame told nothing (no structure), or rejected the prediction alone: the prediction, its covariance grown
  lost,        ///< no estimate yet, or more than max_predicted frames predicted in a row
};

inline const char* to_string(TrackStatus s) {
  switch (s) {
    case TrackStatus::tracked:
      return "tracked";
    case TrackStatus::reacquired:
      return "reacquired";
    case TrackStatus::predicted:
      return "predicted";
    case TrackStatus::lost:
      return "lost";
  }
  return "unknown";
}

/// The tracker's options. The process noise says how far the camera's
/// motion may depart from the model in one frame: with the constant-rate
/// model (the default) the rotation follows the last rate, which may change
/// by rate_noise_deg per frame; without it the rotation is a random walk of
/// process_noise_deg per frame (a camera that is still, or turns slowly).
struct TrackerOptions {
  /// The single-image estimator: the method of the searches from scratch
  /// (the first frame, reacquisition), and the noise model, refinement and
  /// minimum length of every frame's measurement.
  ManhattanEstimator estimator{};
  /// Per frame, per axis (degrees): the rotation's own random walk.
  double process_noise_deg = 0.02;
  /// The constant-rate model: the state carries the rate, and the
  /// prediction turns by it.
  bool constant_rate = true;
  /// Per frame, per axis (degrees per frame): how much the rate may change
  /// from one frame to the next (the camera's angular acceleration).
  double rate_noise_deg = 0.05;
  /// σ of the rate (degrees per frame, per axis) when the track starts or
  /// restarts: how fast the camera may be turning then.
  double initial_rate_sigma_deg = 1.0;
  /// The gate of a frame's estimate against the prediction: χ² of their
  /// difference in both covariances, 3 dof (16.27: the 99.9 % quantile).
  double gate_chi2 = 16.266;
  /// The frame is refined from the prediction when this many of the
  /// prediction's σ (its largest) lie within the refinement's first
  /// grouping tolerance (RefinementOptions::start_tolerance_deg, 1.5°):
  /// a vaguer prediction (after frames without lines, or at a restart)
  /// could lead the refinement to a clutter line's optimum, and the frame
  /// is searched from scratch.
  double gate_sigmas = 3.0;
  /// Frames in a row without an estimate (`predicted`) before the track is
  /// `lost`.
  int max_predicted = 15;

  void validate(const char* where) const {
    using rotkit::detail::require_option;
    estimator.validate(where);
    require_option(process_noise_deg >= 0 && std::isfinite(process_noise_deg), where,
                   "TrackerOptions::process_noise_deg", process_noise_deg, "finite and ≥ 0");
    require_option(rate_noise_deg >= 0 && std::isfinite(rate_noise_deg), where, "TrackerOptions::rate_noise_deg",
                   rate_noise_deg, "finite and ≥ 0");
    require_option(initial_rate_sigma_deg > 0 && std::isfinite(initial_rate_sigma_deg), where,
                   "TrackerOptions::initial_rate_sigma_deg", initial_rate_sigma_deg, "positive and finite");
    require_option(gate_chi2 > 0, where, "TrackerOptions::gate_chi2", gate_chi2, "positive");
    require_option(gate_sigmas > 0 && std::isfinite(gate_sigmas), where, "TrackerOptions::gate_sigmas", gate_sigmas,
                   "positive and finite");
    require_option(max_predicted >= 0, where, "TrackerOptions::max_predicted", max_predicted, "≥ 0");
  }
};

/// What a device tells of a frame besides its image.
///
/// `gyro`: the camera's rotation since the last frame as a gyroscope
/// integrates it, the orientation of this frame's camera in the previous
/// one's frame (exp([ω Δt]×) for a constant rate ω in the camera frame: x
/// right, y down, z forward), so that R_k = gyroᵀ R_{k−1}; with
/// `gyro_covariance` the covariance of its rotation vector's error (rad²),
/// which should include the gyroscope's bias over a frame. With a gyro the
/// prediction uses it instead of the rate, and its covariance instead of
/// the process noise.
///
/// `gravity`: the accelerometer's gravity direction in the camera frame
/// with its σ (gravity.hpp).
template <typename S = double>
struct BasicFramePrior {
  std::optional<Rotation<S>> gyro;
  Matrix3<S> gyro_covariance = Matrix3<S>::Zero();
  std::optional<BasicGravity<S>> gravity;
};
using FramePrior = BasicFramePrior<double>;

/// The tracker's answer for one frame.
template <typename S = double>
struct BasicTrackedEstimate {
  TrackStatus status = TrackStatus::lost;
  /// The camera's rotation against the first frame's Manhattan frame (its
  /// columns: that frame's scene directions, in this camera's frame), and
  /// the covariance of its left error. NaN covariance before the first
  /// estimate.
  Rotation<S> rotation;
  Matrix3<S> covariance = Matrix3<S>::Constant(std::numeric_limits<S>::quiet_NaN());
  /// The rate (rotation vector per frame, R_k = exp([rate]×) R_{k−1}), 0
  /// without the constant-rate model.
  Vector3<S> rate = Vector3<S>::Zero();
  /// The frame's own estimate, from its segments alone (near the
  /// prediction, or from scratch): its rotation is reduced to the central
  /// cell and its labels number that rotation's columns, as every
  /// single-image estimate's.
  BasicManhattanEstimate<S> frame;
  /// Per input segment: 0 background, k = 1..3 for column k of `rotation`
  /// (the frame's labels in the track's columns).
  std::vector<int> labels;
  /// χ² (3 dof) of the frame's estimate against the prediction; NaN when
  /// there was no prediction or no estimate.
  S chi2 = std::numeric_limits<S>::quiet_NaN();
  /// What the gravity prior did, when one was given.
  std::optional<BasicGravityFit<S>> gravity;
  int frame_index = 0;      ///< 0 for the first frame tracked
  int predicted_in_a_row = 0;
  std::string message;

  /// tracked, reacquired or predicted: `rotation` is an estimate.
  bool has_rotation() const { return status != TrackStatus::lost; }
};
using TrackedEstimate = BasicTrackedEstimate<double>;

namespace detail {

/// Labels of an estimate with rotation `from` renumbered to the columns of
/// `to`, one of from's 24 relabellings (column j of `to` is ±column π(j) of
/// `from`).
template <typename S>
std::vector<int> labels_in_columns_of(const std::vector<int>& labels, const Rotation<S>& from, const Rotation<S>& to) {
  const std::array<int, 4> renumber = column_renumbering(Matrix3<S>(from.as_matrix().transpose() * to.as_matrix()));
  std::vector<int> out(labels.size());
  for (std::size_t i = 0; i < labels.size(); ++i) out[i] = renumber[std::size_t(labels[i])];
  return out;
}

}  // namespace detail

/// The starts of a frame's refinement about the prediction (degrees, about
/// each camera axis, both ways): two thirds of the refinement's first
/// grouping tolerance (1.5°), so that each start groups the segments a
/// little differently and a nearby optimum is found.
constexpr double kNearStartOffsetDeg = 1.0;

/// The tracker (see the top of this header). One per sequence; track()
/// each frame in order.
template <typename S = double>
class BasicTracker {
 public:
  using Estimate = BasicTrackedEstimate<S>;
  using Prior = BasicFramePrior<S>;

  /// Throws invalid_input for options out of range.
  explicit BasicTracker(TrackerOptions options = TrackerOptions()) : options_(std::move(options)) {
    options_.validate("legoland::Tracker");
  }

  /// The next frame's segments (pixels) with its interior orientation and
  /// what a device tells of it. Throws invalid_input for a bad interior
  /// orientation, gyro or gravity (the state is then unchanged).
  Estimate track(const std::vector<BasicSegment<S>>& segments, const BasicInteriorOrientation<S>& io,
                 const Prior& prior = Prior()) {
    const char* where = "legoland::Tracker::track";
    check_prior(prior, where);
    const std::vector<detail::Observation<S>> obs = detail::prepare(segments, io, S(options_.estimator.min_length()), where);
    Estimate out;
    out.frame_index = frames_++;
    if (started_) {
      predict(prior);
      if (!measure_near(out, obs, segments.size(), io)) from_scratch(out, segments, io);
    } else {
      out.frame = options_.estimator(segments, io);
      if (out.frame.has_rotation()) {
        restart(out.frame.rotation, out.frame.covariance);
        out.status = TrackStatus::reacquired;
        out.message = "started from the frame's estimate";
      } else {
        out.status = TrackStatus::lost;
        out.message = "no estimate yet: " + out.frame.message;
      }
    }
    if (started_ && prior.gravity) {
      Eigen::Matrix<S, 6, 1> correction;
      out.gravity = detail::update_with_gravity<6>(rotation_, covariance_, correction, *prior.gravity);
      if (out.gravity->applied) rate_ += correction.template tail<3>();
      if (!options_.constant_rate) clear_rate();
    }
    report(out, segments.size());
    return out;
  }

  /// Forgets the track: the next frame starts a new one.
  void reset() {
    started_ = false;
    pending_.reset();
    common_.setZero();
    frames_ = 0;
    predicted_ = 0;
  }

  const TrackerOptions& options() const { return options_; }

 private:
  using StateCovariance = Eigen::Matrix<S, 6, 6>;

  static void check_prior(const Prior& prior, const char* where) {
    if (prior.gyro && !(prior.gyro_covariance.allFinite() &&
                        (prior.gyro_covariance - prior.gyro_covariance.transpose()).cwiseAbs().maxCoeff() <=
                            S(1e-9) * (S(1) + prior.gyro_covariance.cwiseAbs().maxCoeff()) &&
                        prior.gyro_covariance.diagonal().minCoeff() >= 0)) {
      throw invalid_input(std::string(where) + ": the gyro covariance must be finite, symmetric and positive semi-definite");
    }
    if (prior.gravity) prior.gravity->validate(where);
  }

  S deg() const { return S(kDegree); }

  /// c − own, the share of a frame's covariance c that is not its own,
  /// clipped to be positive semi-definite.
  static Matrix3<S> common_share(const Matrix3<S>& c, const Matrix3<S>& own) {
    Eigen::SelfAdjointEigenSolver<Matrix3<S>> eig(Matrix3<S>(S(0.5) * ((c - own) + (c - own).transpose())));
    const Vector3<S> values = eig.eigenvalues().cwiseMax(S(0));
    return eig.eigenvectors() * values.asDiagonal() * eig.eigenvectors().transpose();
  }

  /// The state starts again at rotation r (covariance c), the rate unknown.
  void restart(const Rotation<S>& r, const Matrix3<S>& c) {
    started_ = true;
    predicted_ = 0;
    pending_.reset();
    rotation_ = r;
    rate_.setZero();
    covariance_.setZero();
    covariance_.template topLeftCorner<3, 3>() = c;
    common_.setZero();
    const S rate_sigma = S(options_.initial_rate_sigma_deg) * deg();
    if (options_.constant_rate) covariance_.template bottomRightCorner<3, 3>() = rate_sigma * rate_sigma * Matrix3<S>::Identity();
  }

  void clear_rate() {
    rate_.setZero();
    covariance_.template bottomRows<3>().setZero();
    covariance_.template rightCols<3>().setZero();
  }

  /// Step 1: the prediction R⁻ and its covariance.
  void predict(const Prior& prior) {
    const S q = S(options_.process_noise_deg) * deg();
    const Matrix3<S> identity = Matrix3<S>::Identity();
    if (prior.gyro) {
      // δ⁻ = Gᵀ (δ − e), the rate's error −Gᵀ e for the frames after
      const Matrix3<S> gt = prior.gyro->as_matrix().transpose();
      StateCovariance a = StateCovariance::Zero();
      a.template topLeftCorner<3, 3>() = gt;
      Eigen::Matrix<S, 6, 3> b;
      b << -gt, -gt;
      covariance_ = a * covariance_ * a.transpose() + b * prior.gyro_covariance * b.transpose();
      rotation_ = prior.gyro->inverse() * rotation_;
      rate_ = prior.gyro->inverse().as_rotation_vector();
    } else {
      // δ⁻ = exp([ω̂]×) δ + ε: the rate's error turns the rotation
      StateCovariance f = StateCovariance::Identity();
      f.template topLeftCorner<3, 3>() = Rotation<S>::from_rotation_vector(rate_).as_matrix();
      f.template topRightCorner<3, 3>() = identity;
      covariance_ = f * covariance_ * f.transpose();
      covariance_.template topLeftCorner<3, 3>() += q * q * identity;
      const S qr = S(options_.rate_noise_deg) * deg();
      covariance_.template bottomRightCorner<3, 3>() += qr * qr * identity;
      rotation_ = Rotation<S>::from_rotation_vector(rate_) * rotation_;
    }
    if (!options_.constant_rate) clear_rate();
    covariance_ = S(0.5) * (covariance_ + covariance_.transpose());
    if (pending_) {
      // a rejected frame's estimate, held: where it was, at an unknown rate
      const S r = S(options_.initial_rate_sigma_deg) * deg();
      pending_->covariance += r * r * identity;
    }
  }

  /// The prediction's largest σ (degrees).
  S prediction_sigma_deg() const {
    Eigen::SelfAdjointEigenSolver<Matrix3<S>> eig(Matrix3<S>(covariance_.template topLeftCorner<3, 3>()),
                                                  Eigen::EigenvaluesOnly);
    return std::sqrt(std::max(S(0), eig.eigenvalues()(2))) / deg();
  }

  /// χ² of a measured rotation (relabelled to `reference`, returned in
  /// `near`) against `reference`, in both covariances, and their
  /// difference ν.
  static S gate_against(const Rotation<S>& reference, const Matrix3<S>& reference_covariance,
                        const Rotation<S>& measured, const Matrix3<S>& c, Rotation<S>& near, Vector3<S>& nu) {
    near = detail::nearest_relabelling(reference, measured);
    nu = (near * reference.inverse()).as_rotation_vector();
    const Matrix3<S> s = reference_covariance + c;
    if (!s.allFinite()) return std::numeric_limits<S>::infinity();
    return nu.dot(s.ldlt().solve(nu));
  }
  /// ... against the prediction.
  S gate(const Rotation<S>& measured, const Matrix3<S>& c, Rotation<S>& near, Vector3<S>& nu) const {
    return gate_against(rotation_, Matrix3<S>(covariance_.template topLeftCorner<3, 3>()), measured, c, near, nu);
  }

  /// Step 3's Kalman update by a measurement ν (relative to R⁻) of
  /// covariance c, of which `own` is the frame's own (the segments' noise);
  /// the rest, common to all frames, becomes common_.
  void update(const Vector3<S>& nu, const Matrix3<S>& c, const Matrix3<S>& own) {
    common_ = common_share(c, own);
    const Matrix3<S> s = Matrix3<S>(covariance_.template topLeftCorner<3, 3>()) + own;
    const Eigen::Matrix<S, 6, 3> gain = covariance_.template leftCols<3>() * s.inverse();
    const Eigen::Matrix<S, 6, 1> x = gain * nu;
    rotation_ = Rotation<S>::from_rotation_vector(Vector3<S>(x.template head<3>())) * rotation_;
    rate_ += x.template tail<3>();
    StateCovariance posterior = covariance_ - gain * covariance_.template topRows<3>();
    covariance_ = S(0.5) * (posterior + posterior.transpose());
    predicted_ = 0;
    pending_.reset();
  }

  /// Step 2: the frame's estimate refined from the prediction; true when it
  /// passed the gate and was fused.
  bool measure_near(Estimate& out, const std::vector<detail::Observation<S>>& obs, std::size_t segment_count,
                    const BasicInteriorOrientation<S>& io) {
    if (obs.size() < 4) return false;
    const RefinementOptions& refinement = options_.estimator.refinement();
    if (!(S(options_.gate_sigmas) * prediction_sigma_deg() <= S(refinement.start_tolerance_deg))) return false;
    const detail::NoiseModel<S> model(refinement);
    const std::vector<detail::Observation<S>> scoring = detail::longest(obs, options_.estimator.scoring_count());
    // from the prediction and from six starts about it: a frame's segments
    // may hold nearby optima the data do not tell apart, which a single
    // refinement would report as one, with a covariance too small; the
    // single-image search combines them (search.hpp, combine_modes), and so
    // does this
    std::vector<detail::Mode<S>> modes;
    modes.push_back(detail::refined_mode(obs, rotation_.as_matrix(), model, refinement));
    const S offset = S(kNearStartOffsetDeg) * deg();
    for (int axis = 0; axis < 3; ++axis) {
      for (const S sign : {S(-1), S(1)}) {
        const Rotation<S> start = Rotation<S>::from_rotation_vector(Vector3<S>(sign * offset * Vector3<S>::Unit(axis))) * rotation_;
        modes.push_back(detail::refined_mode(obs, start.as_matrix(), model, refinement));
      }
    }
    const detail::Refined<S> combined = detail::combine_modes(modes, obs, model);
    BasicManhattanEstimate<S> e = detail::finish(combined, obs, segment_count, io);
    detail::check_against_chance(e, scoring, model, refinement, io);
    out.frame = std::move(e);
    if (!out.frame.ok()) return false;
    Rotation<S> near;
    Vector3<S> nu;
    out.chi2 = gate(out.frame.rotation, out.frame.covariance, near, nu);
    if (!(out.chi2 <= S(options_.gate_chi2))) return false;
    // (the covariance of the left error is the same for all 24 relabellings)
    update(nu, out.frame.covariance, combined.statistical_covariance);
    out.status = TrackStatus::tracked;
    out.message = "near the prediction: " + out.frame.message;
    return true;
  }

  /// Step 4: the frame from scratch.
  void from_scratch(Estimate& out, const std::vector<BasicSegment<S>>& segments, const BasicInteriorOrientation<S>& io) {
    const S near_chi2 = out.chi2;
    BasicManhattanEstimate<S> full = options_.estimator(segments, io);
    if (!full.has_rotation()) {
      ++predicted_;
      out.status = predicted_ > options_.max_predicted ? TrackStatus::lost : TrackStatus::predicted;
      std::ostringstream message;
      message << (out.status == TrackStatus::lost ? "lost: " : "predicted: ") << predicted_
              << " frame(s) in a row without an estimate (" << full.message << ")";
      out.message = message.str();
      if (!out.frame.has_rotation()) out.frame = std::move(full);
      return;
    }
    // the frame's best and its alternatives, the one nearest the prediction
    struct Candidate {
      Rotation<S> rotation;
      Matrix3<S> covariance;
    };
    std::vector<Candidate> candidates{{full.rotation, full.covariance}};
    for (const BasicAlternative<S>& a : full.alternatives) candidates.push_back({a.rotation, a.covariance});
    S best_chi2 = std::numeric_limits<S>::infinity();
    Rotation<S> best_near;
    Vector3<S> best_nu = Vector3<S>::Zero();
    Matrix3<S> best_covariance = full.covariance;
    for (const Candidate& c : candidates) {
      Rotation<S> near;
      Vector3<S> nu;
      const S chi2 = gate(c.rotation, c.covariance, near, nu);
      if (chi2 < best_chi2) {
        best_chi2 = chi2;
        best_near = near;
        best_nu = nu;
        best_covariance = c.covariance;
      }
    }
    out.frame = std::move(full);
    out.chi2 = best_chi2;
    std::ostringstream message;
    message.precision(3);
    if (best_chi2 <= S(options_.gate_chi2)) {
      update(best_nu, best_covariance, best_covariance);
      out.status = TrackStatus::tracked;
      message << "searched from scratch: " << out.frame.message;
      out.message = message.str();
      return;
    }
    // The frame contradicts the prediction: a sudden turn, or a frame whose
    // own estimate is wrong (a clutter line taken for an edge). One frame
    // does not outweigh the track; the next decides: when its estimate
    // agrees with this one, the track restarts from it.
    const Rotation<S> candidate = detail::nearest_relabelling(rotation_, out.frame.rotation);
    Rotation<S> near_pending;
    Vector3<S> nu_pending;
    const S pending_chi2 = pending_ ? gate_against(pending_->rotation, pending_->covariance, candidate,
                                                   out.frame.covariance, near_pending, nu_pending)
                                    : std::numeric_limits<S>::infinity();
    message << "the frame rejects the prediction (chi2 " << best_chi2;
    if (std::isfinite(near_chi2) && near_chi2 != best_chi2) message << "; near it " << near_chi2;
    message << " > " << options_.gate_chi2 << ")";
    if (pending_chi2 <= S(options_.gate_chi2)) {
      restart(detail::nearest_relabelling(rotation_, near_pending), out.frame.covariance);
      out.status = TrackStatus::reacquired;
      message << " as the frame before did (chi2 " << pending_chi2 << "): restarted from its estimate";
    } else {
      pending_ = Pending{candidate, out.frame.covariance};
      ++predicted_;
      out.status = predicted_ > options_.max_predicted ? TrackStatus::lost : TrackStatus::predicted;
      message << ": predicted, until the next frame confirms it";
    }
    out.message = message.str();
  }

  void report(Estimate& out, std::size_t segment_count) const {
    out.predicted_in_a_row = predicted_;
    if (!started_) {
      out.labels.assign(segment_count, 0);
      return;
    }
    out.rotation = rotation_;
    out.covariance = Matrix3<S>(covariance_.template topLeftCorner<3, 3>()) + common_;
    out.rate = rate_;
    out.labels = out.frame.has_rotation() && out.status != TrackStatus::predicted && out.status != TrackStatus::lost
                     ? detail::labels_in_columns_of(out.frame.labels, out.frame.rotation, rotation_)
                     : std::vector<int>(segment_count, 0);
  }

  /// The estimate of a frame that rejected the prediction, until the next
  /// frame confirms (reacquired) or the track takes it back (tracked).
  struct Pending {
    Rotation<S> rotation;
    Matrix3<S> covariance;
  };

  TrackerOptions options_;
  std::optional<Pending> pending_;
  bool started_ = false;
  int frames_ = 0;
  int predicted_ = 0;
  Rotation<S> rotation_;
  Vector3<S> rate_ = Vector3<S>::Zero();
  /// The filter's covariance, of the frames' independent errors ...
  StateCovariance covariance_ = StateCovariance::Zero();
  /// ... and the share of the last frame's covariance common to all frames
  /// (the same edges, the building's own departure from orthogonality),
  /// which no number of frames averages away: the reported covariance is
  /// the sum.
  Matrix3<S> common_ = Matrix3<S>::Zero();
};
using Tracker = BasicTracker<double>;

}  // namespace legoland
}  // namespace rotkit
