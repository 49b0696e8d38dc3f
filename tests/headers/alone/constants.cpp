#include <rotkit/constants.hpp>
#include <rotkit/constants.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/constants.hpp") {
  constexpr double pi = rotkit::pi<double>();
  constexpr float pif = rotkit::pi<float>();
  const double float_error = double(pif) - pi;
  return pi > 3.14159265358979 && pi < 3.1415926535898 && float_error < 1.5e-7 && float_error > -1.5e-7;
}
