#include <rotkit/legoland/camera_estimate.hpp>
#include <rotkit/legoland/camera_estimate.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/camera_estimate.hpp") {
  using namespace rotkit::legoland;
  // No segments: no estimate, the image centre, and c kept at its first guess.
  const CameraEstimate e = estimate_camera({}, ImageSize{640, 480}, CameraPrior(), method_from_string("sphere"));
  return !e.estimate.ok() && e.io.principal_point == Eigen::Vector2d(319.5, 239.5) &&
         e.io.principal_distance == 640 && e.principal_distance_source == DistanceSource::assumed;
}
