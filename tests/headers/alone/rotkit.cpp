#include <rotkit/rotkit.hpp>
#include <rotkit/rotkit.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/rotkit.hpp") {
  // the umbrella gives the core: a rotation, a group, an estimator
  const rotkit::Rotationd r = rotkit::Rotationd::from_cayley(Eigen::Vector3d(0.1, 0.2, 0.3));
  const auto mean = rotkit::mean_quaternion<double>({r, r});
  return mean.mean.angle_to(r) < 1e-12 && rotkit::FiniteGroup<double>::icosahedral().order() == 60;
}
