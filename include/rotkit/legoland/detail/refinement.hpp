#pragma once
// rotkit::legoland — the joint estimate both Manhattan estimators share
// (Förstner 1999, sec. 4.2.2 steps 3–4, docs/paper.md, erratum 8): the weighted
// vanishing point of each group, Gauss–Newton for the rotation under the
// orthogonality constraint with its covariance, and the fusion of the three
// directions when real buildings deviate from orthogonality.
//
// Here too: how well a frame explains the segments (sec. 4.2.2), the
// evidence that ranks the hypotheses of both searches, and the
// classification of the segments into C0…C3. How a search ends is in
// search.hpp, the noise model in noise_model.hpp.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "rotkit/detail/cholesky.hpp"
#include "rotkit/orthonormalize.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/legoland/detail/noise_model.hpp"
#include "rotkit/legoland/detail/statistics.hpp"
#include "rotkit/rotation.hpp"
#include "rotkit/legoland/tolerances.hpp"

namespace rotkit {
namespace legoland {
namespace detail {

/// The evidence against a rotation, to rank hypotheses: −Σ_i max(0, max_k g_ik)
/// with g_ik = 2 log LR_ik, the log-likelihood ratio of "segment i lies along
/// direction k" (prior γ/3, residual r ~ N(0, var r)) against "segment i is
/// background" (prior 1 − γ). A background line's image orientation θ is
/// uniform, so its residual has the density 1/(π |dr/dθ|) near 0, and
///   g = 2 log(K / σ_θ) − z²,  K = γ √(π/2) / (3 (1 − γ)),  σ_θ = √(var r)/|dr/dθ|,
/// σ_θ the segment's angular precision: a long, precise segment agreeing
/// with a direction is strong evidence, a short vague one weak — which the
/// truncated quadratic Σ min(z², t²), giving every inlier the same reward,
/// cannot tell. Ranking by it cut the failures of both estimators on the
/// synthetic protocol by a third.
template <typename S = double>
S evidence_cost(const std::vector<Observation<S>>& obs, const detail::NonDeduced<Matrix3<S>>& r, const NoiseModel<S>& model,
                            detail::NonDeduced<S> prior) {
  const S k = prior * std::sqrt(pi<S>() / 2) / (3 * (1 - prior));
  // A bound without the variance first: g = log x − z² with x = (K/σ_θ)²
  // ≤ K² turn_bound² / σ_model² (var r ≥ σ_model²) and z² ≥ r²/variance_bound,
  // so a residual with r² ≥ (log x_max − best) variance_bound cannot gain
  // (with room for rounding): most pairs of a segment and a direction.
  const S log_k2_over_floor2 = std::log(k * k / model.floor2);
  const S slack = S(1024) * std::numeric_limits<S>::epsilon();
  S cost = 0;
  for (const Observation<S>& o : obs) {
    S best = 0;
    const S variance_bound = model.variance_bound(o);
    const S log_x_max = log_k2_over_floor2 + o.log_turn_bound2;
    const bool bounded = std::isfinite(log_x_max);  // not without a model floor σ_model
    for (int j = 0; j < 3; ++j) {
      const Vector3<S> d = r.col(j);
      const S r_only = o.n.dot(d);
      if (bounded &&
          r_only * r_only >=
              (log_x_max - best + slack * (1 + std::abs(log_x_max) + std::abs(best))) * variance_bound * (1 + slack)) {
        continue;
      }
      S res, var;
      model.residual(o, d, res, var);
      const S slope = NoiseModel<S>::turn_slope(o, d);
      if (!(slope > 0)) continue;
      const S sigma_theta = std::sqrt(var) / slope;
      const S z2 = res * res / var;
      // 2 log(K/σ_θ) = log x ≤ x − 1 for x = (K/σ_θ)², and by at least 0.19
      // when x ∉ (0.5, 2): a gain that this bound keeps below `best` needs no
      // logarithm (most pairs of a segment and a direction it is not along)
      const S ratio = k / sigma_theta;
      const S x = ratio * ratio;
      if ((x >= 2 || x <= S(0.5)) && x - 1 <= best + z2) continue;
      const S gain = 2 * std::log(ratio) - z2;
      if (gain > best) best = gain;
    }
    cost -= best;
  }
  return cost;
}

/// Label (1..3, or 0) of each observation for the directions = columns of R
/// (the admissible direction with the smallest |z| ≤ t), and the
/// truncated-quadratic (MSAC) cost Σ min(z², t²) of that labelling.
template <typename S = double>
S classify(const std::vector<Observation<S>>& obs, const detail::NonDeduced<Matrix3<S>>& r, const NoiseModel<S>& model,
                       std::vector<int>& labels) {
  labels.assign(obs.size(), 0);
  S cost = 0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    S best = model.threshold2;
    for (int k = 0; k < 3; ++k) {
      S z2;
      if (model.z2_at_most(obs[i], r.col(k), best, z2) && admissible(obs[i], r.col(k))) {
        best = z2;
        labels[i] = k + 1;
      }
    }
    cost += best;
  }
  return cost;
}

/// Gauss–Newton iterations of the fusion of the directions at most: it
/// starts at the joint estimate, within a fraction of a degree of its end.
constexpr int kFusionIterations = 8;
/// The coarse start of a refinement: this many steps of grouping by angle,
/// the tolerance shrinking by kCoarseShrink each, with this many
/// Gauss–Newton iterations on each step's groups (a step only has to bring
/// the frame within the next, smaller tolerance).
constexpr int kCoarseSteps = 3;
constexpr double kCoarseShrink = 3;
constexpr int kCoarseIterations = 5;
/// The groups' own vanishing directions are tried as a frame only when they
/// span one: det[p1 p2 p3] of unit vectors above this (1 when orthogonal)
/// keeps each well off the plane of the other two.
constexpr double kMinFrameDeterminant = 0.5;

/// Each direction's segments on their own (erratum 8, 4.2.2 step 3):
/// A_k = Σ_{i∈C_k} n_i n_iᵀ / var r_i (variances at d_k = column k of R), the
/// group sizes, and the weighted vanishing directions of the groups alone,
/// the unit p minimising Σ w_i (n_i·p)², i.e. the eigenvectors of the A_k's
/// smallest eigenvalues, signed like d_k (d_k itself for a group of fewer
/// than two).
template <typename S = double>
struct DirectionGroups {
  std::array<Matrix3<S>, 3> information;
  std::array<int, 3> count;
  Matrix3<S> directions;
};

template <typename S = double>
DirectionGroups<S> directions_alone(const std::vector<Observation<S>>& obs, const std::vector<int>& labels,
                                        const detail::NonDeduced<Matrix3<S>>& r, const NoiseModel<S>& model) {
  DirectionGroups<S> g{{Matrix3<S>::Zero(), Matrix3<S>::Zero(), Matrix3<S>::Zero()}, {{0, 0, 0}}, r};
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const int k = labels[i] - 1;
    if (k < 0) continue;
    S res, var;
    model.residual(obs[i], r.col(k), res, var);
    add_information(g.information[std::size_t(k)], obs[i].n, var);
    ++g.count[std::size_t(k)];
  }
  for (int k = 0; k < 3; ++k) {
    if (g.count[std::size_t(k)] >= 2) g.directions.col(k) = group_vanishing_direction(g.information[std::size_t(k)], r.col(k));
  }
  return g;
}

/// Result of a refinement, before the octahedral reduction.
template <typename S = double>
struct Refined {
  Matrix3<S> r = Matrix3<S>::Identity();
  std::vector<int> labels;
  S cost = 0;  // truncated quadratic Σ min(z², t²) at the result
  Matrix3<S> covariance = Matrix3<S>::Zero();
  /// The share of `covariance` that the segments' own noise makes, the
  /// joint estimate's σ̂0² (Σ w J Jᵀ)⁻¹: without the directions' departure
  /// from orthogonality (σ_direction, fuse_directions), which a building
  /// keeps from one image of it to the next (tracker.hpp).
  Matrix3<S> statistical_covariance = Matrix3<S>::Zero();
  S sigma0 = 1;
  std::array<int, 3> support{{0, 0, 0}};
  bool ok = false;
};

/// The normal equations of the joint estimate at R for fixed labels: with
/// j = d_k × n_i (∂r/∂δ for the left error δ), the normal matrix
/// Σ j jᵀ / var r_i, the gradient Σ j r_i / var r_i, Σ r²/var and the group
/// sizes.
template <typename S = double>
struct NormalEquations {
  Matrix3<S> normal = Matrix3<S>::Zero();
  Vector3<S> gradient = Vector3<S>::Zero();
  S weighted_ss = 0;
  std::array<int, 3> support{{0, 0, 0}};
};

template <typename S = double>
NormalEquations<S> normal_equations(const std::vector<Observation<S>>& obs, const std::vector<int>& labels,
                                        const detail::NonDeduced<Matrix3<S>>& r, const NoiseModel<S>& model) {
  NormalEquations<S> eq;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const int k = labels[i] - 1;
    if (k < 0) continue;
    const Vector3<S> d = r.col(k);
    S res, var;
    model.residual(obs[i], d, res, var);
    const Vector3<S> j = d.cross(obs[i].n);
    add_information(eq.normal, j, var);
    eq.gradient += j * (res / var);
    eq.weighted_ss += res * res / var;
    ++eq.support[std::size_t(k)];
  }
  return eq;
}

