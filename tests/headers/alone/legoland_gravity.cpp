#include <rotkit/legoland/gravity.hpp>
#include <rotkit/legoland/gravity.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/gravity.hpp") {
  using namespace rotkit::legoland;
  // gravity along the identity's second column at 1°, the rotation's σ 1°:
  // nothing to correct, and the vertical's variance halves
  rotkit::Rotationd r = rotkit::Rotationd::identity();
  const double v = rotkit::kDegree * rotkit::kDegree;
  Eigen::Matrix3d c = v * Eigen::Matrix3d::Identity();
  const GravityFit fit = fuse_gravity(r, c, Gravity{Eigen::Vector3d(0, -2, 0), 1.0});
  return fit.applied && fit.column == 1 && r.angle() < 1e-12 && std::abs(c(0, 0) - 0.5 * v) < 1e-12 * v &&
         std::abs(c(1, 1) - v) < 1e-12 * v;
}
