#pragma once
// The few distribution constants legoland's tests and robust scales use, in
// one place: quantiles of the normal and of χ², and the normal's median
// absolute deviation.

#include <algorithm>
#include <cmath>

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

}  // namespace detail
}  // namespace legoland
}  // namespace rotkit
