#include <rotkit/rotation.hpp>
#include <rotkit/rotation.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/rotation.hpp") {
  const rotkit::Rotationd r = rotkit::Rotationd::from_axis_angle(Eigen::Vector3d(1, 2, 2), 3.0);
  const rotkit::Rotationd e = rotkit::Rotationd::from_euler("zyx", r.as_euler("zyx"));
  const rotkit::Rotationf f = rotkit::Rotationf::from_rotation_vector(Eigen::Vector3f(0.1f, 0.2f, 0.3f));
  return r.angle_to(e) < 1e-14 && r.angle() - 3.0 < 1e-15 && 3.0 - r.angle() < 1e-15 && f.angle() > 0.37f && f.angle() < 0.38f &&
         (r * r.inverse()).angle() < 1e-15;
}
