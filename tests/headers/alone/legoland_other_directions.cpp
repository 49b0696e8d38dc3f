#include <rotkit/legoland/other_directions.hpp>
#include <rotkit/legoland/other_directions.hpp>  // and idempotent

#include "headers/alone.hpp"
#include "headers/identity_frame.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/other_directions.hpp") {
  const rotkit::legoland::InteriorOrientation& io = rotkit_test::identity_frame_camera;
  const std::vector<rotkit::legoland::Segment> segments = rotkit_test::identity_frame_segments();
  const auto obs = rotkit::legoland::detail::prepare(segments, io, 10.0, "alone");
  const rotkit::legoland::detail::NoiseModel<double> model{rotkit::legoland::RefinementOptions()};
  // every segment lies on the frame: no other direction among them
  return rotkit::legoland::detail::find_other_directions(obs, Eigen::Matrix3d::Identity(), model, io, 3, 0.0).empty();
}
