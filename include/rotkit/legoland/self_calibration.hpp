#pragma once
// rotkit::legoland — the principal distance of an uncalibrated camera from the
// vanishing points of its own estimate (Förstner 1999, 4.1.2).
//
// The vanishing points of an estimate are those of a rotation: for the c it
// was computed with they satisfy (p_i − x0)·(p_j − x0) = −c² exactly, so
// they cannot tell c. The free vanishing points of the groups can: each
// group's point alone, the weighted least-squares intersection of its
// segments (erratum 8), which the lines fix whatever c. From two finite free
// points and the principal point x0
//   c² = −(p_i − x0)·(p_j − x0),
// and from three, each pair gives one such value; the pairs are combined
// with weights from the propagated precision of the points (a point far
// from the image centre, nearly at infinity, says little). The estimate is
// then recomputed with the new c, which may change the groups, until c
// settles. With the principal point fixed, three points overdetermine c; the
// orthocentre of 4.1.2 (interior_orientation_from_vanishing_points) frees
// the principal point too, but on real images one of the three points is
// usually far away, nearly at infinity, and the orthocentre then moves
// along with that point's error, so the principal point is kept.

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/legoland/noise_model.hpp"
#include "rotkit/legoland/vanishing_points.hpp"

namespace rotkit {
namespace legoland {

/// How the principal distance of a self-calibrated estimate was found.
struct PrincipalDistanceEstimate {
  bool estimated = false;   ///< false: the initial value was kept (see message)
  double value = 0;         ///< the principal distance used (pixels)
  double sigma = 0;         ///< its propagated standard deviation (NaN if not estimated)
  int vanishing_points = 0; ///< finite free vanishing points used (2 or 3)
  int iterations = 0;       ///< estimates computed
  std::string message;
};

/// Options of estimate_with_principal_distance.
struct SelfCalibrationOptions {
  RefinementOptions refinement;  ///< the noise model for the groups' points
  int max_iterations = 8;
  double tolerance = 1e-3;       ///< stop when c changes by less than this fraction
  /// Accept c only in [min_ratio, max_ratio] × the initial value.
  double min_ratio = 0.1, max_ratio = 10;
  /// The iteration starts from these multiples of the initial value (the
  /// first must be 1); see estimate_with_principal_distance.
  std::vector<double> start_ratios = {1.0, 0.7, 1.4};
};

namespace detail {

/// Free vanishing point of one group in pixels, and its 2×2 covariance
/// (σ̂0² (Σ w (n·t_a)(n·t_b))⁻¹ in the tangent plane of the direction,
/// propagated by the Jacobian of the central projection).
struct FreePoint {
  Eigen::Vector2d p;
  Eigen::Matrix2d covariance;
};

inline bool free_point(const std::vector<Observation>& obs, const std::vector<int>& labels, int k,
                       const Eigen::Vector3d& d0, const NoiseModel& model, const InteriorOrientation& io,
                       FreePoint& out) {
  // The group of the constrained estimate seeds the point; then the point is
  // refitted to the segments consistent with it alone (|z| ≤ the inlier
  // threshold, admissible) among the group and the background, so that a
  // wrong c, which bends the constrained directions and starves a group,
  // does not bias the point; segments of the other groups stay theirs.
  std::vector<char> member(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) member[i] = labels[i] == k + 1;
  Eigen::Vector3d d = d0;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
  int count = 0;
  for (int round = 0; round < 6; ++round) {
    Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
    count = 0;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      if (!member[i]) continue;
      double r, var;
      model.residual(obs[i], d, r, var);
      m.noalias() += obs[i].n * obs[i].n.transpose() / var;
      ++count;
    }
    if (count < 2) return false;
    eig.computeDirect(m);
    const Eigen::Vector3d v = eig.eigenvectors().col(0);
    d = v.dot(d) < 0 ? Eigen::Vector3d(-v) : v;
    bool changed = false;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const bool in = (labels[i] == 0 || labels[i] == k + 1) && model.z2(obs[i], d) <= model.threshold2 &&
                      admissible(obs[i], d);
      changed = changed || in != bool(member[i]);
      member[i] = in;
    }
    if (!changed) break;
  }
  const Eigen::Vector3d ta = eig.eigenvectors().col(1), tb = eig.eigenvectors().col(2);
  // residual variance factor of the group (≥ 1 so a lucky fit is not trusted more)
  double sum = 0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (member[i]) sum += model.z2(obs[i], d);
  }
  const double s02 = count > 2 ? std::max(1.0, sum / double(count - 2)) : 1.0;
  // in the eigenbasis the information is diagonal: λ1, λ2 along ta, tb
  const double la = eig.eigenvalues()(1), lb = eig.eigenvalues()(2);
  if (!(la > 0) || !(lb > 0) || !(std::abs(d.z()) > 1e-9)) return false;
  const double c = io.principal_distance;
  const Eigen::Vector2d q = d.head<2>() / d.z();
  out.p = io.principal_point + c * q;
  // dp/dε for d + ε t: c/d_z (t_xy − q t_z)
  Eigen::Matrix2d j;
  j.col(0) = c / d.z() * (ta.head<2>() - q * ta.z());
  j.col(1) = c / d.z() * (tb.head<2>() - q * tb.z());
  out.covariance = s02 * j * Eigen::Vector2d(1 / la, 1 / lb).asDiagonal() * j.transpose();
  return out.p.allFinite() && out.covariance.allFinite();
}

