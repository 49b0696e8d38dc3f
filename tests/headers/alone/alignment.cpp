#include <rotkit/alignment.hpp>
#include <rotkit/alignment.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/alignment.hpp") {
  const rotkit::Rotationd truth = rotkit::Rotationd::from_rotation_vector(Eigen::Vector3d(0.3, -0.2, 2.5));
  Eigen::Matrix3Xd x(3, 4);
  x << 1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 1;
  const Eigen::Matrix3Xd y = truth.as_matrix() * x;
  bool right = true;
  for (rotkit::AlignMethod m : {rotkit::AlignMethod::svd, rotkit::AlignMethod::quaternion, rotkit::AlignMethod::cayley}) {
    right = right && rotkit::align_directions<double>(x, y, {}, m).rotation.angle_to(truth) < 1e-9;
  }
  const Eigen::Vector3d a(1, 0, 0), b(0, 1, 0);
  return right && (rotkit::rotation_between<double>(a, b) * a - b).norm() < 1e-15;
}
