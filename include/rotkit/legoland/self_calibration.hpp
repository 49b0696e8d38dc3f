#pragma once
// rotkit::legoland — the principal distance of an uncalibrated camera from the
// vanishing points of its own estimate (Förstner 1999, 4.1.2).
//
// The vanishing points of an estimate are those of a rotation: for the c it
// was computed with they satisfy (p_i − x0)·(p_j − x0) = −c² exactly, so
// they cannot tell c. The free vanishing points of the groups can: each
// group's point alone, the weighted least-squares intersection of its
// segments (erratum 8), which the lines fix whatever c. A point p fixes the
// direction N(p − x0, c), which turns with c unless p is at infinity; c is
// the value at which the free directions are best explained by one
// rotation: Gauss–Newton for the rotation and ln c together
// (fit_principal_distance), each direction weighted by its propagated
// precision plus σ_direction² for what real buildings deviate from
// orthogonality (the noise model of refinement.hpp's fusion). With two
// finite points and x0 this is c² = −(p_i − x0)·(p_j − x0) (4.1.2); three
// overdetermine it; a point at infinity constrains only the rotation. The
// estimate is then recomputed with the new c, which may change the groups,
// until c settles. The orthocentre of 4.1.2
// (interior_orientation_from_vanishing_points) frees the principal point
// too, but on real images one of the three points is usually far away,
// nearly at infinity, and the orthocentre then moves along with that
// point's error, so the principal point is kept.

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "rotkit/constants.hpp"
#include "rotkit/detail/cholesky.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/legoland/noise_model.hpp"
#include "rotkit/legoland/vanishing_points.hpp"
#include "rotkit/rotation.hpp"
#include "rotkit/tolerances.hpp"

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
  int max_iterations = 8;
  double tolerance = 1e-3;       ///< stop when c changes by less than this fraction
  /// Accept c only in [min_ratio, max_ratio] × the initial value.
  double min_ratio = 0.1, max_ratio = 10;
  /// The iteration starts from these multiples of the initial value (the
  /// first must be 1); see estimate_with_principal_distance.
  std::vector<double> start_ratios = default_start_ratios();

  /// 1, 0.7 and 1.4. (A function rather than a braced default: GCC 12 at
  /// -O3 warns of a dangling pointer into the initializer list otherwise.)
  static std::vector<double> default_start_ratios() { return std::vector<double>{1.0, 0.7, 1.4}; }

  /// Throws invalid_input for an option outside its range.
  void validate(const char* where) const {
    using rotkit::detail::require_option;
    require_option(max_iterations >= 1, where, "SelfCalibrationOptions::max_iterations", max_iterations, "at least 1");
    require_option(tolerance > 0 && std::isfinite(tolerance), where, "SelfCalibrationOptions::tolerance", tolerance,
                   "finite and positive");
    require_option(min_ratio > 0 && min_ratio <= 1, where, "SelfCalibrationOptions::min_ratio", min_ratio,
                   "in (0, 1]");
    require_option(max_ratio >= 1 && std::isfinite(max_ratio), where, "SelfCalibrationOptions::max_ratio", max_ratio,
                   "finite and ≥ 1");
    require_option(!start_ratios.empty(), where, "SelfCalibrationOptions::start_ratios' size",
                   double(start_ratios.size()), "at least 1 (the first ratio is 1)");
    require_option(start_ratios.front() == 1, where, "SelfCalibrationOptions::start_ratios[0]", start_ratios.front(),
                   "1 (the initial value itself)");
    for (const double r : start_ratios) {
      require_option(r > 0 && std::isfinite(r), where, "SelfCalibrationOptions::start_ratios[i]", r,
                     "finite and positive");
    }
  }
};

