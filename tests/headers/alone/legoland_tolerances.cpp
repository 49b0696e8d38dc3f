#include <rotkit/legoland/tolerances.hpp>
#include <rotkit/legoland/tolerances.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/tolerances.hpp") {
  using rotkit::legoland::Tolerances;
  return Tolerances<double>::gauss_newton_step() == 1e-13 && Tolerances<float>::gauss_newton_step() > 1e-6f;
}