/// Gauss–Newton on SO(3) for min_R Σ_k Σ_{i ∈ C_k} w_ik (n_iᵀ R e_k)² with
/// the labels fixed, w_ik = 1 / var r_ik re-evaluated each iteration; the left
/// update R ← exp([δ]×) R with r_ik(δ) ≈ r_ik + δ·(d_k × n_i). Stops after
/// `iterations`, when |δ| < 1e-13, or when the normal matrix is singular.
template <typename S = double>
Matrix3<S> gauss_newton(const std::vector<Observation<S>>& obs, const std::vector<int>& labels,
                                    Matrix3<S> r, const NoiseModel<S>& model, int iterations) {
  for (int it = 0; it < iterations; ++it) {
    const NormalEquations<S> eq = normal_equations(obs, labels, r, model);
    const Matrix3<S>& normal = eq.normal;
    Vector3<S> delta;
    if (!rotkit::detail::cholesky_solve<S, 3>(normal, -eq.gradient, delta,
                                              Tolerances<S>::singular_relative() * normal.trace())) {
      break;
    }
    if (!delta.allFinite()) break;
    r = Rotation<S>::from_rotation_vector(delta).as_matrix() * r;
    if (delta.norm() < Tolerances<S>::gauss_newton_step()) break;
  }
  return orthonormalize<S>(r).as_matrix();  // a rotation to working precision
}