/// The fixed-point iteration from one start: estimate at c, c from the free
/// points, until c settles. `range` is the c the plausibility bounds refer to.
template <class Estimator>
ManhattanEstimate calibrate_from(const std::vector<Segment>& segments, InteriorOrientation& io, Estimator& estimator,
                                 PrincipalDistanceEstimate& info, const SelfCalibrationOptions& options,
                                 double range, const char* where) {
  const NoiseModel model(options.refinement);
  info = PrincipalDistanceEstimate{};
  info.sigma = std::numeric_limits<double>::quiet_NaN();
  ManhattanEstimate estimate;
  for (int it = 0; it < options.max_iterations; ++it) {
    estimate = estimator(segments, io);
    ++info.iterations;
    if (!estimate.ok()) {
      info.message = "no estimate at c = " + std::to_string(io.principal_distance) + ": " + estimate.message;
      break;
    }
    const std::vector<Observation> obs = prepare(segments, io, 0.0, where);
    std::vector<int> labels(obs.size());
    for (std::size_t i = 0; i < obs.size(); ++i) labels[i] = estimate.labels[std::size_t(obs[i].index)];
    const Eigen::Matrix3d r = estimate.rotation.as_matrix();
    std::array<FreePoint, 3> points;
    std::array<bool, 3> have{};
    // A group starved by a wrong c (a handful of segments that happen to fit
    // the bent direction) would pull c towards where it is: it takes part
    // only with a quarter of the largest group's support, and at least 4.
    const int largest = *std::max_element(estimate.support.begin(), estimate.support.end());
    for (int k = 0; k < 3; ++k) {
      have[std::size_t(k)] = estimate.support[std::size_t(k)] >= std::max(4, largest / 4) &&
                             free_point(obs, labels, k, r.col(k), model, io, points[std::size_t(k)]);
    }
    double sum_w = 0, sum_wc2 = 0;
    std::array<bool, 3> in_pair{};
    for (int i = 0; i < 3; ++i) {
      for (int j = i + 1; j < 3; ++j) {
        if (!have[std::size_t(i)] || !have[std::size_t(j)]) continue;
        const FreePoint &a = points[std::size_t(i)], &b = points[std::size_t(j)];
        const Eigen::Vector2d da = a.p - io.principal_point, db = b.p - io.principal_point;
        const double c2 = -da.dot(db);
        // var c² = dbᵀ Σa db + daᵀ Σb da (the groups are independent)
        const double var = db.dot(a.covariance * db) + da.dot(b.covariance * da);
        if (!(c2 > 0) || !(var > 0) || !std::isfinite(var)) continue;
        sum_w += 1 / var;
        sum_wc2 += c2 / var;
        in_pair[std::size_t(i)] = in_pair[std::size_t(j)] = true;
      }
    }
    if (sum_w == 0) {
      info.message = "fewer than two finite vanishing points of orthogonal directions: c cannot be estimated";
      break;
    }
    const double c = std::sqrt(sum_wc2 / sum_w);
    if (!(c >= options.min_ratio * range && c <= options.max_ratio * range)) {
      info.message = "the vanishing points give an implausible c = " + std::to_string(c) + " px";
      break;
    }
    info.estimated = true;
    info.vanishing_points = int(std::count(in_pair.begin(), in_pair.end(), true));
    info.sigma = std::sqrt(1 / sum_w) / (2 * c);  // σ_c = σ_c² / (2c)
    info.message = "estimated from " + std::to_string(info.vanishing_points) + " vanishing points";
    if (std::abs(c - io.principal_distance) < options.tolerance * io.principal_distance) break;
    io.principal_distance = c;
    if (it + 1 == options.max_iterations) {
      estimate = estimator(segments, io);
      ++info.iterations;
    }
  }
  info.value = io.principal_distance;
  return estimate;
}

