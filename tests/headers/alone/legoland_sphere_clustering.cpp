#include <rotkit/legoland/sphere_clustering.hpp>
#include <rotkit/legoland/sphere_clustering.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/sphere_clustering.hpp") {
  const rotkit::legoland::InteriorOrientation io{Eigen::Vector2d(320, 240), 500};
  rotkit::legoland::SphereOptions options;
  options.rasterizer = rotkit::legoland::Rasterizer::conservative;
  const auto e = rotkit::legoland::estimate_by_sphere_clustering({}, io, options);
  return e.status == rotkit::legoland::Status::too_few_segments;
}
