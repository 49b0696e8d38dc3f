#pragma once
// rotkit::legoland — the false-alarm control: does an image hold the
// structure an estimate claims, or would random segments have given as much?
//
// The background model H0 (a contrario, as LSD uses it): each segment's image
// orientation is uniform and independent of the others, so the angle θ
// between a segment and the line from its midpoint to a vanishing point is
// uniform, with density b = 2/π on [0, π/2]. Along a direction, θ is
// half-normal with the segment's own angular precision σ_θ (noise_model.hpp),
// f = 2 φ(θ/σ_θ)/σ_θ. A segment of a frame R is background with probability
// 1 − γ and along column k with γ/3, so its likelihood ratio against H0 is
//   Λ_i(R, γ) = (1 − γ) + (γ/3) Σ_k f_ik / b,   f/b = √(π/2)/σ_θ · exp(−z²/2),
// z = θ/σ_θ (0 for a direction whose vanishing point lies within the
// segment: such a segment is not along it). Under H0 every Λ_i has mean 1,
// and so has their product, and so has the Bayes factor of "a Manhattan frame
// at an unknown rotation, with an unknown γ" against H0,
//   B = mean_γ ∫ Π_i Λ_i(R, γ) dR / V,   V = π²/3
// (the volume of SO(3), 8π² in the rotation-angle metric, over the 24
// rotations of the octahedral group; γ on a fixed grid of 16 values from
// 0.9 down to 1e-4, so that 50 lines among 20 000 clutter segments count as
// much as 50 among 100; any fixed grid keeps the mean 1). By Markov's
// inequality P_H0(B ≥ 1/ε) ≤ ε: 1/B is a number of false alarms, below ε by
// chance with probability at most ε, with no count of tests to choose. The
// integral over R is taken by Laplace's method at the estimate,
//   ∫ Π Λ dR ≈ Π Λ(R̂) (2π)^{3/2} det(H)^{-1/2},
// H = Σ_inliers j jᵀ / var r the normal matrix of the refinement: a frame
// fitted to few, vague segments pays for its freedom (Occam's factor).
// The estimate is reported only when log10 NFA = −log10 B ≤ max_log10_nfa
// (default 0: NFA ≤ 1). One vanishing direction alone is scored the same
// way: one f/b term, the Laplace integral over the 2-dimensional sphere of
// directions, V = 2π (a direction and its opposite are one).
//
// Measured on the synthetic protocols (seeded; rotkit-protocols), the
// log10 NFA of the estimate: 50 random segments 1 % quantile 0.8, 200 random
// 2.6; the paper's protocol at the true rotation 99 % quantile −0.6.

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "rotkit/legoland/detail/noise_model.hpp"