/// The directions of a frame as the fusion sees them: for each direction
/// with at least two segments, the tangent basis T_k of its own vanishing
/// direction and the statistical part σ̂0² (T_kᵀ A_k T_k)⁻¹ of its
/// covariance there; `usable` when that is positive definite.
template <typename S>
struct DirectionConstraints {
  std::array<bool, 3> usable{{false, false, false}};
  std::array<Eigen::Matrix<S, 3, 2>, 3> tangent;
  std::array<Matrix2<S>, 3> statistical;
  int used = 0;
};

template <typename S>
DirectionConstraints<S> direction_constraints(const DirectionGroups<S>& groups, S sigma0) {
  DirectionConstraints<S> c;
  for (std::size_t k = 0; k < 3; ++k) {
    if (groups.count[k] < 2) continue;
    const Vector3<S> d = groups.directions.col(int(k));
    c.tangent[k] = tangent_basis(d);
    const Matrix2<S> info = c.tangent[k].transpose() * groups.information[k] * c.tangent[k];
    c.statistical[k] = sigma0 * sigma0 * info.inverse();
    if (!c.statistical[k].allFinite() || !(c.statistical[k].determinant() > 0)) continue;
    c.usable[k] = true;
    ++c.used;
  }
  return c;
}

/// The rotation q fused from the usable directions, starting at r, with each
/// direction's covariance C_k = statistical_k + sd2 I: Gauss–Newton on
/// Σ_k ρ_kᵀ C_k⁻¹ ρ_k, ρ_k = T_kᵀ q e_k; its covariance and that misclosure.
/// False when the normal equations are singular.
template <typename S>
bool fuse_rotation(const DirectionConstraints<S>& c, const Matrix3<S>& r, S sd2, Matrix3<S>& q, Matrix3<S>& cov,
                   S& misclosure) {
  std::array<Matrix2<S>, 3> weight;
  for (std::size_t k = 0; k < 3; ++k) {
    if (c.usable[k]) weight[k] = (c.statistical[k] + sd2 * Matrix2<S>::Identity()).inverse();
  }
  q = r;
  Matrix3<S> normal = Matrix3<S>::Zero();
  for (int it = 0; it < kFusionIterations; ++it) {
    normal.setZero();
    Vector3<S> gradient = Vector3<S>::Zero();
    for (std::size_t k = 0; k < 3; ++k) {
      if (!c.usable[k]) continue;
      const Vector3<S> x = q.col(int(k));
      const Vector2<S> rho = c.tangent[k].transpose() * x;
      const Eigen::Matrix<S, 2, 3> j = -c.tangent[k].transpose() * skew(x);
      normal.noalias() += j.transpose() * weight[k] * j;
      gradient.noalias() += j.transpose() * weight[k] * rho;
    }
    Vector3<S> delta;
    if (!rotkit::detail::cholesky_solve<S, 3>(normal, -gradient, delta)) return false;
    if (!delta.allFinite()) return false;
    q = Rotation<S>::from_rotation_vector(delta).as_matrix() * q;
    if (delta.norm() < Tolerances<S>::gauss_newton_step()) break;
  }
  misclosure = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    if (!c.usable[k]) continue;
    const Vector2<S> rho = c.tangent[k].transpose() * q.col(int(k));
    misclosure += rho.dot(weight[k] * rho);
  }
  cov = normal.inverse();
  return cov.allFinite();
}

