#include <rotkit/legoland/horizon.hpp>
#include <rotkit/legoland/horizon.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/horizon.hpp") {
  using namespace rotkit::legoland;
  // A level camera looking along the horizon: the horizon is the row y0.
  const InteriorOrientation io{Eigen::Vector2d(320, 240), 500};
  const Eigen::Vector3d l = vanishing_line(Eigen::Vector3d(0, 1, 0), io);
  return l == Eigen::Vector3d(0, 1, -240) && line_height(l, 17) == 240;
}
