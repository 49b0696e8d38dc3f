#include <rotkit/legoland/false_alarms.hpp>
#include <rotkit/legoland/false_alarms.hpp>  // and idempotent

#include "headers/alone.hpp"
#include "headers/identity_frame.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/false_alarms.hpp") {
  const rotkit::legoland::InteriorOrientation& io = rotkit_test::identity_frame_camera;
  const std::vector<rotkit::legoland::Segment> segments = rotkit_test::identity_frame_segments();
  const auto obs = rotkit::legoland::detail::prepare(segments, io, 10.0, "alone");
  const rotkit::legoland::detail::NoiseModel<double> model{rotkit::legoland::RefinementOptions()};
  // twelve segments on the frame are evidence; the frame turned by 30° is not
  const double at_truth = rotkit::legoland::detail::frame_log10_nfa(obs, Eigen::Matrix3d::Identity(), model);
  const Eigen::Matrix3d turned = rotkit::Rotationd::from_rotation_vector(Eigen::Vector3d(0.3, 0.3, 0.3)).as_matrix();
  return at_truth < 0 && rotkit::legoland::detail::frame_log10_nfa(obs, turned, model) > at_truth;
}
