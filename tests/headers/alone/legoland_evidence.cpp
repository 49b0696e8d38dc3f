#include <rotkit/legoland/evidence.hpp>
#include <rotkit/legoland/evidence.hpp>  // and idempotent

#include "headers/alone.hpp"
#include "headers/identity_frame.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/evidence.hpp") {
  const rotkit::legoland::InteriorOrientation& io = rotkit_test::identity_frame_camera;
  const std::vector<rotkit::legoland::Segment> segments = rotkit_test::identity_frame_segments();
  const auto obs = rotkit::legoland::detail::prepare(segments, io, 10.0, "alone");
  const rotkit::legoland::detail::NoiseModel<double> model{rotkit::legoland::RefinementOptions()};
  // the identity frame labels every segment by the axis it was drawn along,
  // and explains them better than a frame turned away
  std::vector<int> labels;
  rotkit::legoland::detail::classify(obs, Eigen::Matrix3d::Identity(), model, labels);
  bool right = labels.size() == obs.size();
  for (std::size_t i = 0; right && i < labels.size(); ++i) right = labels[i] == int(i % 3) + 1;
  const Eigen::Matrix3d turned = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return right && rotkit::legoland::detail::evidence_cost(obs, Eigen::Matrix3d::Identity(), model, 0.5) <
                      rotkit::legoland::detail::evidence_cost(obs, turned, model, 0.5);
}
