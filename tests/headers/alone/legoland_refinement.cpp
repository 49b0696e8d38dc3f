#include <rotkit/legoland/refinement.hpp>
#include <rotkit/legoland/refinement.hpp>  // and idempotent

#include "headers/alone.hpp"
#include "headers/identity_frame.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/refinement.hpp") {
  const rotkit::legoland::InteriorOrientation& io = rotkit_test::identity_frame_camera;
  const std::vector<rotkit::legoland::Segment> segments = rotkit_test::identity_frame_segments();
  const auto obs = rotkit::legoland::detail::prepare(segments, io, 10.0, "alone");
  const rotkit::legoland::RefinementOptions options;
  const rotkit::legoland::detail::NoiseModel<double> model(options);
  const Eigen::Matrix3d start = rotkit::Rotationd::from_rotation_vector(Eigen::Vector3d(0.01, -0.02, 0.01)).as_matrix();
  const auto refined = rotkit::legoland::detail::refine(obs, start, model, options);
  return refined.ok && rotkit::Rotationd::from_matrix(refined.r).angle() < 1e-3;
}