/// The rotation fused from the directions found, each estimated alone (the
/// smallest eigenvector of A_k = Σ_{i∈C_k} n_i n_iᵀ / var r_i) with the
/// covariance C_k = σ̂0² (T_kᵀ A_k T_k)⁻¹ + σ_d² I in its tangent plane T_k,
/// by Gauss–Newton on min_R Σ_k ρ_kᵀ C_k⁻¹ ρ_k, ρ_k = T_kᵀ R e_k; returns
/// false (and leaves r alone) when fewer than two directions have support.
/// The covariance of the left error δ is (Σ_k J_kᵀ C_k⁻¹ J_k)⁻¹ with
/// J_k = −T_kᵀ [R e_k]×. With σ_d = 0 it is the two-stage form of the joint
/// estimate (the same to first order).
///
/// With `test_orthogonality`, the fusion is done only when the data reject
/// an exactly orthogonal triple: the misclosure Σ_k ρ_kᵀ C_k⁻¹ ρ_k at σ_d = 0,
/// χ² with 2m − 3 degrees of freedom for m directions, above its 95 %
/// quantile. Otherwise (false is returned, r left alone) the joint estimate
/// stands. Measured: on the exactly Manhattan protocol the median NEES goes
/// from 0.5 to 2.5 (χ²₃: 2.37) and the median error from 0.39° to 0.30°; on
/// the labelled YUD training segments the median NEES from 0.83 to 1.93; but
/// with LSD segments from 2.1 to 8.2 (≥ 20 px) and 2.1 to 4.7 (≥ 30 px):
/// real deviations of ~0.6° often pass the test (RefinementOptions).
template <typename S = double>
bool fuse_directions(const std::vector<Observation<S>>& obs, const std::vector<int>& labels,
                     const NoiseModel<S>& model, detail::NonDeduced<S> sigma0, detail::NonDeduced<S> direction_sigma,
                     bool test_orthogonality, Matrix3<S>& r, Matrix3<S>& covariance) {
  const DirectionConstraints<S> constraints = direction_constraints(directions_alone(obs, labels, r, model), S(sigma0));
  if (constraints.used < 2) return false;
  Matrix3<S> q, cov;
  S misclosure = 0;
  if (test_orthogonality) {
    // χ² quantiles at 95 % for the 2m − 3 = 1 or 3 degrees of freedom of m
    // = 2 or 3 directions: within them the directions are orthogonal within
    // their own precision, and the joint estimate stands
    const S quantile = S(constraints.used == 3 ? kChi2Quantile95Dof3 : kChi2Quantile95Dof1);
    if (!fuse_rotation(constraints, r, S(0), q, cov, misclosure)) return false;
    if (misclosure <= quantile) return false;
  }
  const S sd2 = S(std::pow(std::sin(direction_sigma * degree<S>()), 2));
  if (!fuse_rotation(constraints, r, sd2, q, cov, misclosure)) return false;
  r = orthonormalize<S>(q).as_matrix();
  covariance = cov;
  return true;
}

/// The frame q replaces out's when its classification costs less.
template <typename S>
void keep_if_better(Refined<S>& out, const std::vector<Observation<S>>& obs, const Matrix3<S>& q,
                    const NoiseModel<S>& model) {
  std::vector<int> labels;
  const S cost = classify(obs, q, model, labels);
  if (cost < out.cost) {
    out.r = q;
    out.cost = cost;
    out.labels = labels;
  }
}