namespace detail {

/// Rounds of a free point's refit to the segments consistent with it alone,
/// at most (it stops when its segments no longer change).
constexpr int kFreePointRounds = 6;
/// Gauss–Newton iterations of the joint fit of c and the rotation, and the
/// largest step of ln c per iteration (a factor e^0.5), which keeps a far
/// start from overshooting into c ≤ 0's neighbourhood.
constexpr int kDistanceFitIterations = 20;
constexpr double kMaxLogDistanceStep = 0.5;
/// A group takes part in the fit of c only with at least kMinGroupSupport
/// segments and 1/kGroupShareDivisor of the largest group's: one starved by
/// a wrong c (a handful that happen to fit the bent direction) would pull c
/// towards where it is.
constexpr int kMinGroupSupport = 4;
constexpr int kGroupShareDivisor = 4;
/// Two starts agree when their c differ by less than this fraction.
constexpr double kStartsAgreeRelative = 0.01;

/// Free vanishing direction of one group at the principal distance it was
/// computed with, and its 3×3 covariance in the direction's tangent plane
/// (σ̂0² (Σ w (n·t_a)(n·t_b))⁻¹ in the eigenbasis t_a, t_b of the group's
/// information).
template <typename S = double>
struct FreePoint {
  Vector3<S> direction;
  Matrix3<S> covariance;
};

template <typename S = double>
bool free_point(const std::vector<Observation<S>>& obs, const std::vector<int>& labels, int k,
                       const detail::NonDeduced<Vector3<S>>& d0, const NoiseModel<S>& model, FreePoint<S>& out) {
  // The group of the constrained estimate seeds the point; then the point is
  // refitted to the segments consistent with it alone (|z| ≤ the inlier
  // threshold, admissible) among the group and the background, so that a
  // wrong c, which bends the constrained directions and starves a group,
  // does not bias the point; segments of the other groups stay theirs.
  std::vector<char> member(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) member[i] = labels[i] == k + 1;
  Vector3<S> d = d0;
  Eigen::SelfAdjointEigenSolver<Matrix3<S>> eig;
  int count = 0;
  for (int round = 0; round < kFreePointRounds; ++round) {
    Matrix3<S> m = Matrix3<S>::Zero();
    count = 0;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      if (!member[i]) continue;
      S r, var;
      model.residual(obs[i], d, r, var);
      add_information(m, obs[i].n, var);
      ++count;
    }
    if (count < 2) return false;
    eig.computeDirect(m);
    const Vector3<S> v = eig.eigenvectors().col(0);
    d = v.dot(d) < 0 ? Vector3<S>(-v) : v;
    bool changed = false;
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const bool in = (labels[i] == 0 || labels[i] == k + 1) && model.z2(obs[i], d) <= model.threshold2 &&
                      admissible(obs[i], d);
      changed = changed || in != bool(member[i]);
      member[i] = in;
    }
    if (!changed) break;
  }
  const Vector3<S> ta = eig.eigenvectors().col(1), tb = eig.eigenvectors().col(2);
  // residual variance factor of the group (≥ 1 so a lucky fit is not trusted more)
  S sum = 0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (member[i]) sum += model.z2(obs[i], d);
  }
  const S s02 = count > 2 ? std::max(S(1), sum / S(count - 2)) : S(1);
  // in the eigenbasis the information is diagonal: λ1, λ2 along ta, tb
  const S la = eig.eigenvalues()(1), lb = eig.eigenvalues()(2);
  if (!(la > 0) || !(lb > 0)) return false;
  out.direction = d;
  out.covariance = s02 * (ta * ta.transpose() / la + tb * tb.transpose() / lb);
  return out.direction.allFinite() && out.covariance.allFinite();
}

/// The principal distance fitted to free vanishing directions.
template <typename S = double>
struct DistanceFit {
  bool ok = false;
  S value = 0;  ///< c (pixels)
  S sigma = 0;  ///< its standard deviation (pixels)
  int finite = 0;    ///< directions used whose vanishing point is finite (they tell c)
};

