#pragma once
// Summary statistics of the tests' Monte Carlo runs.

#include <algorithm>
#include <limits>
#include <vector>

namespace rotkit_test {

/// The median (the upper one of an even count); NaN for no values, so that
/// any comparison with it fails.
inline double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace rotkit_test
