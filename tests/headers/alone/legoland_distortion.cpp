#include <rotkit/legoland/distortion.hpp>
#include <rotkit/legoland/distortion.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/distortion.hpp") {
  using namespace rotkit::legoland;
  // no estimate, no κ: the lines of an estimate without a rotation tell nothing
  const InteriorOrientation io{Eigen::Vector2d(320, 240), 500, 0, 400};
  const DistortionEstimate d = estimate_distortion(std::vector<Segment>{}, ManhattanEstimate{}, io, RefinementOptions{}, 0.0);
  return !d.estimated && d.value == 0;
}
