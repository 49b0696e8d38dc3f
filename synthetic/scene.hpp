#pragma once
// Synthetic legoland scenes for the tests, the benchmarks and rotkit-protocols:
// a random rotation, principal distance and point; 3D segments along the three
// scene directions, projected and clipped to the image; endpoint noise;
// background segments. Seeded.

#include <rotkit/constants.hpp>
#include <rotkit/groups.hpp>
#include <rotkit/legoland/estimate.hpp>
#include <rotkit/legoland/camera.hpp>
#include <rotkit/rotation.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <vector>

#include "synthetic/draws.hpp"

namespace rotkit_synthetic {

struct SceneOptions {
  int width = 640;
  int height = 480;
  double principal_distance_min = 450;  // pixels: from a wide to a normal lens
  double principal_distance_max = 1100;
  double principal_point_jitter = 15;  // pixels around the image centre
  int segments_per_direction = 5;
  int background_segments = 30;
  double endpoint_sigma = 0.7;  // pixels, per coordinate
  bool two_directions = false;  // no segments along the third direction
  /// Not quite Manhattan: each direction's segments run along the column of
  /// `rotation` turned by an isotropic random small angle of this σ (per
  /// tangent axis, degrees), as real buildings and lenses do. 0: exact.
  double direction_jitter_deg = 0;
  double min_length = 25;       // pixels, after clipping
  double max_length = 400;
  double background_length_min = 20;
  double background_length_max = 150;
  /// A second structure that competes with the building (a fence, a path, a
  /// second building turned about the vertical): this many segments along
  /// one more direction, a scene axis turned about another scene axis by an
  /// angle of random sign and a magnitude uniform in [min, max] degrees.
  /// Their label is 4. 0: none (and no random numbers are drawn for it, so
  /// the scenes of a seed are those without the option).
  int competing_segments = 0;
  double competing_angle_min_deg = 10;
  double competing_angle_max_deg = 45;
  /// The competing structure is a whole second frame (a second building
  /// turned about the shared axis): competing_segments more along the third
  /// direction of that frame, the competing direction × the shared axis.
  /// Label 5. (No random numbers are drawn for it when false.)
  bool competing_frame = false;
  /// A lens of radial distortion κ (camera.hpp's division model over the
  /// image's half-diagonal): each segment is seen through it as pieces of
  /// at most piece_length pixels (a detector's pieces of a bent edge), their
  /// endpoints distorted, then noisy. The scene's io carries κ. 0: a
  /// pinhole (and the segments and random numbers of a seed as without it).
  double distortion = 0;
  double piece_length = 60;
};

struct Scene {
  rotkit::Rotationd rotation;  // columns: the scene directions in the camera frame
  rotkit::legoland::InteriorOrientation io;
  std::vector<rotkit::legoland::Segment> segments;
  std::vector<int> labels;  // 0 background, k = 1..3 column k of `rotation`, 4 and 5 competing
  Eigen::Vector3d competing_direction = Eigen::Vector3d::Zero();  // camera frame; 0 without one
  /// With SceneOptions::competing_frame: the second frame, columns the
  /// shared axis, the competing direction and their cross product.
  std::optional<rotkit::Rotationd> competing_rotation;
};

namespace scene_detail {

/// Liang–Barsky clipping of p + t (q − p), t ∈ [0, 1], to [0, w−1] × [0, h−1].
inline bool clip(Eigen::Vector2d& p, Eigen::Vector2d& q, double w, double h) {
  double t0 = 0, t1 = 1;
  const Eigen::Vector2d d = q - p;
  const double pp[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double qq[4] = {p.x(), w - 1 - p.x(), p.y(), h - 1 - p.y()};
  for (int k = 0; k < 4; ++k) {
    if (pp[k] == 0) {
      if (qq[k] < 0) return false;
      continue;
    }
    const double t = qq[k] / pp[k];
    if (pp[k] < 0) {
      t0 = std::max(t0, t);
    } else {
      t1 = std::min(t1, t);
    }
  }
  if (t0 >= t1) return false;
  const Eigen::Vector2d a = p + t0 * d, b = p + t1 * d;
  p = a;
  q = b;
  return true;
}

}  // namespace scene_detail

inline Scene make_scene(std::mt19937_64& rng, const SceneOptions& o = SceneOptions()) {
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, o.endpoint_sigma);
  Scene s;
  s.rotation = random_rotation(rng);
  const double c = o.principal_distance_min + (o.principal_distance_max - o.principal_distance_min) * u(rng);
  const Eigen::Vector2d centre((o.width - 1) / 2.0, (o.height - 1) / 2.0);
  s.io = {centre + o.principal_point_jitter * (2 * draw<2>(u, rng) - Eigen::Vector2d::Ones()), c};
  if (o.distortion != 0) {
    s.io.distortion = o.distortion;
    s.io.distortion_radius = rotkit::legoland::half_diagonal({o.width, o.height});
  }
  const Eigen::Matrix3d r = s.rotation.as_matrix();
  auto project = [&](const Eigen::Vector3d& x) {
    return Eigen::Vector2d(s.io.principal_point.x() + c * x.x() / x.z(), s.io.principal_point.y() + c * x.y() / x.z());
  };
  auto add = [&](Eigen::Vector2d p, Eigen::Vector2d q, int label) {
    if (!scene_detail::clip(p, q, o.width, o.height)) return false;
    const double length = (q - p).norm();
    if (length < o.min_length || length > o.max_length) return false;
    if (o.distortion != 0) {
      // the pieces of the bent image of the straight (pinhole) segment p q
      const int pieces = std::max(1, int(std::ceil(length / o.piece_length)));
      for (int j = 0; j < pieces; ++j) {
        const Eigen::Vector2d a = p + (q - p) * (double(j) / pieces), b = p + (q - p) * (double(j + 1) / pieces);
        s.segments.push_back({rotkit::legoland::distort_point(a, s.io) + rotkit_synthetic::draw<2>(noise, rng),
                              rotkit::legoland::distort_point(b, s.io) + rotkit_synthetic::draw<2>(noise, rng)});
        s.labels.push_back(label);
      }
      return true;
    }
    p += rotkit_synthetic::draw<2>(noise, rng);
    q += rotkit_synthetic::draw<2>(noise, rng);
    s.segments.push_back({p, q});
    s.labels.push_back(label);
    return true;
  };
  // segments along d through points seen at random pixels and depths
  auto add_along = [&](const Eigen::Vector3d& d, int label, int count) {
    int made = 0;
    for (int attempt = 0; made < count && attempt < 10000; ++attempt) {
      const Eigen::Vector2d pixel = draw<2>(u, rng).cwiseProduct(Eigen::Vector2d(o.width - 1, o.height - 1));
      const double depth = 3 + 27 * u(rng);
      const Eigen::Vector3d x = depth * Eigen::Vector3d(pixel.x() - s.io.principal_point.x(),
                                                        pixel.y() - s.io.principal_point.y(), c)
                                            .normalized();
      const double half = (0.25 + 2.5 * u(rng)) * depth / 10;
      const Eigen::Vector3d a = x - half * d, b = x + half * d;
      if (a.z() < 0.5 || b.z() < 0.5) continue;
      made += add(project(a), project(b), label) ? 1 : 0;
    }
  };
  const int directions = o.two_directions ? 2 : 3;
  for (int k = 0; k < directions; ++k) {
    Eigen::Vector3d d = r.col(k);
    if (o.direction_jitter_deg > 0) {
      std::normal_distribution<double> jitter(0, o.direction_jitter_deg * rotkit::kDegree);
      const Eigen::Vector3d e1 = d.unitOrthogonal(), e2 = d.cross(e1);
      const Eigen::Vector2d t = draw<2>(jitter, rng);
      d = rotkit::Rotationd::from_rotation_vector(t.x() * e1 + t.y() * e2) * d;
    }
    add_along(d, k + 1, o.segments_per_direction);
  }
  for (int n = 0, attempt = 0; n < o.background_segments && attempt < 10000; ++attempt) {
    const Eigen::Vector2d m = draw<2>(u, rng).cwiseProduct(Eigen::Vector2d(o.width - 1, o.height - 1));
    const double angle = rotkit::kPi * u(rng);
    const double length = o.background_length_min + (o.background_length_max - o.background_length_min) * u(rng);
    const Eigen::Vector2d h = 0.5 * length * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    n += add(m - h, m + h, 0) ? 1 : 0;
  }
  if (o.competing_segments > 0) {
    // scene axis `turned` rotated about scene axis `about` (≠ turned)
    std::uniform_int_distribution<int> axis(0, 2), other(1, 2);
    const int about = axis(rng);
    const int turned = (about + other(rng)) % 3;
    const double magnitude =
        o.competing_angle_min_deg + (o.competing_angle_max_deg - o.competing_angle_min_deg) * u(rng);
    const double angle = (u(rng) < 0.5 ? -1 : 1) * magnitude * rotkit::kDegree;
    s.competing_direction = rotkit::Rotationd::from_axis_angle(r.col(about), angle) * Eigen::Vector3d(r.col(turned));
    add_along(s.competing_direction, 4, o.competing_segments);
    if (o.competing_frame) {
      Eigen::Matrix3d second;
      second << r.col(about), s.competing_direction, r.col(about).cross(s.competing_direction);
      s.competing_rotation = rotkit::Rotationd::from_matrix(second);
      add_along(second.col(2), 5, o.competing_segments);
    }
  }
  // shuffle so that order carries no information
  std::vector<std::size_t> perm(s.segments.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = i;
  std::shuffle(perm.begin(), perm.end(), rng);
  Scene shuffled{s.rotation, s.io, {}, {}, s.competing_direction, s.competing_rotation};
  for (std::size_t i : perm) {
    shuffled.segments.push_back(s.segments[i]);
    shuffled.labels.push_back(s.labels[i]);
  }
  return shuffled;
}

/// Two buildings: one of `building` segments per direction and a second,
/// turned 15–45° about one of its axes, of `second` segments along each of
/// its two own directions (Scene::competing_rotation), 20 background.
inline SceneOptions two_buildings(int building, int second) {
  SceneOptions so;
  so.segments_per_direction = building;
  so.background_segments = 20;
  so.competing_segments = second;
  so.competing_frame = true;
  so.competing_angle_min_deg = 15;
  so.competing_angle_max_deg = 45;
  return so;
}

/// A set without structure (the null hypothesis of the false-alarm
/// control): `count` segments uniform in position and orientation, lengths
/// uniform in [length_min, length_max] pixels, each wholly inside a
/// width × height image seen with principal distance c at the image centre.
struct StructurelessOptions {
  int width = 640;
  int height = 480;
  double principal_distance = 600;
  double length_min = 20;
  double length_max = 120;
};

inline Scene make_structureless(std::mt19937_64& rng, int count,
                                const StructurelessOptions& o = StructurelessOptions()) {
  std::uniform_real_distribution<double> u(0, 1);
  Scene s;
  s.rotation = rotkit::Rotationd::identity();
  s.io = {Eigen::Vector2d((o.width - 1) / 2.0, (o.height - 1) / 2.0), o.principal_distance};
  const Eigen::Vector2d size(o.width - 1, o.height - 1);
  while (int(s.segments.size()) < count) {
    const Eigen::Vector2d m = draw<2>(u, rng).cwiseProduct(size);
    const double angle = rotkit::kPi * u(rng);
    const double length = o.length_min + (o.length_max - o.length_min) * u(rng);
    const Eigen::Vector2d h = 0.5 * length * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    const Eigen::Vector2d p = m - h, q = m + h;
    const bool inside = p.minCoeff() >= 0 && q.minCoeff() >= 0 && (size - p).minCoeff() >= 0 &&
                        (size - q).minCoeff() >= 0;
    if (!inside) continue;  // uniform over the placements that fit
    s.segments.push_back({p, q});
    s.labels.push_back(0);
  }
  return s;
}

/// `segments` and, after them, a short copy of each labelled segment of at
/// least `min_length`: 30 px about its middle, shifted 1.5 px across and
/// tilted by 1°, near enough to join its direction's fit were it let in. An
/// estimator whose min_length is above 30 px must give the same estimate
/// with the copies as without them.
inline std::vector<rotkit::legoland::Segment> with_short_copies(const std::vector<rotkit::legoland::Segment>& segments,
                                                                const std::vector<int>& labels, double min_length) {
  std::vector<rotkit::legoland::Segment> out = segments;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    if (labels[i] == 0 || segments[i].length() < min_length) continue;
    const rotkit::legoland::Segment& g = segments[i];
    const Eigen::Vector2d t = (g.end - g.start).normalized(), nu(-t.y(), t.x());
    const Eigen::Vector2d mid = 0.5 * (g.start + g.end) + 1.5 * nu;
    const Eigen::Vector2d tilted = (t + std::tan(rotkit::kDegree) * nu).normalized();
    out.push_back(rotkit::legoland::Segment{mid - 15 * tilted, mid + 15 * tilted});
  }
  return out;
}

/// The angle (degrees) between two Manhattan frames, modulo the octahedral
/// ambiguity (a frame's columns are its directions, each up to sign and order).
inline double frame_error_deg(const rotkit::Rotationd& a, const rotkit::Rotationd& b) {
  return rotkit::FiniteGroup<double>::octahedral().distance(a, b) / rotkit::kDegree;
}

/// The error (degrees) of an estimate against a scene's truth; 180 when it
/// has no rotation.
inline double error_deg(const rotkit::legoland::ManhattanEstimate& e, const Scene& s) {
  return e.ok() ? frame_error_deg(e.rotation, s.rotation) : 180.0;
}

}  // namespace rotkit_synthetic
