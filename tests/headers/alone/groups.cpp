#include <rotkit/groups.hpp>
#include <rotkit/groups.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/groups.hpp") {
  const auto& o = rotkit::FiniteGroup<double>::octahedral();
  const rotkit::Rotationd quarter = rotkit::Rotationd::from_axis_angle(Eigen::Vector3d(0, 0, 1), 1.5707963267948966);
  return o.distance(rotkit::Rotationd(), quarter) < 1e-12 && o.reduce(quarter).rotation.angle() < 1e-12;
}