namespace rotkit {
namespace legoland {
namespace detail {

/// The angle in the image, in [0, π/2], between a segment and the line from
/// its midpoint to the vanishing point of d (a finite point or one at
/// infinity); π/2 when that point is the midpoint itself.
template <typename S = double>
S image_angle(const Observation<S>& o, const detail::NonDeduced<Vector3<S>>& d) {
  // rays (x − x0, y − y0, c): the vanishing point is (c d_x, c d_y, d_z) in
  // homogeneous coordinates about the principal point
  const S c = o.a.z();
  const Vector2<S> mid = 0.5 * (o.a + o.b).template head<2>();
  const Vector2<S> towards(c * d.x() - mid.x() * d.z(), c * d.y() - mid.y() * d.z());
  const Vector2<S> along = (o.b - o.a).template head<2>();
  const S cross = std::abs(along.x() * towards.y() - along.y() * towards.x());
  const S dot = std::abs(along.dot(towards));
  if (!(cross > 0) && !(dot > 0)) return pi<S>() / 2;
  return std::atan2(cross, dot);
}

/// f/b of the header: how much likelier the segment's angle to the
/// vanishing point of d is along d than at random; 0 when inadmissible.
template <typename S = double>
S direction_likelihood_ratio(const Observation<S>& o, const detail::NonDeduced<Vector3<S>>& d, const NoiseModel<S>& model) {
  if (!admissible(o, d)) return 0;
  const S sigma = model.angular_sigma(o, d);
  if (!(sigma > 0) || !std::isfinite(sigma)) return 0;
  const S z = image_angle(o, d) / sigma;
  return std::sqrt(pi<S>() / 2) / sigma * std::exp(S(-0.5) * z * z);
}

/// The grid of γ, the prior fraction of segments along the structure.
constexpr std::array<double, 16> kInlierFractions{{0.9, 0.75, 0.5, 0.35, 0.25, 0.15, 0.1, 0.05, 0.025, 0.01, 0.005,
                                                   0.0025, 0.001, 5e-4, 2.5e-4, 1e-4}};

/// One segment's terms of the Bayes factor: per structure direction its
/// likelihood ratio ρ (f/b) and information J Jᵀ / var r about the
/// structure's parameters (D of them).
template <typename S, int D>
struct SegmentEvidence {
  std::array<S, 3> ratio{{0, 0, 0}};
  std::array<Eigen::Matrix<S, D, D>, 3> information;
};

/// A term whose posterior responsibility w is below this adds nothing
/// measurable to the Laplace factor's information (it would change its
/// determinant by less than w of one segment's share) and is skipped.
constexpr double kMinResponsibility = 1e-6;

/// A term's responsibility w = (γ/m) ρ / Λ is at most this times its ρ
/// (γ/(1 − γ) at the largest γ, m ≥ 1, Λ ≥ 1 − γ), so a term with
/// ρ · kMaxResponsibilityPerRatio ≤ kMinResponsibility is never used and its
/// information need not be computed.
constexpr double kMaxResponsibilityPerRatio = kInlierFractions[0] / (1 - kInlierFractions[0]);

/// Whether a term of likelihood ratio `ratio` can reach kMinResponsibility
/// (with a tenth of a percent of room for the rounding of w, in float too).
template <typename S>
bool can_be_responsible(S ratio) {
  return ratio * S(kMaxResponsibilityPerRatio) > S(kMinResponsibility) * S(0.999);
}

/// log10 NFA = −log10 B from the segments' terms, `directions` of them per
/// segment with the prior γ/directions each, V the volume of the parameter
/// space. For each γ the Laplace factor uses the information weighted by
/// each term's posterior responsibility, w = (γ/m) ρ / Λ: a segment that
/// the mixture explains as background does not narrow the peak.
template <typename S, int D>
S log10_nfa_of(const std::vector<SegmentEvidence<S, D>>& terms, int directions, detail::NonDeduced<S> log_volume) {
  S top = -std::numeric_limits<S>::infinity();
  std::array<S, kInlierFractions.size()> logs{};
  for (std::size_t g = 0; g < kInlierFractions.size(); ++g) {
    const S share = S(kInlierFractions[g]) / S(directions);
    const S background = 1 - S(kInlierFractions[g]);
    // most segments are along no direction (ρ = 0: far from all, or
    // inadmissible): their Λ is 1 − γ, whose logarithm is taken once
    const S log_background = std::log(background);
    S log_likelihood = 0;
    Eigen::Matrix<S, D, D> information = Eigen::Matrix<S, D, D>::Zero();
    for (const SegmentEvidence<S, D>& t : terms) {
      S along = 0;
      for (int k = 0; k < directions; ++k) along += share * t.ratio[std::size_t(k)];
      if (along == 0) {
        log_likelihood += log_background;
        continue;
      }
      const S lambda = background + along;
      log_likelihood += std::log(lambda);
      for (int k = 0; k < directions; ++k) {
        const S w = share * t.ratio[std::size_t(k)] / lambda;
        if (w > S(kMinResponsibility)) information.noalias() += w * t.information[std::size_t(k)];
      }
    }
    const S det = information.determinant();
    // The Occam factor (2π)^{D/2} det(H)^{-1/2} / V is at most 1: the mean
    // of the likelihood over the parameter space cannot exceed its peak.
    // Laplace's method overshoots that for a peak the segments barely
    // determine (a direction of one or two segments), where it would
    // otherwise turn a flat likelihood into strong evidence.
    const S log_b =
        det > 0 && std::isfinite(det)
            ? log_likelihood +
                  std::min(S(0), S(0.5 * D) * std::log(2 * pi<S>()) - S(0.5) * std::log(det) - log_volume)
            : -std::numeric_limits<S>::infinity();
    logs[g] = log_b;
    top = std::max(top, log_b);
  }
  if (!std::isfinite(top)) return std::numeric_limits<S>::infinity();
  S sum = 0;
  for (S l : logs) sum += std::exp(l - top);
  return -(top + std::log(sum / S(kInlierFractions.size()))) / std::log(S(10));
}

/// log10 NFA = −log10 B of a Manhattan frame (the columns of r) on the
/// observations. +∞ when no γ gives a determined peak.
template <typename S = double>
S frame_log10_nfa(const std::vector<Observation<S>>& obs, const detail::NonDeduced<Matrix3<S>>& r, const NoiseModel<S>& model) {
  std::vector<SegmentEvidence<S, 3>> terms(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const Vector3<S> d = r.col(k);
      const S ratio = direction_likelihood_ratio(obs[i], d, model);
      terms[i].ratio[std::size_t(k)] = ratio;
      terms[i].information[std::size_t(k)].setZero();
      if (!can_be_responsible(ratio)) continue;
      S res, var;
      model.residual(obs[i], d, res, var);
      const Vector3<S> j = d.cross(obs[i].n);  // ∂r/∂δ for the left error δ
      add_information(terms[i].information[std::size_t(k)], j, var);
    }
  }
  return log10_nfa_of<S, 3>(terms, 3, S(std::log(kPi * kPi / 3)));
}

/// Each observation's log Λ_i(R, γ̂) (the header's likelihood ratio against
/// H0), at the γ̂ of the grid that maximises Σ_i log Λ_i: the pointwise
/// log-likelihoods of the frame R, which compare two frames segment by
/// segment (search.hpp, vuong_z).
template <typename S = double>
std::vector<S> frame_log_likelihoods(const std::vector<Observation<S>>& obs, const detail::NonDeduced<Matrix3<S>>& r,
                                     const NoiseModel<S>& model) {
  std::vector<S> along(obs.size(), 0);  // Σ_k ρ_ik
  for (std::size_t i = 0; i < obs.size(); ++i) {
    for (int k = 0; k < 3; ++k) along[i] += direction_likelihood_ratio(obs[i], Vector3<S>(r.col(k)), model);
  }
  auto log_lambda = [&](std::size_t i, double gamma) { return std::log(S(1 - gamma) + S(gamma / 3) * along[i]); };
  double best_gamma = kInlierFractions[0];
  S best = -std::numeric_limits<S>::infinity();
  for (const double gamma : kInlierFractions) {
    S sum = 0;
    for (std::size_t i = 0; i < obs.size(); ++i) sum += log_lambda(i, gamma);
    if (sum > best) {
      best = sum;
      best_gamma = gamma;
    }
  }
  std::vector<S> out(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) out[i] = log_lambda(i, best_gamma);
  return out;
}

/// log10 NFA of one vanishing direction d: the integral over the sphere of
/// directions, V = 2π (a direction and its opposite are one).
template <typename S = double>
S direction_log10_nfa(const std::vector<Observation<S>>& obs, const detail::NonDeduced<Vector3<S>>& d,
                                  const NoiseModel<S>& model) {
  const Eigen::Matrix<S, 3, 2> t = tangent_basis<S>(d);
  std::vector<SegmentEvidence<S, 2>> terms(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) {
    terms[i].ratio[0] = direction_likelihood_ratio(obs[i], d, model);
    terms[i].information[0].setZero();
    if (!can_be_responsible(terms[i].ratio[0])) continue;
    S res, var;
    model.residual(obs[i], d, res, var);
    const Vector2<S> j = t.transpose() * obs[i].n;  // ∂r/∂(tangent step of d)
    add_information(terms[i].information[0], j, var);
  }
  return log10_nfa_of<S, 2>(terms, 1, S(std::log(2 * kPi)));
}

}  // namespace detail
}  // namespace legoland
}  // namespace rotkit
