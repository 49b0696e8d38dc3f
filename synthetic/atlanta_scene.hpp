#pragma once
// Synthetic Atlanta-world scenes for the tests and rotkit-protocols: a camera with a random tilt
// (level: the zenith at infinity, or pitched), its principal point at the
// image centre (as on street photos of unknown cameras); segments along the
// vertical and along 2–4 horizontal directions at random angles about it;
// endpoint noise and background clutter. Seeded.

#include <rotkit/constants.hpp>
#include <rotkit/legoland/camera.hpp>
#include <rotkit/legoland/horizon.hpp>
#include <rotkit/rotation.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "synthetic/draws.hpp"
#include "synthetic/scene.hpp"

namespace rotkit_synthetic {

struct AtlantaSceneOptions {
  int width = 1152;
  int height = 768;
  double principal_distance_min = 700;
  double principal_distance_max = 1600;
  int horizontal_min = 2, horizontal_max = 4;  ///< horizontal directions
  /// The smallest angle between two horizontal directions (degrees).
  double separation_deg = 20;
  bool level = false;            ///< a level camera (pitch 0: the zenith at infinity)
  double max_pitch_deg = 25;     ///< else a pitch uniform in [-max, max], away from level by min_pitch
  double min_pitch_deg = 5;
  double max_roll_deg = 8;
  int vertical_segments = 25;
  int segments_per_horizontal = 20;
  int background_segments = 40;
  double endpoint_sigma = 0.7;   ///< pixels, per coordinate
};

struct AtlantaScene {
  rotkit::legoland::InteriorOrientation io;
  Eigen::Vector3d vertical;                  ///< camera frame
  std::vector<Eigen::Vector3d> horizontal;   ///< camera frame, each ⊥ vertical
  std::vector<rotkit::legoland::Segment> segments;
  std::vector<int> labels;  ///< 0 background, 1 vertical, 2 + j horizontal[j]
  /// The true horizon, normalised as Horizon::line.
  Eigen::Vector3d horizon() const { return rotkit::legoland::vanishing_line<double>(vertical, io); }
};

/// The largest vertical distance of two horizons at x = 0 and x = width − 1.
inline double horizon_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double width) {
  using rotkit::legoland::line_height;
  return std::max(std::abs(line_height(a, 0.0) - line_height(b, 0.0)),
                  std::abs(line_height(a, width - 1) - line_height(b, width - 1)));
}

inline AtlantaScene make_atlanta_scene(std::mt19937_64& rng, const AtlantaSceneOptions& o = AtlantaSceneOptions()) {
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, o.endpoint_sigma);
  AtlantaScene s;
  const double c = o.principal_distance_min + (o.principal_distance_max - o.principal_distance_min) * u(rng);
  s.io = {Eigen::Vector2d((o.width - 1) / 2.0, (o.height - 1) / 2.0), c};
  // the camera: up is −y; pitched about x, rolled about z
  double pitch = 0;
  if (!o.level) {
    pitch = (o.min_pitch_deg + (o.max_pitch_deg - o.min_pitch_deg) * u(rng)) * (u(rng) < 0.5 ? -1 : 1);
  }
  const double roll = o.max_roll_deg * (2 * u(rng) - 1);
  const rotkit::Rotationd tilt =
      rotkit::Rotationd::from_axis_angle(Eigen::Vector3d::UnitZ(), roll * rotkit::kDegree) *
      rotkit::Rotationd::from_axis_angle(Eigen::Vector3d::UnitX(), pitch * rotkit::kDegree);
  s.vertical = tilt * Eigen::Vector3d(0, -1, 0);
  const Eigen::Vector3d forward = tilt * Eigen::Vector3d(0, 0, 1);  // horizontal, ⊥ vertical
  const Eigen::Vector3d side = s.vertical.cross(forward);
  std::uniform_int_distribution<int> count(o.horizontal_min, o.horizontal_max);
  const int n = count(rng);
  std::vector<double> angles;
  for (int attempt = 0; int(angles.size()) < n && attempt < 1000; ++attempt) {
    // horizontal directions within ±80° of the side axis: not along the view
    const double a = (-80 + 160 * u(rng)) * rotkit::kDegree;
    bool apart = true;
    for (double b : angles) apart = apart && std::abs(a - b) > o.separation_deg * rotkit::kDegree;
    if (apart) angles.push_back(a);
  }
  for (double a : angles) s.horizontal.push_back(std::cos(a) * side + std::sin(a) * forward);
  auto project = [&](const Eigen::Vector3d& x) {
    return Eigen::Vector2d(s.io.principal_point.x() + c * x.x() / x.z(), s.io.principal_point.y() + c * x.y() / x.z());
  };
  auto add = [&](Eigen::Vector2d p, Eigen::Vector2d q, int label) {
    if (!scene_detail::clip(p, q, o.width, o.height)) return false;
    const double length = (q - p).norm();
    if (length < 25 || length > 500) return false;
    p += draw<2>(noise, rng);
    q += draw<2>(noise, rng);
    s.segments.push_back({p, q});
    s.labels.push_back(label);
    return true;
  };
  auto add_along = [&](const Eigen::Vector3d& d, int label, int wanted) {
    int made = 0;
    for (int attempt = 0; made < wanted && attempt < 10000; ++attempt) {
      const Eigen::Vector2d pixel = draw<2>(u, rng).cwiseProduct(Eigen::Vector2d(o.width - 1, o.height - 1));
      const double depth = 3 + 27 * u(rng);
      const Eigen::Vector3d x =
          depth * Eigen::Vector3d(pixel.x() - s.io.principal_point.x(), pixel.y() - s.io.principal_point.y(), c)
                      .normalized();
      const double half = (0.25 + 2.5 * u(rng)) * depth / 10;
      const Eigen::Vector3d a = x - half * d, b = x + half * d;
      if (a.z() < 0.5 || b.z() < 0.5) continue;
      made += add(project(a), project(b), label) ? 1 : 0;
    }
  };
  add_along(s.vertical, 1, o.vertical_segments);
  for (std::size_t j = 0; j < s.horizontal.size(); ++j) add_along(s.horizontal[j], 2 + int(j), o.segments_per_horizontal);
  for (int m = 0, attempt = 0; m < o.background_segments && attempt < 10000; ++attempt) {
    const Eigen::Vector2d mid = draw<2>(u, rng).cwiseProduct(Eigen::Vector2d(o.width - 1, o.height - 1));
    const double angle = rotkit::kPi * u(rng), length = 20 + 130 * u(rng);
    const Eigen::Vector2d h = 0.5 * length * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    m += add(mid - h, mid + h, 0) ? 1 : 0;
  }
  return s;
}

}  // namespace rotkit_synthetic
