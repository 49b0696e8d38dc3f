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
#include "rotkit/legoland/horizon.hpp"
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
  int vanishing_points = 0; ///< finite free vanishing points used (2 or more)
  int horizontal = 0;       ///< of them, horizontal directions outside the frame (Atlanta world)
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

/// The 99 % quantile of χ² with `dof` degrees of freedom (Wilson–Hilferty:
/// within 1 % from 1 degree of freedom on).
inline double chi2_quantile_99(int dof) {
  const double k = std::max(1, dof), z = 2.326348;  // the normal 99 % quantile
  const double a = 2 / (9 * k);
  return k * std::pow(1 - a + z * std::sqrt(a), 3);
}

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

template <typename S>
FrameSteps<S> frame_gauss_newton(FrameFit<S>& fit, const std::array<FreePoint<S>, 3>& points,
                                 const std::array<bool, 3>& have, const std::vector<FreePoint<S>>& others,
                                 int vertical, S sd2, bool estimate_c) {
  FrameSteps<S> out;
  out.chi2.assign(others.size(), S(0));
  std::vector<S>& chi2 = out.chi2;
  const int a = (vertical + 1) % 3, b = (vertical + 2) % 3;
  for (int it = 0; it < kDistanceFitIterations; ++it) {
    const S scale = std::exp(-fit.t);  // s = c0 / c
    Matrix4<S> normal = Matrix4<S>::Zero();
    Vector4<S> gradient = Vector4<S>::Zero();
    fit.misclosure = 0;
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
      normal.noalias() += j.transpose() * res.weight * j;
      gradient.noalias() += j.transpose() * res.weight * res.rho;
      fit.misclosure += res.rho.dot(res.weight * res.rho);
    }
    // each angle's own block, kept for its back substitution
    std::vector<Vector4<S>> coupling(others.size(), Vector4<S>::Zero());
    std::vector<S> own(others.size(), S(1)), own_gradient(others.size(), S(0));
    for (std::size_t j = 0; j < others.size(); ++j) {
      if (!fit.kept[j]) continue;
      const S phi = fit.angles[j];
      const Vector3<S> x = std::cos(phi) * fit.r.col(a) + std::sin(phi) * fit.r.col(b);
      const Vector3<S> x_phi = -std::sin(phi) * fit.r.col(a) + std::cos(phi) * fit.r.col(b);
      const DirectionResidual<S> res = direction_residual(others[j], x, scale, sd2);
      const Eigen::Matrix<S, 2, 4> jx = jacobian_of(res, x);
      const Vector2<S> jp = res.tangent_t * x_phi;
      const Vector2<S> wjp = res.weight * jp;
      normal.noalias() += jx.transpose() * res.weight * jx;
      gradient.noalias() += jx.transpose() * res.weight * res.rho;
      coupling[j] = jx.transpose() * wjp;
      own[j] = jp.dot(wjp);
      own_gradient[j] = wjp.dot(res.rho);
      chi2[j] = res.rho.dot(res.weight * res.rho);
      fit.misclosure += chi2[j];
      if (!(own[j] > 0)) return FrameSteps<S>{};
      normal.noalias() -= coupling[j] * coupling[j].transpose() / own[j];
      gradient.noalias() -= coupling[j] * (own_gradient[j] / own[j]);
    }
    if (!estimate_c) {
      normal.template topRightCorner<3, 1>().setZero();
      normal.template bottomLeftCorner<1, 3>().setZero();
      normal(3, 3) = 1;
      gradient(3) = 0;
    }
    fit.normal = normal;
    Vector4<S> step;
    if (!rotkit::detail::cholesky_solve<S, 4>(normal, -gradient, step) || !step.allFinite()) return FrameSteps<S>{};
    S angle_steps = 0;
    for (std::size_t j = 0; j < others.size(); ++j) {
      if (!fit.kept[j]) continue;
      const S dphi = -(own_gradient[j] + coupling[j].dot(step)) / own[j];
      fit.angles[j] += dphi;
      angle_steps += dphi * dphi;
    }
    fit.r = Rotation<S>::from_rotation_vector(step.template head<3>()).as_matrix() * fit.r;
    fit.t += std::clamp(step(3), S(-kMaxLogDistanceStep), S(kMaxLogDistanceStep));
    out.solved = true;
    if (step.squaredNorm() + angle_steps < LegolandTolerances::gauss_newton_step() * LegolandTolerances::gauss_newton_step()) {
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
      if (std::abs(point.direction.z()) > LegolandTolerances::finite_vanishing_point()) ++fit.finite;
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
/// others only; `freed_kept` whether the freed column survived the fit's
/// test). Not ok when the frame lacks one of them.
template <typename S = double>
FrameFit<S> fit_frame_unorthogonal(const std::array<FreePoint<S>, 3>& points, const std::array<bool, 3>& have,
                                   const std::vector<FreePoint<S>>& others, const Matrix3<S>& r0, int vertical,
                                   detail::NonDeduced<S> direction_sigma, bool estimate_c,
                                   detail::NonDeduced<S> t0 = 0, bool* freed_kept = nullptr) {
  const std::size_t a = std::size_t((vertical + 1) % 3), b = std::size_t((vertical + 2) % 3);
  if (!have[a] || !have[b]) return FrameFit<S>{};
  std::array<bool, 3> without = have;
  without[b] = false;
  std::vector<FreePoint<S>> freed = others;
  freed.push_back(points[b]);
  FrameFit<S> free = fit_frame(points, without, freed, r0, vertical, direction_sigma, estimate_c, t0);
  if (freed_kept) *freed_kept = free.kept.back();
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
  bool freed_kept = false;
  out.unorthogonal =
      fit_frame_unorthogonal(points, have, others, r0, vertical, direction_sigma, estimate_c, S(0), &freed_kept);
  out.orthogonal = !(out.unorthogonal.ok && freed_kept &&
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
  return information > LegolandTolerances::singular_relative() * fit.normal(3, 3) ? information : S(0);
}

/// In an Atlanta world (horizontal directions beyond the frame, not
/// necessarily orthogonal to each other) the frame's own two horizontal
/// directions need not be orthogonal either. When c is known only through
/// that orthogonality (a level camera: the zenith at infinity tells c
/// nothing; without it the fit's σ of ln c would exceed this), the
/// evidence does not determine c: any two horizontal directions look
/// orthogonal at some c. (Measured on synthetic Atlanta scenes with level
/// cameras: c was 6–105 % wrong with a σ of 0.3–2 %.)
constexpr double kUncheckedOrthogonalityRelativeSigma = 0.3;


/// The principal distance fitted to free vanishing directions.
template <typename S = double>
struct DistanceFit {
  bool ok = false;
  S value = 0;  ///< c (pixels)
  S sigma = 0;  ///< its standard deviation (pixels)
  int finite = 0;    ///< directions used whose vanishing point is finite (they tell c)
  int horizontal = 0;  ///< other horizontal directions used
  /// Not ok because c rested only on an orthogonality that the other
  /// horizontal directions put in doubt (kUncheckedOrthogonalityRelativeSigma).
  bool unchecked_orthogonality = false;
};

/// c and the rotation fitted to the free directions (FreePoint, found at
/// c0): fit_frame with t = ln c free. σ_c = c √(v [N⁻¹]_tt), v the fit's
/// variance_factor (measured: on the YUD training half, LSD ≥ 30 px, the
/// median |c error|/σ_c went from 1.02 to 0.86 with it). Every horizontal
/// direction tells c with the vertical: with the zenith z and the principal
/// point x0, a finite horizontal vanishing point h satisfies
/// (h − x0)·(z − x0) = −c², whatever its angle to the frame. Not ok when
/// fewer than two directions, or when c is not observable (no two finite
/// points: N's Schur complement for t vanishes).
template <typename S = double>
DistanceFit<S> fit_principal_distance(const std::array<FreePoint<S>, 3>& points, const std::array<bool, 3>& have,
                                      const std::vector<FreePoint<S>>& others, const Matrix3<S>& r, int vertical,
                                      detail::NonDeduced<S> c0, detail::NonDeduced<S> direction_sigma) {
  DistanceFit<S> fit;
  const TestedFrameFit<S> tested = fit_frame_tested(points, have, others, r, vertical, direction_sigma, true);
  const FrameFit<S>& frame = tested.fit();
  fit.finite = frame.finite;
  const S information = distance_information(frame);
  if (!(information > 0)) return fit;
  const S factor = variance_factor(frame);
  fit.horizontal = int(std::count(frame.kept.begin(), frame.kept.end(), char(1)));
  const std::size_t a = std::size_t((vertical + 1) % 3), b = std::size_t((vertical + 2) % 3);
  if (tested.orthogonal && fit.horizontal > 0 && have[a] && have[b]) {
    const S free_information = distance_information(tested.unorthogonal);
    if (!(free_information > 0) ||
        std::sqrt(variance_factor(tested.unorthogonal) / free_information) > S(kUncheckedOrthogonalityRelativeSigma)) {
      fit.unchecked_orthogonality = true;
      return fit;
    }
  }
  fit.value = c0 * std::exp(frame.t);
  fit.sigma = fit.value * std::sqrt(factor / information);
  fit.ok = std::isfinite(fit.value) && std::isfinite(fit.sigma);
  return fit;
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

/// The free points of the estimate's other directions that are horizontal
/// (within kHorizontalGateDeg of the plane ⊥ the frame's vertical column),
/// each refitted like a group of the frame (free_point), with the support a
/// group of the frame needs at a trial c: kMinGroupSupport segments and
/// 1/kGroupShareDivisor of the largest group's. (Measured with
/// kMinGroupSupport alone: on the YUD training half, LSD ≥ 20 px, the small
/// directions of Manhattan scenes' clutter moved c's median error from
/// 4.4 % to 4.8 % without EXIF and 2.5 % to 3.2 % with it, while the
/// Eurasian Cities training images gained 0.011 of horizon AUC.)
template <typename S = double>
std::vector<FreePoint<S>> horizontal_free_points(const std::vector<Observation<S>>& obs, std::vector<int> labels,
                                                 const BasicManhattanEstimate<S>& estimate, const NoiseModel<S>& model) {
  std::vector<FreePoint<S>> out;
  const Matrix3<S> r = estimate.rotation.as_matrix();
  const Vector3<S> up = r.col(vertical_column(r));
  const S gate = S(std::sin(kHorizontalGateDeg * kDegree));
  // the support a group of the frame needs at a trial c (frame_free_points)
  const int least = std::max(kMinGroupSupport, *std::max_element(estimate.support.begin(), estimate.support.end()) /
                                                   kGroupShareDivisor);
  // input index → observation index
  std::vector<int> position(estimate.labels.size(), -1);
  for (std::size_t i = 0; i < obs.size(); ++i) position[std::size_t(obs[i].index)] = int(i);
  for (std::size_t j = 0; j < estimate.other_directions.size(); ++j) {
    const BasicOtherDirection<S>& other = estimate.other_directions[j];
    if (int(other.segments.size()) < least || std::abs(other.direction.dot(up)) > gate) continue;
    const int label = 4 + int(j);  // past the frame's 1–3
    for (const int i : other.segments) {
      if (position[std::size_t(i)] >= 0) labels[std::size_t(position[std::size_t(i)])] = label;
    }
    FreePoint<S> point;
    if (free_point(obs, labels, label - 1, other.direction, model, point)) out.push_back(point);
  }
  return out;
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
    if (!estimate.has_rotation()) {
      info.message = "no estimate at c = " + std::to_string(io.principal_distance) + ": " + estimate.message;
      break;
    }
    const std::vector<Observation<S>> obs = prepare(segments, io, 0.0, where);
    std::vector<int> labels(obs.size());
    for (std::size_t i = 0; i < obs.size(); ++i) labels[i] = estimate.labels[std::size_t(obs[i].index)];
    const Matrix3<S> r = estimate.rotation.as_matrix();
    std::array<FreePoint<S>, 3> points;
    const std::array<bool, 3> have = frame_free_points(obs, labels, estimate, model, true, refinement.max_log10_nfa, points);
    const std::vector<FreePoint<S>> others = horizontal_free_points(obs, labels, estimate, model);
    const DistanceFit<S> fit = fit_principal_distance(points, have, others, r, vertical_column(r),
                                                      io.principal_distance,
                                                      S(std::sin(refinement.direction_sigma_deg * kDegree)));
    if (!fit.ok) {
      info.message = fit.unchecked_orthogonality
                         ? "c rests only on the frame's two horizontal directions being orthogonal, which the "
                           "other horizontal directions put in doubt (the zenith is too far to tell c): c cannot "
                           "be estimated"
                         : "fewer than two finite vanishing points of directions at known angles (the vertical and a "
                           "horizontal one, or two of the frame): c cannot be estimated";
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
    info.horizontal = fit.horizontal;
    info.message = "estimated from " + std::to_string(info.vanishing_points) + " vanishing points";
    if (fit.horizontal > 0) {
      info.message += " (" + std::to_string(fit.horizontal) + " of them of horizontal directions outside the frame)";
    }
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
  return e.has_rotation() ? e.support[0] + e.support[1] + e.support[2] : -1;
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
    const bool agrees = have_best && best_info.vanishing_points >= 3 && run.vanishing_points >= 3 &&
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
