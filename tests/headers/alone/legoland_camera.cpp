#include <rotkit/legoland/camera.hpp>
#include <rotkit/legoland/camera.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/camera.hpp") {
  const rotkit::legoland::InteriorOrientation io{Eigen::Vector2d(320, 240), 500};
  const rotkit::legoland::Segment s{Eigen::Vector2d(100, 100), Eigen::Vector2d(300, 120)};
  const Eigen::Vector3d n = rotkit::legoland::normal(s, io);
  const Eigen::Vector3d d0 = rotkit::legoland::direction(s.start, io), d1 = rotkit::legoland::direction(s.end, io);
  return n.norm() > 1 - 1e-12 && n.norm() < 1 + 1e-12 && n.dot(d0) < 1e-12 && -n.dot(d0) < 1e-12 &&
         n.dot(d1) < 1e-12 && -n.dot(d1) < 1e-12;
}