/// c and the rotation R fitted to the free directions p_k (FreePoint, found
/// at c0) by Gauss–Newton in (δ, t = ln c): a free point fixes the image
/// point K0 p_k, so at c its direction is p_k(c) = N(A p_k), A = diag(s, s,
/// 1), s = c0 / c (the principal point cancels); the residual of direction k
/// is ρ_k = T_kᵀ R e_k in the tangent basis T_k of p_k(c), with
/// ∂ρ/∂δ = −T_kᵀ [R e_k]× and ∂ρ/∂t = −T_kᵀ ∂p_k/∂t, and the weight
/// (T_kᵀ Σ_k(c) T_k + σ_d² I)⁻¹, Σ_k(c) the free direction's covariance
/// carried through N(A ·). σ_c = c √(v [N⁻¹]_tt), v = max(1, Σ ρᵀWρ / (2m − 4))
/// the variance factor of the m directions' misclosure when m = 3 (a
/// scatter beyond the weights widens σ_c, a lucky fit does not narrow it;
/// measured: on the YUD training half, LSD ≥ 30 px, the median
/// |c error|/σ_c went from 1.02 to 0.86). Not ok when fewer than two
/// directions, or when c is not observable (no two finite points: N's
/// Schur complement for t vanishes).
template <typename S = double>
DistanceFit<S> fit_principal_distance(const std::array<FreePoint<S>, 3>& points, const std::array<bool, 3>& have,
                                          Matrix3<S> r, detail::NonDeduced<S> c0, detail::NonDeduced<S> direction_sigma) {
  DistanceFit<S> fit;
  int used = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    if (!have[k]) continue;
    ++used;
    if (std::abs(points[k].direction.z()) > LegolandTolerances::finite_vanishing_point()) ++fit.finite;
  }
  if (used < 2 || fit.finite < 2) return fit;
  const S sd2 = direction_sigma * direction_sigma;
  S t = 0;  // ln(c / c0)
  Matrix4<S> normal = Matrix4<S>::Zero();
  S misclosure = 0;  // Σ ρᵀ W ρ
  for (int it = 0; it < kDistanceFitIterations; ++it) {
    const S scale = std::exp(-t);  // s = c0 / c
    normal.setZero();
    misclosure = 0;
    Vector4<S> gradient = Vector4<S>::Zero();
    for (std::size_t k = 0; k < 3; ++k) {
      if (!have[k]) continue;
      const Vector3<S>& p = points[k].direction;
      const Vector3<S> u(scale * p.x(), scale * p.y(), p.z());
      const S length = u.norm();
      const Vector3<S> d = u / length;
      const Matrix3<S> project = Matrix3<S>::Identity() - d * d.transpose();
      const Matrix3<S> jacobian = project * Vector3<S>(scale, scale, 1).asDiagonal() / length;  // ∂N(Au)/∂p
      const Vector3<S> d_t = project * Vector3<S>(-scale * p.x(), -scale * p.y(), 0) / length;
      const Eigen::Matrix<S, 3, 2> tangent = tangent_basis(d);
      const Matrix2<S> cov = tangent.transpose() * jacobian * points[k].covariance * jacobian.transpose() * tangent +
                                  sd2 * Matrix2<S>::Identity();
      const Matrix2<S> weight = cov.inverse();
      const Vector3<S> x = r.col(int(k));
      const Vector2<S> rho = tangent.transpose() * x;
      Eigen::Matrix<S, 2, 4> j;
      j.template leftCols<3>() = -tangent.transpose() * skew(x);
      j.col(3) = -tangent.transpose() * d_t;
      normal.noalias() += j.transpose() * weight * j;
      gradient.noalias() += j.transpose() * weight * rho;
      misclosure += rho.dot(weight * rho);
    }
    Vector4<S> step;
    if (!rotkit::detail::cholesky_solve<S, 4>(normal, -gradient, step)) return fit;
    if (!step.allFinite()) return fit;
    r = Rotation<S>::from_rotation_vector(step.template head<3>()).as_matrix() * r;
    t += std::clamp(step(3), S(-kMaxLogDistanceStep), S(kMaxLogDistanceStep));
    if (step.norm() < LegolandTolerances::gauss_newton_step()) break;
  }
  // Var t = 1 / (N_tt − N_tδ N_δδ⁻¹ N_δt), the Schur complement
  const Matrix3<S> rotation_block = normal.template topLeftCorner<3, 3>();
  const Vector3<S> coupling = normal.template topRightCorner<3, 1>();
  Vector3<S> solved;
  if (!rotkit::detail::cholesky_solve<S, 3>(rotation_block, coupling, solved)) return fit;
  const S information = normal(3, 3) - coupling.dot(solved);
  if (!(information > LegolandTolerances::singular_relative() * normal(3, 3))) return fit;
  fit.value = c0 * std::exp(t);
  const int redundancy = 2 * used - 4;
  const S variance_factor = redundancy > 0 ? std::max(S(1), misclosure / S(redundancy)) : S(1);
  fit.sigma = fit.value * std::sqrt(variance_factor / information);
  fit.ok = std::isfinite(fit.value) && std::isfinite(fit.sigma);
  return fit;
}