/// Step 1 of refine: grouping by angle, |n·d| ≤ sin(tolerance), the
/// tolerance shrinking from start_tolerance_deg by kCoarseShrink, each step
/// followed by the joint estimate on its groups; the frame of lowest cost is
/// kept in `out`.
template <typename S>
void coarse_start(Refined<S>& out, const std::vector<Observation<S>>& obs, const NoiseModel<S>& model,
                  const RefinementOptions& options) {
  Matrix3<S> q = out.r;
  S tolerance = S(options.start_tolerance_deg);
  for (int step = 0; step < kCoarseSteps; ++step, tolerance /= S(kCoarseShrink)) {
    const S coarse = std::sin(tolerance * degree<S>());
    std::vector<int> coarse_labels(obs.size(), 0);
    for (std::size_t i = 0; i < obs.size(); ++i) {
      S best = coarse;
      for (int k = 0; k < 3; ++k) {
        const S a = std::abs(obs[i].n.dot(q.col(k)));
        if (a <= best && admissible(obs[i], q.col(k))) {
          best = a;
          coarse_labels[i] = k + 1;
        }
      }
    }
    q = gauss_newton(obs, coarse_labels, q, model, kCoarseIterations);
    keep_if_better(out, obs, q, model);
  }
}

/// The joint estimate (erratum 8, 4.2.2 steps 3–4) from a hypothesis R0:
///  1. A hypothesis is good to about a degree, which the statistical test of a
///     long segment (σ of a tenth of a degree) would reject; so first group
///     the segments by angle, |n·d| ≤ sin(tolerance), with the tolerance
///     shrinking from start_tolerance_deg by factors of 3, each time followed
///     by the joint estimate on those groups; the step of lowest statistical
///     cost is kept.
///  2. Each group's vanishing point alone (directions_alone), orthonormalised,
///     is kept when it lowers the cost.
///  3. Alternate classification (z-scores) and Gauss–Newton until the labels
///     no longer change.
/// The covariance of δ is σ̂0² (Σ w J Jᵀ)⁻¹ with σ̂0² = Σ w r² / ((n − 3) κ)
/// over the n inliers (1 when n ≤ 3), κ = NoiseModel::truncation.
template <typename S = double>
Refined<S> refine(const std::vector<Observation<S>>& obs, const detail::NonDeduced<Matrix3<S>>& r0, const NoiseModel<S>& model,
                      const RefinementOptions& options) {
  Refined<S> out;
  out.r = r0;
  out.cost = classify(obs, out.r, model, out.labels);
  out.ok = false;
  coarse_start(out, obs, model, options);
  {
    const Matrix3<S> p = directions_alone(obs, out.labels, out.r, model).directions;
    if (p.determinant() > S(kMinFrameDeterminant)) keep_if_better(out, obs, Matrix3<S>(orthonormalize<S>(p).as_matrix()), model);
  }
  for (int round = 0; round <= options.max_reclassifications; ++round) {
    out.r = gauss_newton(obs, out.labels, out.r, model, options.max_iterations);
    std::vector<int> labels;
    const S cost = classify(obs, out.r, model, labels);
    const bool same = labels == out.labels;
    out.labels = labels;
    out.cost = cost;
    if (same) break;
  }
  // Support, covariance and variance factor on the final labels.
  const NormalEquations<S> eq = normal_equations(obs, out.labels, out.r, model);
  const Matrix3<S>& normal = eq.normal;
  const S weighted_ss = eq.weighted_ss;
  out.support = eq.support;
  const int inliers = out.support[0] + out.support[1] + out.support[2];
  int found = 0;
  for (int s : out.support) found += s >= 2 ? 1 : 0;
  const S third = normal.trace() / 3;
  out.ok = found >= 2 && normal.determinant() > Tolerances<S>::singular_relative() * third * third * third;
  out.sigma0 = inliers > 3 ? std::sqrt(weighted_ss / (S(inliers - 3) * model.truncation)) : S(1);
  out.covariance = out.ok ? Matrix3<S>(out.sigma0 * out.sigma0 * normal.inverse())
                          : Matrix3<S>::Constant(std::numeric_limits<S>::quiet_NaN());
  out.statistical_covariance = out.covariance;
  if (out.ok && options.direction_sigma_deg > 0) {
    fuse_directions(obs, out.labels, model, out.sigma0, S(options.direction_sigma_deg),
                    options.test_orthogonality, out.r, out.covariance);
  }
  return out;
}

}  // namespace detail
}  // namespace legoland
}  // namespace rotkit
