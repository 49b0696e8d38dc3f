#pragma once
// rotkit::legoland — how well a frame explains the segments (Förstner 1999,
// sec. 4.2.2): the evidence that ranks the hypotheses of both searches, and
// the classification of the segments into C0…C3 for a frame. The noise model
// of a segment is in noise_model.hpp.

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <vector>

#include "rotkit/legoland/noise_model.hpp"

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
  S cost = 0;
  for (const Observation<S>& o : obs) {
    S best = 0;
    for (int j = 0; j < 3; ++j) {
      const Vector3<S> d = r.col(j);
      S res, var;
      model.residual(o, d, res, var);
      const S slope = NoiseModel<S>::turn_slope(o, d);
      if (!(slope > 0)) continue;
      const S sigma_theta = std::sqrt(var) / slope;
      const S gain = 2 * std::log(k / sigma_theta) - res * res / var;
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
      const S z2 = model.z2(obs[i], r.col(k));
      if (z2 <= best && admissible(obs[i], r.col(k))) {
        best = z2;
        labels[i] = k + 1;
      }
    }
    cost += best;
  }
  return cost;
}

}  // namespace detail
}  // namespace legoland
}  // namespace rotkit
