#include <rotkit/legoland/estimator.hpp>
#include <rotkit/legoland/estimator.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/estimator.hpp") {
  const rotkit::legoland::InteriorOrientation io{Eigen::Vector2d(320, 240), 500};
  const rotkit::legoland::ManhattanEstimator sphere{rotkit::legoland::method_from_string("sphere")};
  return sphere({}, io).status == rotkit::legoland::Status::too_few_segments && sphere.min_length() == 10;
}
