#include <rotkit/legoland.hpp>
#include <rotkit/legoland.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland.hpp") {
  // the umbrella gives both methods
  const rotkit::legoland::InteriorOrientation io{Eigen::Vector2d(320, 240), 500};
  return rotkit::legoland::estimate_by_grouping({}, io).status == rotkit::legoland::Status::too_few_segments &&
         rotkit::legoland::estimate_by_sphere_clustering({}, io).status ==
             rotkit::legoland::Status::too_few_segments;
}
