#include <rotkit/legoland/grouping.hpp>
#include <rotkit/legoland/grouping.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/grouping.hpp") {
  const rotkit::legoland::InteriorOrientation io{Eigen::Vector2d(320, 240), 500};
  const auto e = rotkit::legoland::estimate_by_grouping({}, io);
  return e.status == rotkit::legoland::Status::too_few_segments;
}
