#include <rotkit/representations.hpp>
#include <rotkit/representations.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/representations.hpp") {
  const Eigen::Matrix3d s = rotkit::skew(Eigen::Vector3d(1, 2, 3));
  const Eigen::Vector3d ab = s * Eigen::Vector3d(4, 5, 6);  // (1, 2, 3) × (4, 5, 6) = (−3, 6, −3)
  return (ab - Eigen::Vector3d(-3, 6, -3)).norm() < 1e-15;
}
