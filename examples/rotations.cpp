// rotkit in a few lines: build rotations from several representations,
// compose them, convert back, and estimate one from noisy directions.
#include <rotkit/constants.hpp>
#include <rotkit/rotkit.hpp>

#include <cstdio>

int main() {
  using rotkit::Rotationd;
  const double deg = rotkit::kDegree;

  // Photogrammetry's omega-phi-kappa is the intrinsic sequence "XYZ".
  const Rotationd camera = Rotationd::from_euler("XYZ", Eigen::Vector3d(2, -1, 30) * deg);
  const Rotationd half_turn = Rotationd::from_axis_angle(Eigen::Vector3d(1, 1, 0), 180 * deg);
  const Rotationd both = half_turn * camera;  // camera first, then the half turn

  const Eigen::Quaterniond q = both.as_quaternion();  // w >= 0
  const auto aa = both.as_axis_angle();
  std::printf("quaternion (w, x, y, z) = (%.6f, %.6f, %.6f, %.6f)\n", q.w(), q.x(), q.y(), q.z());
  std::printf("axis (%.6f, %.6f, %.6f), angle %.6f deg\n", aa.axis.x(), aa.axis.y(), aa.axis.z(), aa.angle / deg);
  const Eigen::Vector3d opk = both.as_euler("XYZ") / deg;
  std::printf("omega, phi, kappa = %.6f, %.6f, %.6f deg\n", opk.x(), opk.y(), opk.z());

  // The closed forms of the paper (eqs. 11-14) agree with the product.
  const Eigen::Vector3d u = rotkit::compose_cayley(camera.as_cayley(), camera.as_cayley());
  std::printf("Cayley composition error: %.3g rad\n", Rotationd::from_cayley(u).angle_to(camera * camera));

  // Exact at 180 degrees, where m and u do not exist.
  try {
    (void)half_turn.as_rodrigues();
    std::printf("Rodrigues vector of a 180 degree rotation: finite (the double nearest pi is not pi)\n");
  } catch (const rotkit::invalid_input& e) {
    std::printf("as expected: %s\n", e.what());
  }
  return 0;
}
