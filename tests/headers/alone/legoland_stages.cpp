#include <rotkit/legoland/stages.hpp>
#include <rotkit/legoland/stages.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/stages.hpp") {
  using namespace rotkit::legoland;
  const InteriorOrientation io{Eigen::Vector2d(320, 240), 500};
  const std::vector<Segment> segments = {{Eigen::Vector2d(100, 100), Eigen::Vector2d(200, 100)},
                                         {Eigen::Vector2d(100, 100), Eigen::Vector2d(101, 101)}};
  const auto obs = stages::observations(segments, io, 10);  // the short one is dropped
  return obs.size() == 1 && stages::forward(Eigen::Vector3d(0, 0, -1)).z() == 1;
}
