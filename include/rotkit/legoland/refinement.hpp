#pragma once
// rotkit::legoland — the joint estimate both Manhattan estimators share
// (Förstner 1999, sec. 4.2.2 steps 3–4, docs/paper.md, erratum 8): the weighted
// vanishing point of each group, Gauss–Newton for the rotation under the
// orthogonality constraint with its covariance, and the fusion of the three
// directions when real buildings deviate from orthogonality.
//
// The evidence and the classification are in evidence.hpp, how a search
// ends in finish.hpp, the noise model in noise_model.hpp.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "rotkit/orthonormalize.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/legoland/evidence.hpp"
#include "rotkit/legoland/noise_model.hpp"
#include "rotkit/rotation.hpp"
#include "rotkit/tolerances.hpp"

namespace rotkit {
namespace legoland {
namespace detail {

/// Each direction's segments on their own (erratum 8, 4.2.2 step 3):
/// A_k = Σ_{i∈C_k} n_i n_iᵀ / var r_i (variances at d_k = column k of R), the
/// group sizes, and the weighted vanishing directions of the groups alone,
/// the unit p minimising Σ w_i (n_i·p)², i.e. the eigenvectors of the A_k's
/// smallest eigenvalues, signed like d_k (d_k itself for a group of fewer
/// than two).
struct DirectionGroups {
  std::array<Eigen::Matrix3d, 3> information;
  std::array<int, 3> count;
  Eigen::Matrix3d directions;
};

inline DirectionGroups directions_alone(const std::vector<Observation>& obs, const std::vector<int>& labels,
                                        const Eigen::Matrix3d& r, const NoiseModel& model) {
  DirectionGroups g{{Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero()}, {{0, 0, 0}}, r};
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const int k = labels[i] - 1;
    if (k < 0) continue;
    double res, var;
    model.residual(obs[i], r.col(k), res, var);
    g.information[std::size_t(k)].noalias() += obs[i].n * obs[i].n.transpose() / var;
    ++g.count[std::size_t(k)];
  }
  for (int k = 0; k < 3; ++k) {
    if (g.count[std::size_t(k)] >= 2) g.directions.col(k) = group_vanishing_direction(g.information[std::size_t(k)], r.col(k));
  }
  return g;
}

/// Result of a refinement, before the octahedral reduction.
struct Refined {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  std::vector<int> labels;
  double cost = 0;  // truncated quadratic Σ min(z², t²) at the result
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  double sigma0 = 1;
  std::array<int, 3> support{{0, 0, 0}};
  bool ok = false;
};

/// The normal equations of the joint estimate at R for fixed labels: with
/// j = d_k × n_i (∂r/∂δ for the left error δ), the normal matrix
/// Σ j jᵀ / var r_i, the gradient Σ j r_i / var r_i, Σ r²/var and the group
/// sizes.
struct NormalEquations {
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
  double weighted_ss = 0;
  std::array<int, 3> support{{0, 0, 0}};
};

inline NormalEquations normal_equations(const std::vector<Observation>& obs, const std::vector<int>& labels,
                                        const Eigen::Matrix3d& r, const NoiseModel& model) {
  NormalEquations eq;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const int k = labels[i] - 1;
    if (k < 0) continue;
    const Eigen::Vector3d d = r.col(k);
    double res, var;
    model.residual(obs[i], d, res, var);
    const Eigen::Vector3d j = d.cross(obs[i].n);
    eq.normal.noalias() += j * j.transpose() / var;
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
inline Eigen::Matrix3d gauss_newton(const std::vector<Observation>& obs, const std::vector<int>& labels,
                                    Eigen::Matrix3d r, const NoiseModel& model, int iterations) {
  for (int it = 0; it < iterations; ++it) {
    const NormalEquations eq = normal_equations(obs, labels, r, model);
    const Eigen::Matrix3d& normal = eq.normal;
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(normal);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > LegolandTolerances::singular_relative() * normal.trace())) break;
    const Eigen::Vector3d delta = -ldlt.solve(eq.gradient);
    if (!delta.allFinite()) break;
    r = Rotationd::from_rotation_vector(delta).as_matrix() * r;
    if (delta.norm() < LegolandTolerances::gauss_newton_step()) break;
  }
  return orthonormalize<double>(r).as_matrix();  // a rotation to working precision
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
inline bool fuse_directions(const std::vector<Observation>& obs, const std::vector<int>& labels,
                            const NoiseModel& model, double sigma0, double direction_sigma, bool test_orthogonality,
                            Eigen::Matrix3d& r, Eigen::Matrix3d& covariance) {
  const DirectionGroups groups = directions_alone(obs, labels, r, model);
  std::array<bool, 3> usable{{false, false, false}};
  std::array<Eigen::Matrix<double, 3, 2>, 3> tangent;
  std::array<Eigen::Matrix2d, 3> statistical;  // σ̂0² (T_kᵀ A_k T_k)⁻¹
  int used = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    if (groups.count[k] < 2) continue;
    const Eigen::Vector3d d = groups.directions.col(int(k));
    tangent[k].col(0) = d.unitOrthogonal();
    tangent[k].col(1) = d.cross(tangent[k].col(0));
    const Eigen::Matrix2d info = tangent[k].transpose() * groups.information[k] * tangent[k];
    statistical[k] = sigma0 * sigma0 * info.inverse();
    if (!statistical[k].allFinite() || !(statistical[k].determinant() > 0)) continue;
    usable[k] = true;
    ++used;
  }
  if (used < 2) return false;
  // the fused rotation q, its covariance and the misclosure Σ ρᵀ C⁻¹ ρ at σ_d²
  auto fuse_at = [&](double sd2, Eigen::Matrix3d& q, Eigen::Matrix3d& cov, double& misclosure) {
    std::array<Eigen::Matrix2d, 3> weight;
    for (std::size_t k = 0; k < 3; ++k) {
      if (usable[k]) weight[k] = (statistical[k] + sd2 * Eigen::Matrix2d::Identity()).inverse();
    }
    q = r;
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
    for (int it = 0; it < 8; ++it) {
      normal.setZero();
      Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
      for (std::size_t k = 0; k < 3; ++k) {
        if (!usable[k]) continue;
        const Eigen::Vector3d x = q.col(int(k));
        const Eigen::Vector2d rho = tangent[k].transpose() * x;
        const Eigen::Matrix<double, 2, 3> j = -tangent[k].transpose() * skew(x);
        normal.noalias() += j.transpose() * weight[k] * j;
        gradient.noalias() += j.transpose() * weight[k] * rho;
      }
      const Eigen::LDLT<Eigen::Matrix3d> ldlt(normal);
      if (ldlt.info() != Eigen::Success) return false;
      const Eigen::Vector3d delta = -ldlt.solve(gradient);
      if (!delta.allFinite()) return false;
      q = Rotationd::from_rotation_vector(delta).as_matrix() * q;
      if (delta.norm() < LegolandTolerances::gauss_newton_step()) break;
    }
    misclosure = 0;
    for (std::size_t k = 0; k < 3; ++k) {
      if (!usable[k]) continue;
      const Eigen::Vector2d rho = tangent[k].transpose() * q.col(int(k));
      misclosure += rho.dot(weight[k] * rho);
    }
    cov = normal.inverse();
    return cov.allFinite();
  };
  Eigen::Matrix3d q, cov;
  double misclosure = 0;
  if (test_orthogonality) {
    // χ² quantiles at 95 % for the 2m − 3 = 1 or 3 degrees of freedom of m
    // = 2 or 3 directions: within them the directions are orthogonal within
    // their own precision, and the joint estimate stands
    const double quantile = used == 3 ? 7.815 : 3.841;
    if (!fuse_at(0, q, cov, misclosure)) return false;
    if (misclosure <= quantile) return false;
  }
  if (!fuse_at(std::pow(std::sin(direction_sigma * kDegree), 2), q, cov, misclosure)) return false;
  r = orthonormalize<double>(q).as_matrix();
  covariance = cov;
  return true;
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
inline Refined refine(const std::vector<Observation>& obs, const Eigen::Matrix3d& r0, const NoiseModel& model,
                      const RefinementOptions& options) {
  Refined out;
  out.r = r0;
  out.cost = classify(obs, out.r, model, out.labels);
  out.ok = false;
  auto keep_if_better = [&](const Eigen::Matrix3d& q) {
    std::vector<int> labels;
    const double cost = classify(obs, q, model, labels);
    if (cost < out.cost) {
      out.r = q;
      out.cost = cost;
      out.labels = labels;
    }
  };
  {
    Eigen::Matrix3d q = out.r;
    double tolerance = options.start_tolerance_deg;
    for (int step = 0; step < 3; ++step, tolerance /= 3) {
      const double coarse = std::sin(tolerance * kDegree);
      std::vector<int> coarse_labels(obs.size(), 0);
      for (std::size_t i = 0; i < obs.size(); ++i) {
        double best = coarse;
        for (int k = 0; k < 3; ++k) {
          const double a = std::abs(obs[i].n.dot(q.col(k)));
          if (a <= best && admissible(obs[i], q.col(k))) {
            best = a;
            coarse_labels[i] = k + 1;
          }
        }
      }
      q = gauss_newton(obs, coarse_labels, q, model, 5);
      keep_if_better(q);
    }
  }
  {
    const Eigen::Matrix3d p = directions_alone(obs, out.labels, out.r, model).directions;
    if (p.determinant() > 0.5) keep_if_better(orthonormalize<double>(p).as_matrix());
  }
  for (int round = 0; round <= options.max_reclassifications; ++round) {
    out.r = gauss_newton(obs, out.labels, out.r, model, options.max_iterations);
    std::vector<int> labels;
    const double cost = classify(obs, out.r, model, labels);
    const bool same = labels == out.labels;
    out.labels = labels;
    out.cost = cost;
    if (same) break;
  }
  // Support, covariance and variance factor on the final labels.
  const NormalEquations eq = normal_equations(obs, out.labels, out.r, model);
  const Eigen::Matrix3d& normal = eq.normal;
  const double weighted_ss = eq.weighted_ss;
  out.support = eq.support;
  const int inliers = out.support[0] + out.support[1] + out.support[2];
  int found = 0;
  for (int s : out.support) found += s >= 2 ? 1 : 0;
  const double third = normal.trace() / 3;
  out.ok = found >= 2 && normal.determinant() > LegolandTolerances::singular_relative() * third * third * third;
  out.sigma0 = inliers > 3 ? std::sqrt(weighted_ss / ((inliers - 3) * model.truncation)) : 1.0;
  out.covariance = out.ok ? Eigen::Matrix3d(out.sigma0 * out.sigma0 * normal.inverse())
                          : Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
  if (out.ok && options.direction_sigma_deg > 0) {
    fuse_directions(obs, out.labels, model, out.sigma0, options.direction_sigma_deg,
                    options.test_orthogonality, out.r, out.covariance);
  }
  return out;
}

}  // namespace detail
}  // namespace legoland
}  // namespace rotkit
