#include <rotkit/legoland/noise_model.hpp>
#include <rotkit/legoland/noise_model.hpp>  // and idempotent

#include "headers/alone.hpp"
#include "headers/identity_frame.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/noise_model.hpp") {
  const rotkit::legoland::InteriorOrientation& io = rotkit_test::identity_frame_camera;
  const std::vector<rotkit::legoland::Segment> segments = rotkit_test::identity_frame_segments();
  const auto obs = rotkit::legoland::detail::prepare(segments, io, 10.0, "alone");
  const rotkit::legoland::detail::NoiseModel<double> model{rotkit::legoland::RefinementOptions()};
  // each segment admits the axis it was drawn along
  int admitted = 0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    admitted += rotkit::legoland::detail::admissible(obs[i], Eigen::Vector3d::Unit(int(i % 3))) ? 1 : 0;
  }
  return obs.size() == segments.size() && admitted == int(obs.size()) && model.angular_sigma(obs[0], Eigen::Vector3d::UnitX()) > 0;
}
