#include <rotkit/legoland/upright.hpp>
#include <rotkit/legoland/upright.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/upright.hpp") {
  using namespace rotkit::legoland;
  // a level camera is upright already: the homography is the identity
  const InteriorOrientation io{Eigen::Vector2d(320, 240), 500};
  const Upright u = upright_homography(rotkit::Rotationd::identity(), io, ImageSize{641, 481}, UprightMode::vertical);
  return u.homography.isIdentity(1e-12) && u.size.width == 641 && u.size.height == 481;
}
