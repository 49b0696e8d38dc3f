#pragma once
// Internal argument checks: each throws rotkit::invalid_input with a message
// that names the function, the argument and what is wrong with it.

#include <Eigen/Core>

#include <cmath>
#include <sstream>
#include <string>
#include <type_traits>

#include "rotkit/errors.hpp"

namespace rotkit {
namespace detail {

template <typename Derived>
std::string format_values(const Eigen::DenseBase<Derived>& m) {
  std::ostringstream out;
  out.precision(17);
  out << "(";
  for (Eigen::Index i = 0; i < m.size(); ++i) {
    out << (i ? ", " : "") << m.derived().coeff(i);
  }
  out << ")";
  return out.str();
}

[[noreturn]] inline void fail(const char* where, const std::string& what) {
  throw invalid_input(std::string(where) + ": " + what);
}

template <typename S, typename = std::enable_if_t<std::is_floating_point<S>::value>>
void require_finite(S value, const char* where, const char* name) {
  using std::isfinite;
  if (!isfinite(value)) {
    std::ostringstream out;
    out << name << " must be finite, got " << value;
    fail(where, out.str());
  }
}

template <typename Derived>
void require_finite(const Eigen::DenseBase<Derived>& m, const char* where, const char* name) {
  if (!m.allFinite()) {
    fail(where, std::string(name) + " must be finite, got " + format_values(m));
  }
}

/// The two ranges most options have.
inline bool finite_positive(double v) { return v > 0 && std::isfinite(v); }
inline bool finite_non_negative(double v) { return v >= 0 && std::isfinite(v); }

/// An option's check: throws "<name> must be <requirement>, got <value>"
/// unless `ok`.
inline void require_option(bool ok, const char* where, const char* name, double value, const char* requirement) {
  if (ok) return;
  std::ostringstream out;
  out << name << " must be " << requirement << ", got " << value;
  fail(where, out.str());
}

}  // namespace detail
}  // namespace rotkit
