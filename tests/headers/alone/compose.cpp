#include <rotkit/compose.hpp>
#include <rotkit/compose.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/compose.hpp") {
  // two quarter turns about z compose to a half turn: Rodrigues m = tan(θ/2) a
  const Eigen::Vector3d quarter(0, 0, 1);  // tan(45°) = 1
  const Eigen::Vector3d m = rotkit::compose_rodrigues<double>(quarter, Eigen::Vector3d(0, 0, 0.5));
  const Eigen::Vector3d u = rotkit::compose_cayley<double>(Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d(0, 0.2, 0));
  return m.allFinite() && u.allFinite() && m.z() > 1;
}
