#pragma once
// The frame fit that the self-calibration, the Atlanta world and the
// propagation of c's uncertainty share (the paper's 4.1.2 grown): each
// group's free vanishing direction with its covariance (free_point), the
// frame R (and c) fitted to them and to the horizontal directions beyond
// the frame (fit_frame; its orthogonality tested, fit_frame_tested), the one
// rule by which an estimate offers those directions
// (horizontal_free_points), and c's share of a rotation's covariance.

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <vector>

#include "rotkit/constants.hpp"
#include "rotkit/detail/cholesky.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/detail/noise_model.hpp"
#include "rotkit/legoland/detail/statistics.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/rotation.hpp"
#include "rotkit/legoland/tolerances.hpp"

namespace rotkit {
namespace legoland {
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
/// Free vanishing direction of one group at the principal distance it was
/// computed with, and its 3×3 covariance in the direction's tangent plane
/// (σ̂0² (Σ w (n·t_a)(n·t_b))⁻¹ in the eigenbasis t_a, t_b of the group's
/// information).
template <typename S = double>
struct FreePoint {
  Vector3<S> direction;
  Matrix3<S> covariance;
};

/// One group's free vanishing direction and its covariance. The group of
/// the constrained estimate (label k + 1) seeds the point; then
/// the point is refitted to the segments consistent with it alone (|z| ≤ the
/// inlier threshold, admissible) among the group and the background, so
/// that a wrong c, which bends the constrained directions and starves a
/// group, does not bias the point; segments of the other groups stay theirs.
/// At most `rounds` fits; the last one is of the segments it reports (the
/// membership is not changed after it), so the direction, its covariance and
/// the variance factor all describe the same segments.
template <typename S = double>
bool free_point(const std::vector<Observation<S>>& obs, const std::vector<int>& labels, int k,
                const detail::NonDeduced<Vector3<S>>& d0, const NoiseModel<S>& model, FreePoint<S>& out,
                int rounds = kFreePointRounds) {
  std::vector<char> member(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) member[i] = labels[i] == k + 1;
  Vector3<S> d = d0;
  Eigen::SelfAdjointEigenSolver<Matrix3<S>> eig;
  int count = 0;
  for (int round = 0; round < rounds; ++round) {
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
    if (round + 1 == rounds) break;  // no fit would follow a change of members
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

/// A free direction's residual at the principal distance c = c0 / s: the
/// free point fixes the image point K0 p, so at c its direction is
/// p(c) = N(A p), A = diag(s, s, 1) (the principal point cancels). For a
/// model direction x: ρ = Tᵀ x in the tangent basis T of p(c), its weight
/// (Tᵀ Σ(c) T + σ_d² I)⁻¹ with Σ(c) the free direction's covariance carried
/// through N(A ·), and ∂ρ/∂t = −Tᵀ ∂p/∂t for t = ln c.
template <typename S = double>
struct DirectionResidual {
  Eigen::Matrix<S, 2, 3> tangent_t;  ///< Tᵀ
  Vector2<S> rho;
  Matrix2<S> weight;
  Vector2<S> d_t;  ///< ∂ρ/∂t
};

template <typename S = double>
DirectionResidual<S> direction_residual(const FreePoint<S>& point, const Vector3<S>& x, S scale, S sd2) {
  const Vector3<S>& p = point.direction;
  const Vector3<S> u(scale * p.x(), scale * p.y(), p.z());
  const S length = u.norm();
  const Vector3<S> d = u / length;
  const Matrix3<S> project = Matrix3<S>::Identity() - d * d.transpose();
  const Matrix3<S> jacobian = project * Vector3<S>(scale, scale, 1).asDiagonal() / length;  // ∂N(Au)/∂p
  const Vector3<S> p_t = project * Vector3<S>(-scale * p.x(), -scale * p.y(), 0) / length;
  DirectionResidual<S> out;
  out.tangent_t = tangent_basis(d).transpose();
  const Matrix2<S> cov =
      out.tangent_t * jacobian * point.covariance * jacobian.transpose() * out.tangent_t.transpose() +
      sd2 * Matrix2<S>::Identity();
  out.weight = cov.inverse();
  out.rho = out.tangent_t * x;
  out.d_t = -out.tangent_t * p_t;
  return out;
}

/// The 99 % quantile of χ² with `dof` degrees of freedom.
inline double chi2_quantile_99(int dof) { return chi2_quantile(double(dof), kNormalQuantile99); }

/// A fit of fit_frame.
template <typename S = double>
struct FrameFit {
  bool ok = false;
  Matrix3<S> r;
  S t = 0;
  Matrix4<S> normal = Matrix4<S>::Zero();
  S misclosure = 0;       ///< Σ ρᵀWρ
  int redundancy = 0;     ///< observations − parameters
  int finite = 0;         ///< directions used whose vanishing point is finite
  std::vector<char> kept; ///< per other direction: used in the final fit
  std::vector<S> angles;  ///< per other direction: φ_j (kept ones)
  /// fit_frame_unorthogonal: whether the freed horizontal column survived
  /// the fit's test of the directions beyond the frame
  bool freed_kept = false;
};

/// The variance factor of a fit: max(1, Σ ρᵀWρ / redundancy) (a scatter
/// beyond the weights widens the σ, a lucky fit does not narrow them); 1
/// without redundancy.
template <typename S = double>
S variance_factor(const FrameFit<S>& fit) {
  return fit.redundancy > 0 ? std::max(S(1), fit.misclosure / S(fit.redundancy)) : S(1);
}

/// One round of fit_frame: Gauss–Newton from fit's start (fit.r, fit.t,
/// fit.angles) on the frame's free points and the kept others, each angle
/// φ_j eliminated by its Schur complement; fills fit.normal and
/// fit.misclosure, and gives each kept other's χ² at the end. Not solved
/// (and no χ²) when a step cannot be (a singular system, a direction
/// without weight), at whichever iteration.
template <typename S>
struct FrameSteps {
  bool solved = false;
  std::vector<S> chi2;
};

/// The normal equations of one Gauss–Newton iteration of frame_gauss_newton
/// at fit's current r, t and angles: the 4 × 4 system of the rotation's
/// small turn and ln c after the angles' elimination (their Schur
/// complements), each angle's own block kept for its back substitution,
/// the misclosure, and each kept other's χ². Not ok when an angle has no
/// weight.
template <typename S>
struct FrameNormalEquations {
  bool ok = true;
  Matrix4<S> normal = Matrix4<S>::Zero();
  Vector4<S> gradient = Vector4<S>::Zero();
  std::vector<Vector4<S>> coupling;
  std::vector<S> own, own_gradient, chi2;
  S misclosure = 0;
};

template <typename S>
FrameNormalEquations<S> frame_normal_equations(const FrameFit<S>& fit, const std::array<FreePoint<S>, 3>& points,
                                               const std::array<bool, 3>& have,
                                               const std::vector<FreePoint<S>>& others, int vertical, S sd2) {
  FrameNormalEquations<S> out;
  out.coupling.assign(others.size(), Vector4<S>::Zero());
  out.own.assign(others.size(), S(1));
  out.own_gradient.assign(others.size(), S(0));
  out.chi2.assign(others.size(), S(0));
  const int a = (vertical + 1) % 3, b = (vertical + 2) % 3;
  const S scale = std::exp(-fit.t);  // s = c0 / c
  auto jacobian_of = [](const DirectionResidual<S>& res, const Vector3<S>& x) {
    Eigen::Matrix<S, 2, 4> j;
    j.template leftCols<3>() = -res.tangent_t * skew(x);
    j.col(3) = res.d_t;
    return j;
  };
  for (std::size_t k = 0; k < 3; ++k) {
    if (!have[k]) continue;
    const Vector3<S> x = fit.r.col(int(k));
    const DirectionResidual<S> res = direction_residual(points[k], x, scale, sd2);
    const Eigen::Matrix<S, 2, 4> j = jacobian_of(res, x);
    out.normal.noalias() += j.transpose() * res.weight * j;
    out.gradient.noalias() += j.transpose() * res.weight * res.rho;
    out.misclosure += res.rho.dot(res.weight * res.rho);
  }
  for (std::size_t j = 0; j < others.size(); ++j) {
    if (!fit.kept[j]) continue;
    const S phi = fit.angles[j];
    const Vector3<S> x = std::cos(phi) * fit.r.col(a) + std::sin(phi) * fit.r.col(b);
    const Vector3<S> x_phi = -std::sin(phi) * fit.r.col(a) + std::cos(phi) * fit.r.col(b);
    const DirectionResidual<S> res = direction_residual(others[j], x, scale, sd2);
    const Eigen::Matrix<S, 2, 4> jx = jacobian_of(res, x);
    const Vector2<S> jp = res.tangent_t * x_phi;
    const Vector2<S> wjp = res.weight * jp;
    out.normal.noalias() += jx.transpose() * res.weight * jx;
    out.gradient.noalias() += jx.transpose() * res.weight * res.rho;
    out.coupling[j] = jx.transpose() * wjp;
    out.own[j] = jp.dot(wjp);
    out.own_gradient[j] = wjp.dot(res.rho);
    out.chi2[j] = res.rho.dot(res.weight * res.rho);
    out.misclosure += out.chi2[j];
    if (!(out.own[j] > 0)) {
      out.ok = false;
      return out;
    }
    out.normal.noalias() -= out.coupling[j] * out.coupling[j].transpose() / out.own[j];
    out.gradient.noalias() -= out.coupling[j] * (out.own_gradient[j] / out.own[j]);
  }
  return out;
}

template <typename S>
FrameSteps<S> frame_gauss_newton(FrameFit<S>& fit, const std::array<FreePoint<S>, 3>& points,
                                 const std::array<bool, 3>& have, const std::vector<FreePoint<S>>& others,
                                 int vertical, S sd2, bool estimate_c) {
  FrameSteps<S> out;
  out.chi2.assign(others.size(), S(0));
  for (int it = 0; it < kDistanceFitIterations; ++it) {
    FrameNormalEquations<S> eq = frame_normal_equations(fit, points, have, others, vertical, sd2);
    if (!eq.ok) return FrameSteps<S>{};
    fit.misclosure = eq.misclosure;
    out.chi2 = std::move(eq.chi2);
    if (!estimate_c) {
      eq.normal.template topRightCorner<3, 1>().setZero();
      eq.normal.template bottomLeftCorner<1, 3>().setZero();
      eq.normal(3, 3) = 1;
      eq.gradient(3) = 0;
    }
    fit.normal = eq.normal;
    Vector4<S> step;
    if (!rotkit::detail::cholesky_solve<S, 4>(eq.normal, -eq.gradient, step) || !step.allFinite()) {
      return FrameSteps<S>{};
    }
    S angle_steps = 0;
    for (std::size_t j = 0; j < others.size(); ++j) {
      if (!fit.kept[j]) continue;
      const S dphi = -(eq.own_gradient[j] + eq.coupling[j].dot(step)) / eq.own[j];
      fit.angles[j] += dphi;
      angle_steps += dphi * dphi;
    }
    fit.r = Rotation<S>::from_rotation_vector(step.template head<3>()).as_matrix() * fit.r;
    fit.t += std::clamp(step(3), S(-kMaxLogDistanceStep), S(kMaxLogDistanceStep));
    out.solved = true;
    if (step.squaredNorm() + angle_steps < Tolerances<S>::gauss_newton_step() * Tolerances<S>::gauss_newton_step()) {
      break;
    }
  }
  return out;
}

/// The frame R (and c) fitted to free directions: the frame's three
/// (`points`, where `have`) as R's columns, and `others`, directions of an
/// Atlanta world's further horizontal structures, each as
/// R (cos φ_j e_a + sin φ_j e_b) in the plane ⊥ the vertical column
/// `vertical` (e_a, e_b the other two columns) with an angle φ_j of its own.
/// Gauss–Newton in (δ, t = ln c, φ): ρ_k as in DirectionResidual,
/// ∂ρ/∂δ = −Tᵀ [x]×, ∂ρ/∂φ_j = Tᵀ R (−sin φ_j e_a + cos φ_j e_b); each φ_j
/// is eliminated by its Schur complement, so the system solved stays 4×4.
/// t starts at `t0` (c = c0 e^t0, c0 the free points' c) and is held there
/// unless `estimate_c`. The other directions are tested
/// against the fit of the frame alone: each adds two observations and one
/// parameter, so being horizontal raises Σ ρᵀWρ by a χ² with as many
/// degrees of freedom as there are others; when the rise exceeds its 99 %
/// quantile (a roof's or a ramp's direction is not horizontal), the other
/// direction that misfits most leaves and the fit is repeated. `normal` is the
/// normal matrix of (δ, t) with the angles eliminated (t's row and column
/// unit and uncoupled when c is not estimated).
template <typename S = double>
FrameFit<S> fit_frame(const std::array<FreePoint<S>, 3>& points, const std::array<bool, 3>& have,
                      const std::vector<FreePoint<S>>& others, const Matrix3<S>& r0, int vertical,
                      detail::NonDeduced<S> direction_sigma, bool estimate_c, detail::NonDeduced<S> t0 = 0) {
  FrameFit<S> fit;
  const S sd2 = direction_sigma * direction_sigma;
  const int a = (vertical + 1) % 3, b = (vertical + 2) % 3;
  fit.kept.assign(others.size(), 1);
  fit.angles.assign(others.size(), S(0));
  // the frame alone, against which the others' rise is tested (once)
  std::optional<FrameFit<S>> alone;
  for (;;) {
    fit.r = r0;
    fit.t = t0;
    for (std::size_t j = 0; j < others.size(); ++j) {
      const Vector3<S>& p = others[j].direction;
      fit.angles[j] = std::atan2(p.dot(r0.col(b)), p.dot(r0.col(a)));
    }
    int used = 0;
    fit.finite = 0;
    auto count = [&](const FreePoint<S>& point) {
      ++used;
      if (std::abs(point.direction.z()) > Tolerances<S>::finite_vanishing_point()) ++fit.finite;
    };
    for (std::size_t k = 0; k < 3; ++k) {
      if (have[k]) count(points[k]);
    }
    int kept = 0;
    for (std::size_t j = 0; j < others.size(); ++j) {
      if (fit.kept[j]) {
        count(others[j]);
        ++kept;
      }
    }
    if (used < 2 || (estimate_c && fit.finite < 2)) return fit;
    const FrameSteps<S> steps = frame_gauss_newton(fit, points, have, others, vertical, sd2, estimate_c);
    if (!steps.solved) return fit;
    const std::vector<S>& chi2 = steps.chi2;
    if (kept > 0) {
      if (!alone) {
        alone = fit_frame(points, have, std::vector<FreePoint<S>>{}, r0, vertical, direction_sigma, estimate_c, t0);
      }
      if (!alone->ok) return fit;
      if (fit.misclosure - alone->misclosure > S(chi2_quantile_99(kept))) {
        std::size_t worst = others.size();
        for (std::size_t j = 0; j < others.size(); ++j) {
          if (fit.kept[j] && (worst == others.size() || chi2[j] > chi2[worst])) worst = j;
        }
        fit.kept[worst] = 0;
        continue;
      }
    }
    fit.redundancy = 2 * used - 3 - (estimate_c ? 1 : 0) - kept;
    fit.ok = fit.r.allFinite() && std::isfinite(fit.t);
    return fit;
  }
}

/// The frame's second horizontal column (⊥ `vertical`) taken out of the
/// rigid frame and offered as one more horizontal direction with an angle
/// of its own: the fit of the same directions without the frame's
/// orthogonality of its two horizontal columns (`kept` and `angles` of the
/// others only; FrameFit::freed_kept whether the freed column survived the
/// fit's test). Not ok when the frame lacks one of them.
template <typename S = double>
FrameFit<S> fit_frame_unorthogonal(const std::array<FreePoint<S>, 3>& points, const std::array<bool, 3>& have,
                                   const std::vector<FreePoint<S>>& others, const Matrix3<S>& r0, int vertical,
                                   detail::NonDeduced<S> direction_sigma, bool estimate_c,
                                   detail::NonDeduced<S> t0 = 0) {
  const std::size_t a = std::size_t((vertical + 1) % 3), b = std::size_t((vertical + 2) % 3);
  if (!have[a] || !have[b]) return FrameFit<S>{};
  std::array<bool, 3> without = have;
  without[b] = false;
  std::vector<FreePoint<S>> freed = others;
  freed.push_back(points[b]);
  FrameFit<S> free = fit_frame(points, without, freed, r0, vertical, direction_sigma, estimate_c, t0);
  free.freed_kept = free.kept.back();
  free.kept.pop_back();
  free.angles.pop_back();
  return free;
}

/// The fits of fit_frame_tested: the rigid frame's, the one without the
/// frame's orthogonality (fit_frame_unorthogonal; not ok where it was not
/// needed), and which of the two stands.
template <typename S = double>
struct TestedFrameFit {
  FrameFit<S> rigid, unorthogonal;
  bool orthogonal = true;  ///< the frame's orthogonality stands: rigid is the fit
  const FrameFit<S>& fit() const { return orthogonal ? rigid : unorthogonal; }
};

/// fit_frame, with the frame's own orthogonality tested: the two horizontal
/// columns of the frame may be two buildings at an angle near 90° rather
/// than one, so the second is also fitted with an angle of its own
/// (fit_frame_unorthogonal); when that lowers Σ ρᵀWρ by more than the 99 %
/// quantile of χ² with one degree of freedom, the frame's orthogonality is
/// rejected and the freer fit is the one that stands.
template <typename S = double>
TestedFrameFit<S> fit_frame_tested(const std::array<FreePoint<S>, 3>& points, const std::array<bool, 3>& have,
                                   const std::vector<FreePoint<S>>& others, const Matrix3<S>& r0, int vertical,
                                   detail::NonDeduced<S> direction_sigma, bool estimate_c) {
  TestedFrameFit<S> out;
  out.rigid = fit_frame(points, have, others, r0, vertical, direction_sigma, estimate_c);
  if (!out.rigid.ok) return out;
  out.unorthogonal = fit_frame_unorthogonal(points, have, others, r0, vertical, direction_sigma, estimate_c);
  out.orthogonal = !(out.unorthogonal.ok && out.unorthogonal.freed_kept &&
                     out.rigid.misclosure - out.unorthogonal.misclosure > S(chi2_quantile_99(1)));
  return out;
}

/// The information of a fit on t = ln c: the Schur complement
/// N_tt − N_tδ N_δδ⁻¹ N_δt of its normal matrix (Var t = v / it); 0 when
/// the fit failed or t is not observable.
template <typename S = double>
S distance_information(const FrameFit<S>& fit) {
  if (!fit.ok) return S(0);
  const Matrix3<S> rotation_block = fit.normal.template topLeftCorner<3, 3>();
  const Vector3<S> coupling = fit.normal.template topRightCorner<3, 1>();
  Vector3<S> solved;
  if (!rotkit::detail::cholesky_solve<S, 3>(rotation_block, coupling, solved)) return S(0);
  const S information = fit.normal(3, 3) - coupling.dot(solved);
  return information > Tolerances<S>::singular_relative() * fit.normal(3, 3) ? information : S(0);
}

/// The free points of the frame's three groups (free_point), where the
/// group has kMinGroupSupport segments. In the fit of c (`at_trial_c`) a
/// group starved by a wrong c takes no part either (below
/// 1/kGroupShareDivisor of the largest group's support). At the final c
/// (the Atlanta fit) neither does one that does not beat chance on its own
/// (its log10 NFA above `max_log10_nfa`: the frame's orthogonality gave it
/// its segments, its own point is clutter's); at a trial c that test would
/// drop the true groups a wrong c starves. `labels` per observation.
template <typename S = double>
std::array<bool, 3> frame_free_points(const std::vector<Observation<S>>& obs, const std::vector<int>& labels,
                                      const BasicManhattanEstimate<S>& estimate, const NoiseModel<S>& model,
                                      bool at_trial_c, double max_log10_nfa, std::array<FreePoint<S>, 3>& points) {
  const Matrix3<S> r = estimate.rotation.as_matrix();
  std::array<bool, 3> have{};
  const int largest = *std::max_element(estimate.support.begin(), estimate.support.end());
  const int least = at_trial_c ? std::max(kMinGroupSupport, largest / kGroupShareDivisor) : kMinGroupSupport;
  for (std::size_t k = 0; k < 3; ++k) {
    have[k] = estimate.support[k] >= least && (at_trial_c || !(estimate.direction_log10_nfa[k] > S(max_log10_nfa))) &&
              free_point(obs, labels, int(k), r.col(int(k)), model, points[k]);
  }
  return have;
}

/// A direction outside the frame is offered to the fit of c as horizontal
/// when it is within this angle of the plane ⊥ the vertical at the current
/// c (a wrong c tilts it by a few degrees; kHorizontalChi2 then decides).
constexpr double kHorizontalGateDeg = 15.0;

/// The step h of the central differences in c: σ_c, at most half of c.
template <typename S>
S principal_distance_step(S c, S sigma) {
  return std::min<S>(sigma, S(0.5) * c);
}

/// A parameter's share of a rotation's covariance (c, the distortion κ):
/// σ² J Jᵀ, with J = ∂δ/∂p (the left error per unit of p) by central
/// differences of the rotations fitted at p ± h. (A first-order propagation
/// that treats p as known to σ, independent of the rotation's own errors.)
template <typename S>
Matrix3<S> parameter_covariance(const Rotation<S>& plus, const Rotation<S>& minus, S h, S sigma) {
  const Vector3<S> j = (plus * minus.inverse()).as_rotation_vector() / (2 * h);
  return sigma * sigma * j * j.transpose();
}

/// The horizontal directions beyond the frame that an estimate offers, as
/// free points, and which of its other_directions each is.
template <typename S>
struct OfferedDirections {
  std::vector<FreePoint<S>> points;
  std::vector<std::size_t> source;
};

/// The support a group of the frame needs at a trial c (frame_free_points):
/// kMinGroupSupport segments and 1/kGroupShareDivisor of the largest
/// group's.
template <typename S>
int group_support_at_trial_c(const BasicManhattanEstimate<S>& estimate) {
  return std::max(kMinGroupSupport,
                  *std::max_element(estimate.support.begin(), estimate.support.end()) / kGroupShareDivisor);
}

/// The free points of the estimate's other directions that are horizontal
/// (within kHorizontalGateDeg of the plane ⊥ `up`) and have at least
/// `least` segments, each refitted like a group of the frame (free_point)
/// on its own segments (labelled 4, past the frame's 1–3) and the
/// background, the other directions' segments included: each is a
/// hypothesis of its own, whatever the order of the others. The
/// one rule of both callers, which differ in `least`: the self-calibration
/// asks group_support_at_trial_c (measured with kMinGroupSupport alone: on
/// the YUD training half, LSD ≥ 20 px, the small directions of Manhattan
/// scenes' clutter moved c's median error from 4.4 % to 4.8 % without EXIF
/// and 2.5 % to 3.2 % with it, while the Eurasian Cities training images
/// gained 0.011 of horizon AUC); the Atlanta fit at a known c asks
/// kMinGroupSupport.
template <typename S = double>
OfferedDirections<S> horizontal_free_points(const std::vector<Observation<S>>& obs, const std::vector<int>& labels,
                                            const BasicManhattanEstimate<S>& estimate, const Vector3<S>& up,
                                            const NoiseModel<S>& model, int least) {
  OfferedDirections<S> out;
  const S gate = S(std::sin(kHorizontalGateDeg * kDegree));
  // input index → observation index
  std::vector<int> position(estimate.labels.size(), -1);
  for (std::size_t i = 0; i < obs.size(); ++i) position[std::size_t(obs[i].index)] = int(i);
  for (std::size_t j = 0; j < estimate.other_directions.size(); ++j) {
    const BasicOtherDirection<S>& other = estimate.other_directions[j];
    if (int(other.segments.size()) < least || std::abs(other.direction.dot(up)) > gate) continue;
    std::vector<int> with = labels;
    for (const int i : other.segments) {
      if (position[std::size_t(i)] >= 0) with[std::size_t(position[std::size_t(i)])] = 4;
    }
    FreePoint<S> point;
    if (free_point(obs, with, 3, other.direction, model, point)) {
      out.points.push_back(point);
      out.source.push_back(j);
    }
  }
  return out;
}

}  // namespace detail
}  // namespace legoland
}  // namespace rotkit
