#include <rotkit/legoland/demo_scene.hpp>
#include <rotkit/legoland/demo_scene.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/demo_scene.hpp") {
  const auto scene = rotkit::legoland::demo::render_demo_scene(96, 64, 3);
  return scene.image.cols == 96 && scene.image.rows == 64 && scene.io.principal_distance > 0;
}
