#pragma once
// Synthetic sequences for the tracker's tests and benchmark: one fixed world
// of 3D segments along the three scene axes (and 3D clutter in random
// directions) around a camera that turns on a smooth path, each frame the
// same world seen again with fresh endpoint noise, and frames with no
// building (random image segments only). Exact truth per frame. Seeded.

#include <rotkit/constants.hpp>
#include <rotkit/groups.hpp>
#include <rotkit/legoland/camera.hpp>
#include <rotkit/rotation.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "synthetic/draws.hpp"
#include "synthetic/scene.hpp"

namespace rotkit_synthetic {

struct SequenceOptions {
  int width = 640;
  int height = 480;
  double principal_distance = 600;
  int frames = 30;
  /// The turn over the whole sequence (degrees) about a random axis, eased
  /// in and out: angle(t) = turn (1 − cos(π t / (frames − 1))) / 2.
  double turn_deg = 6;
  int segments_per_direction = 12;
  int clutter_segments = 40;  ///< 3D segments in random directions
  double endpoint_sigma = 0.5;
  double min_length = 20;
  /// Frames (0-based) that see no building: only this many random image
  /// segments (the camera looks at trees or the sky).
  std::vector<int> empty_frames;
  int empty_frame_segments = 40;
  /// From this frame on (-1: never), the camera is turned by jump_deg
  /// more, about a random axis: a sudden turn between two frames.
  int jump_frame = -1;
  double jump_deg = 15;
};

struct SequenceFrame {
  rotkit::Rotationd rotation;  ///< the truth: the scene's axes in this camera's frame
  std::vector<rotkit::legoland::Segment> segments;
  bool empty = false;
};

struct Sequence {
  rotkit::legoland::InteriorOrientation io;
  Eigen::Vector3d axis;  ///< of the turn, in the first camera's frame
  std::vector<SequenceFrame> frames;
};

/// The world's segments, seen by a camera of rotation r at the origin.
inline std::vector<rotkit::legoland::Segment> view_world(const std::vector<std::array<Eigen::Vector3d, 2>>& world,
                                                         const rotkit::Rotationd& r,
                                                         const rotkit::legoland::InteriorOrientation& io,
                                                         const SequenceOptions& o, std::mt19937_64& rng) {
  std::normal_distribution<double> noise(0, o.endpoint_sigma);
  std::vector<rotkit::legoland::Segment> out;
  auto project = [&](const Eigen::Vector3d& x) {
    return Eigen::Vector2d(io.principal_point.x() + io.principal_distance * x.x() / x.z(),
                           io.principal_point.y() + io.principal_distance * x.y() / x.z());
  };
  for (const auto& s : world) {
    const Eigen::Vector3d a = r * s[0], b = r * s[1];
    if (a.z() < 0.5 || b.z() < 0.5) continue;
    Eigen::Vector2d p = project(a), q = project(b);
    if (!scene_detail::clip(p, q, o.width, o.height) || (q - p).norm() < o.min_length) continue;
    p += draw<2>(noise, rng);
    q += draw<2>(noise, rng);
    out.push_back({p, q});
  }
  return out;
}

/// A sequence: the first camera's rotation random, the world placed in
/// front of it (over the image and a margin of half its size each side, so
/// that the turned cameras still see it), the turn about a random axis.
inline Sequence make_sequence(std::mt19937_64& rng, const SequenceOptions& o = SequenceOptions()) {
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g;
  Sequence seq;
  seq.io = {Eigen::Vector2d((o.width - 1) / 2.0, (o.height - 1) / 2.0), o.principal_distance};
  const rotkit::Rotationd r0 = random_rotation(rng);
  seq.axis = draw<3>(g, rng).normalized();
  const rotkit::Rotationd jump =
      o.jump_frame >= 0 ? rotkit::Rotationd::from_axis_angle(draw<3>(g, rng).normalized(), o.jump_deg * rotkit::kDegree)
                        : rotkit::Rotationd::identity();
  std::vector<std::array<Eigen::Vector3d, 2>> world;
  auto place = [&](const Eigen::Vector3d& along_world) {
    const Eigen::Vector2d pixel(o.width * (2 * u(rng) - 0.5), o.height * (2 * u(rng) - 0.5));
    const double depth = 4 + 26 * u(rng);
    const Eigen::Vector3d ray = Eigen::Vector3d(pixel.x() - seq.io.principal_point.x(),
                                                pixel.y() - seq.io.principal_point.y(), o.principal_distance)
                                    .normalized();
    const Eigen::Vector3d centre = r0.inverse() * Eigen::Vector3d(depth * ray);
    const double half = (0.3 + 2.5 * u(rng)) * depth / 10;
    world.push_back({centre - half * along_world, centre + half * along_world});
  };
  // four times the segments over the enlarged field (2 × 2 the image), so
  // that about segments_per_direction fall into each view
  for (int k = 0; k < 3; ++k) {
    for (int n = 0; n < 4 * o.segments_per_direction; ++n) place(Eigen::Vector3d::Unit(k));
  }
  for (int n = 0; n < 4 * o.clutter_segments; ++n) place(draw<3>(g, rng).normalized());
  for (int t = 0; t < o.frames; ++t) {
    const double s = o.frames > 1 ? double(t) / (o.frames - 1) : 0.0;
    const double angle = o.turn_deg * rotkit::kDegree * 0.5 * (1 - std::cos(rotkit::kPi * s));
    SequenceFrame f;
    f.rotation = rotkit::Rotationd::from_axis_angle(seq.axis, angle) * r0;
    if (o.jump_frame >= 0 && t >= o.jump_frame) f.rotation = jump * f.rotation;
    f.empty = std::find(o.empty_frames.begin(), o.empty_frames.end(), t) != o.empty_frames.end();
    if (f.empty) {
      for (int n = 0; n < o.empty_frame_segments; ++n) {
        const Eigen::Vector2d m(u(rng) * (o.width - 1), u(rng) * (o.height - 1));
        const double angle2 = rotkit::kPi * u(rng), length = 20 + 80 * u(rng);
        const Eigen::Vector2d h = 0.5 * length * Eigen::Vector2d(std::cos(angle2), std::sin(angle2));
        Eigen::Vector2d p = m - h, q = m + h;
        if (scene_detail::clip(p, q, o.width, o.height)) f.segments.push_back({p, q});
      }
    } else {
      f.segments = view_world(world, f.rotation, seq.io, o, rng);
    }
    seq.frames.push_back(std::move(f));
  }
  return seq;
}

/// The relabelling g (an octahedral element: a signed permutation) with
/// `first_estimate` ≈ truth_0 g: the truth of every frame in the columns a
/// tracker keeps is truth_t g. The estimate must be within 45° of truth_0 g.
inline rotkit::Rotationd columns_of(const rotkit::Rotationd& first_estimate, const rotkit::Rotationd& first_truth) {
  const Eigen::Matrix3d m = (first_truth.inverse() * first_estimate).as_matrix();
  return rotkit::Rotationd::from_matrix(m.array().round().matrix());
}

}  // namespace rotkit_synthetic
