// The per-scalar thresholds are ordered sensibly for float and double.

#include <rotkit/tolerances.hpp>

#include "support/catch.hpp"

TEMPLATE_TEST_CASE("tolerances scale with the scalar type", "[tolerances]", float, double) {
  using T = rotkit::Tolerances<TestType>;
  CHECK(T::epsilon() > TestType(0));
  CHECK(T::gimbal_lock() < T::matrix_orthonormality());
  CHECK(T::series_threshold() * T::series_threshold() < T::epsilon() * TestType(2));
  CHECK(T::default_angle() > T::epsilon());
  CHECK(T::degenerate_relative() < TestType(1e-4));
}

TEST_CASE("float tolerances are looser than double tolerances", "[tolerances]") {
  CHECK(double(rotkit::Tolerances<float>::matrix_orthonormality()) > rotkit::Tolerances<double>::matrix_orthonormality());
  CHECK(double(rotkit::Tolerances<float>::gimbal_lock()) > rotkit::Tolerances<double>::gimbal_lock());
}
