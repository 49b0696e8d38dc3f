#include <rotkit/legoland/self_calibration.hpp>
#include <rotkit/legoland/self_calibration.hpp>  // and idempotent

#include "headers/alone.hpp"

namespace {

/// An estimator that finds nothing, with the noise model it would have.
struct FindsNothing {
  rotkit::legoland::ManhattanEstimate operator()(const std::vector<rotkit::legoland::Segment>&,
                                                 const rotkit::legoland::InteriorOrientation&) const {
    return rotkit::legoland::ManhattanEstimate();
  }
  rotkit::legoland::RefinementOptions refinement() const { return {}; }
  double min_length() const { return 10; }
};

}  // namespace

ROTKIT_HEADER_ALONE("rotkit/legoland/self_calibration.hpp") {
  rotkit::legoland::InteriorOrientation io{Eigen::Vector2d(320, 240), 500};
  rotkit::legoland::PrincipalDistanceEstimate info;
  const auto e = rotkit::legoland::estimate_with_principal_distance({}, io, FindsNothing{}, info);
  return !e.ok() && io.principal_distance == 500;
}
