#include <rotkit/orthonormalize.hpp>
#include <rotkit/orthonormalize.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/orthonormalize.hpp") {
  // a reflection's closest rotation is proper (erratum 2)
  const rotkit::Rotationd r = rotkit::Rotationd::from_rotation_vector(Eigen::Vector3d(0.3, -0.2, 0.1));
  Eigen::Matrix3d reflected = r.as_matrix();
  reflected.col(2) *= -1;
  const rotkit::Rotationd fixed = rotkit::orthonormalize<double>(reflected);
  return rotkit::orthonormalize<double>(1.01 * r.as_matrix()).angle_to(r) < 1e-12 &&
         fixed.as_matrix().determinant() > 0.999;
}
