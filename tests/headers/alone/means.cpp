#include <rotkit/means.hpp>
#include <rotkit/means.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/means.hpp") {
  const rotkit::Rotationd a = rotkit::Rotationd::from_rotation_vector(Eigen::Vector3d(0.1, 0, 0));
  const rotkit::Rotationd b = rotkit::Rotationd::from_rotation_vector(Eigen::Vector3d(0.3, 0, 0));
  const rotkit::Rotationd half_way = rotkit::Rotationd::from_rotation_vector(Eigen::Vector3d(0.2, 0, 0));
  const auto geodesic = rotkit::mean_geodesic<double>({a, b});
  const auto chordal = rotkit::mean_chordal<double>({a, b});
  return geodesic.mean.angle_to(half_way) < 1e-12 && chordal.mean.angle_to(half_way) < 1e-12 &&
         geodesic.sigma_angle > 0.14 && geodesic.sigma_angle < 0.15;  // √((0.1² + 0.1²) / 1)
}
