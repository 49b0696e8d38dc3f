#include <rotkit/absolute_orientation.hpp>
#include <rotkit/absolute_orientation.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/absolute_orientation.hpp") {
  const rotkit::Rotationd truth = rotkit::Rotationd::from_rotation_vector(Eigen::Vector3d(0.3, -0.2, 0.1));
  Eigen::Matrix3Xd x(3, 4);
  x << 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1;
  const Eigen::Matrix3Xd y = (2.0 * (truth.as_matrix() * x)).colwise() + Eigen::Vector3d(1, 2, 3);
  const auto p = rotkit::align_points<double>(x, y);
  return p.rotation.angle_to(truth) < 1e-12 && p.scale - 2 < 1e-12 && 2 - p.scale < 1e-12 &&
         (p.translation - Eigen::Vector3d(1, 2, 3)).norm() < 1e-12;
}
