#include <rotkit/tolerances.hpp>
#include <rotkit/tolerances.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/tolerances.hpp") {
  return rotkit::Tolerances<double>::matrix_orthonormality() > 0 &&
         rotkit::Tolerances<float>::matrix_orthonormality() > rotkit::Tolerances<double>::matrix_orthonormality() &&
         rotkit::Tolerances<double>::series_threshold() > 0 && rotkit::Tolerances<double>::gimbal_lock() > 0;
}
