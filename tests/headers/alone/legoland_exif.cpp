#include <rotkit/legoland/exif.hpp>
#include <rotkit/legoland/exif.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/exif.hpp") {
  // a file that does not exist has no EXIF, and gives no prior
  rotkit::legoland::exif::Camera camera = rotkit::legoland::exif::read("/nonexistent/rotkit-header-test.jpg");
  return !camera.has_exif && !rotkit::legoland::exif::principal_distance_prior(camera, 640, 480);
}