inline int total_support(const ManhattanEstimate& e) {
  return e.ok() ? e.support[0] + e.support[1] + e.support[2] : -1;
}

}  // namespace detail

/// The estimate of `estimator(segments, io)` with the principal distance
/// estimated from the free vanishing points of its groups (see the header
/// comment), keeping io.principal_point. A c far from the truth bends the
/// constrained directions so much that a group loses its segments and the
/// iteration can settle on a wrong c; so it is run from several starts
/// (options.start_ratios × io.principal_distance), stopping early when two
/// agree from three vanishing points, and the result supported by the most
/// segments wins — a wrong c
/// cannot fit as many lines to one Manhattan frame. `io` receives the
/// principal distance used, `info` how it was found. When fewer than two
/// finite free vanishing points pair up (e.g. two directions with one point
/// at infinity), the initial value is kept and info.message says why.
/// Throws invalid_input for a bad interior orientation or segments.
template <class Estimator>
ManhattanEstimate estimate_with_principal_distance(const std::vector<Segment>& segments, InteriorOrientation& io,
                                                   Estimator&& estimator, PrincipalDistanceEstimate& info,
                                                   const SelfCalibrationOptions& options = SelfCalibrationOptions()) {
  const char* where = "legoland::estimate_with_principal_distance";
  detail::check_interior_orientation(io, where);
  const double initial = io.principal_distance;
  ManhattanEstimate best;
  PrincipalDistanceEstimate best_info;
  int calls = 0;
  bool have_best = false;
  for (const double ratio : options.start_ratios) {
    InteriorOrientation start{io.principal_point, ratio * initial};
    PrincipalDistanceEstimate run;
    ManhattanEstimate e = detail::calibrate_from(segments, start, estimator, run, options, initial, where);
    calls += run.iterations;
    if (!run.estimated) {
      // c stays where it started: only the run from the initial value counts
      if (ratio != 1.0) continue;
      start.principal_distance = initial;
    }
    const bool agrees = have_best && best_info.vanishing_points == 3 && run.vanishing_points == 3 &&
                        std::abs(run.value - best_info.value) < 0.01 * best_info.value;
    if (!have_best || detail::total_support(e) > detail::total_support(best) ||
        (run.estimated && !best_info.estimated)) {
      best = std::move(e);
      best_info = run;
      have_best = true;
    }
    if (agrees) break;
  }
  info = best_info;
  info.iterations = calls;
  if (!info.estimated) info.value = initial;
  io.principal_distance = info.value;
  return best;
}

}  // namespace legoland
}  // namespace rotkit
