#pragma once
// The few distribution constants legoland's tests and robust scales use, in
// one place: quantiles of the normal, of χ² and of F, and the normal's median
// absolute deviation.

#include <algorithm>
#include <cmath>
#include <limits>

namespace rotkit {
namespace legoland {
namespace detail {

/// Upper quantiles of the standard normal: 1 % and 5 % one-sided.
constexpr double kNormalQuantile99 = 2.3263478740408408;
constexpr double kNormalQuantile95 = 1.6448536269514722;

/// The median of |z| for z ~ N(0, 1): σ = MAD / kNormalMedianAbsolute.
constexpr double kNormalMedianAbsolute = 0.6744897501960817;

/// The 95 % quantiles of χ² with 1 and 3 degrees of freedom, from the
/// tables (Wilson–Hilferty is 1 % off at one degree of freedom).
constexpr double kChi2Quantile95Dof1 = 3.841458820694124;
constexpr double kChi2Quantile95Dof3 = 7.814727903251178;

/// The upper quantile of χ²_k at the normal quantile z, by Wilson and
/// Hilferty's cube-root normal approximation (within 1 % for k ≥ 2 at the
/// 99 % point; k below 1 is taken as 1).
inline double chi2_quantile(double k, double z) {
  k = std::max(1.0, k);
  const double h = 2 / (9 * k);
  return k * std::pow(1 - h + z * std::sqrt(h), 3);
}

/// The upper quantile of Fisher's F with k1 and k2 degrees of freedom at the
/// normal quantile z, by Paulson's cube-root approximation (Wilson–Hilferty
/// applied to both χ² of the ratio): with a_i = 2 / (9 k_i) and x = F^(1/3),
/// ((1 − a2) x − (1 − a1)) / √(a1 + a2 x²) = z, solved for its larger root.
/// k2 → ∞ gives chi2_quantile(k1, z) / k1. At the 99 % point it is within
/// 1 % of the exact quantile for k2 ≥ 10 (k1 ≥ 1), and above it below
/// (5 % at k2 = 5): a test with few degrees of freedom errs towards
/// accepting the hypothesis.
inline double f_quantile(double k1, double k2, double z) {
  k1 = std::max(1.0, k1);
  k2 = std::max(1.0, k2);
  const double a1 = 2 / (9 * k1), a2 = 2 / (9 * k2);
  const double denominator = (1 - a2) * (1 - a2) - z * z * a2;
  const double root = (1 - a1) * (1 - a1) * a2 + (1 - a2) * (1 - a2) * a1 - z * z * a1 * a2;
  if (!(denominator > 0) || root < 0) return std::numeric_limits<double>::infinity();
  const double x = ((1 - a1) * (1 - a2) + z * std::sqrt(root)) / denominator;
  return x * x * x;
}

}  // namespace detail
}  // namespace legoland
}  // namespace rotkit
