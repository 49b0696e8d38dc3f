#include <rotkit/estimators.hpp>
#include <rotkit/estimators.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/estimators.hpp") {
  const rotkit::Rotationd truth = rotkit::Rotationd::from_rotation_vector(Eigen::Vector3d(0.3, -0.2, 0.1));
  Eigen::Matrix3Xd x(3, 4);
  x << 1, 0, 0, 1, 0, 1, 0, 1, 0, 0, 1, 1;
  const Eigen::Matrix3Xd y = truth.as_matrix() * x;
  const auto aligned = rotkit::align_directions<double>(x, y);
  const auto mean = rotkit::mean_chordal<double>({truth, truth});
  const rotkit::Rotationd ortho = rotkit::orthonormalize<double>(1.01 * truth.as_matrix());
  return aligned.rotation.angle_to(truth) < 1e-12 && mean.mean.angle_to(truth) < 1e-12 &&
         ortho.angle_to(truth) < 1e-12;
}
