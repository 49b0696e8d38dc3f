#include <rotkit/legoland/search.hpp>
#include <rotkit/legoland/search.hpp>  // and idempotent

#include "headers/alone.hpp"
#include "headers/identity_frame.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/search.hpp") {
  const rotkit::legoland::InteriorOrientation& io = rotkit_test::identity_frame_camera;
  const std::vector<rotkit::legoland::Segment> segments = rotkit_test::identity_frame_segments();
  const auto obs = rotkit::legoland::detail::prepare(segments, io, 10.0, "alone");
  const rotkit::legoland::RefinementOptions options;
  const rotkit::legoland::detail::NoiseModel<double> model(options);
  // one refined candidate at the truth finishes as an estimate of it
  const auto refined = rotkit::legoland::detail::refine(obs, Eigen::Matrix3d::Identity(), model, options);
  const std::vector<rotkit::legoland::detail::Mode<double>> modes{
      {refined, rotkit::legoland::detail::evidence_cost(obs, refined.r, model, options.inlier_prior)}};
  const auto e = rotkit::legoland::detail::finish_search(modes, obs, obs, model, options, segments.size(), io);
  const auto few = rotkit::legoland::detail::too_few_segments({}, 10.0, 0);
  return e.ok() && e.rotation.angle() < 1e-3 && few && few->status == rotkit::legoland::Status::too_few_segments;
}
