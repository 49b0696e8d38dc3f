#include <rotkit/legoland/self_calibration.hpp>
#include <rotkit/legoland/self_calibration.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/self_calibration.hpp") {
  rotkit::legoland::InteriorOrientation io{Eigen::Vector2d(320, 240), 500};
  rotkit::legoland::PrincipalDistanceEstimate info;
  const auto e = rotkit::legoland::estimate_with_principal_distance(
      {}, io,
      [](const std::vector<rotkit::legoland::Segment>&, const rotkit::legoland::InteriorOrientation&) {
        return rotkit::legoland::ManhattanEstimate();  // an estimator that finds nothing
      },
      info);
  return !e.ok() && io.principal_distance == 500;
}