/// The fixed-point iteration from one start: estimate at c, c from the free
/// points, until c settles. `range` is the c the plausibility bounds refer to.
template <typename S, class Estimator>
BasicManhattanEstimate<S> calibrate_from(const std::vector<BasicSegment<S>>& segments, BasicInteriorOrientation<S>& io, Estimator& estimator,
                                 PrincipalDistanceEstimate& info, const SelfCalibrationOptions& options,
                                 detail::NonDeduced<S> range, const char* where) {
  const RefinementOptions& refinement = estimator.refinement();  // the estimator's noise model
  const NoiseModel<S> model(refinement);
  info = PrincipalDistanceEstimate{};
  info.sigma = std::numeric_limits<S>::quiet_NaN();
  BasicManhattanEstimate<S> estimate;
  for (int it = 0; it < options.max_iterations; ++it) {
    estimate = estimator(segments, io);
    ++info.iterations;
    if (!estimate.ok()) {
      info.message = "no estimate at c = " + std::to_string(io.principal_distance) + ": " + estimate.message;
      break;
    }
    const std::vector<Observation<S>> obs = prepare(segments, io, 0.0, where);
    std::vector<int> labels(obs.size());
    for (std::size_t i = 0; i < obs.size(); ++i) labels[i] = estimate.labels[std::size_t(obs[i].index)];
    const Matrix3<S> r = estimate.rotation.as_matrix();
    std::array<FreePoint<S>, 3> points;
    std::array<bool, 3> have{};
    // a group starved by a wrong c takes no part (kMinGroupSupport)
    const int largest = *std::max_element(estimate.support.begin(), estimate.support.end());
    for (int k = 0; k < 3; ++k) {
      have[std::size_t(k)] = estimate.support[std::size_t(k)] >= std::max(kMinGroupSupport, largest / kGroupShareDivisor) &&
                             free_point(obs, labels, k, r.col(k), model, points[std::size_t(k)]);
    }
    const DistanceFit<S> fit = fit_principal_distance(points, have, r, io.principal_distance,
                                                   S(std::sin(refinement.direction_sigma_deg * kDegree)));
    if (!fit.ok) {
      info.message = "fewer than two finite vanishing points of orthogonal directions: c cannot be estimated";
      break;
    }
    const S c = fit.value;
    if (!(c >= options.min_ratio * range && c <= options.max_ratio * range)) {
      info.message = "the vanishing points give an implausible c = " + std::to_string(c) + " px";
      break;
    }
    info.estimated = true;
    info.vanishing_points = fit.finite;
    info.sigma = fit.sigma;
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

template <typename S = double>
int total_support(const BasicManhattanEstimate<S>& e) {
  return e.ok() ? e.support[0] + e.support[1] + e.support[2] : -1;
}

}  // namespace detail

/// The estimate of `estimator(segments, io)` with the principal distance
/// estimated from the free vanishing points of its groups (see the header
/// comment), keeping io.principal_point. The estimator is a
/// ManhattanEstimator (estimator.hpp) or any type like it: its refinement()
/// is the noise model of the groups' free points too. A c far from the truth bends the
/// constrained directions so much that a group loses its segments and the
/// iteration can settle on a wrong c; so it is run from several starts
/// (options.start_ratios × io.principal_distance), stopping early when two
/// agree from three vanishing points, and the result supported by the most
/// segments wins — a wrong c
/// cannot fit as many lines to one Manhattan frame. `io` receives the
/// principal distance used, `info` how it was found. When fewer than two
/// finite free vanishing points pair up (e.g. two directions with one point
/// at infinity), the initial value is kept and info.message says why.
/// Throws invalid_input for bad options, interior orientation or segments.
template <typename S, class Estimator>
BasicManhattanEstimate<S> estimate_with_principal_distance(const std::vector<BasicSegment<S>>& segments, BasicInteriorOrientation<S>& io,
                                                   Estimator&& estimator, PrincipalDistanceEstimate& info,
                                                   const SelfCalibrationOptions& options = SelfCalibrationOptions()) {
  const char* where = "legoland::estimate_with_principal_distance";
  options.validate(where);
  detail::check_interior_orientation(io, where);
  const S initial = io.principal_distance;
  BasicManhattanEstimate<S> best;
  PrincipalDistanceEstimate best_info;
  int calls = 0;
  bool have_best = false;
  for (const double ratio : options.start_ratios) {
    BasicInteriorOrientation<S> start{io.principal_point, S(ratio) * initial};
    PrincipalDistanceEstimate run;
    BasicManhattanEstimate<S> e = detail::calibrate_from(segments, start, estimator, run, options, initial, where);
    calls += run.iterations;
    if (!run.estimated) {
      // c stays where it started: only the run from the initial value counts
      if (ratio != 1.0) continue;
      start.principal_distance = initial;
    }
    const bool agrees = have_best && best_info.vanishing_points == 3 && run.vanishing_points == 3 &&
                        std::abs(run.value - best_info.value) < detail::kStartsAgreeRelative * best_info.value;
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
  io.principal_distance = S(info.value);
  return best;
}

}  // namespace legoland
}  // namespace rotkit
