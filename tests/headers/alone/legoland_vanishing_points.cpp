#include <rotkit/legoland/vanishing_points.hpp>
#include <rotkit/legoland/vanishing_points.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/vanishing_points.hpp") {
  const rotkit::legoland::InteriorOrientation io{Eigen::Vector2d(320, 240), 500};
  const rotkit::Rotationd r = rotkit::Rotationd::from_euler("xyz", Eigen::Vector3d(0.3, 0.4, 0.5));
  const auto v = rotkit::legoland::vanishing_points_of(r, io);
  const rotkit::Rotationd back = rotkit::legoland::rotation_from_vanishing_points(v[0], v[1], v[2], io);
  const rotkit::legoland::InteriorOrientation found =
      rotkit::legoland::interior_orientation_from_vanishing_points(v[0], v[1], v[2]);
  // the same frame up to the order and signs of its axes: |Rᵀ R'| is a permutation
  const Eigen::Matrix3d p = (r.as_matrix().transpose() * back.as_matrix()).cwiseAbs();
  return p.rowwise().maxCoeff().minCoeff() > 1 - 1e-9 &&
         (found.principal_point - io.principal_point).norm() < 1e-6 && found.principal_distance - 500 < 1e-6 &&
         500 - found.principal_distance < 1e-6;
}
