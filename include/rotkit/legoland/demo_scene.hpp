#pragma once
// The synthetic legoland scene of `rotkit-legoland --demo`: box-shaped
// buildings with windows on a ground plane, some clutter, seen by a camera of
// known rotation and interior orientation, rendered with OpenCV.

#include <rotkit/constants.hpp>
#include <rotkit/legoland/camera.hpp>
#include <rotkit/legoland/opencv.hpp>  // the one header that includes OpenCV
#include <rotkit/rotation.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <vector>

namespace rotkit::legoland::demo {

struct DemoScene {
  cv::Mat image;
  rotkit::Rotationd rotation;  // columns: the world axes (east, north, up) in the camera frame
  rotkit::legoland::InteriorOrientation io;
};

namespace detail {

using Eigen::Vector3d;

/// A flat convex quadrilateral of the scene, in world coordinates.
struct Polygon {
  std::array<Vector3d, 4> corners;
  cv::Scalar colour;
  double depth;  // of the object it belongs to: far objects are drawn first
};

/// The ground, and the kerbs and road markings along the street (north).
inline void add_street(std::vector<Polygon>& polygons) {
  polygons.push_back({{Vector3d(-300, -300, 0), Vector3d(300, -300, 0), Vector3d(300, 600, 0), Vector3d(-300, 600, 0)},
                      cv::Scalar(110, 118, 115), 1e9});
  for (const double x : {-6.0, 6.0}) {
    polygons.push_back({{Vector3d(x - 0.15, -300, 0), Vector3d(x + 0.15, -300, 0), Vector3d(x + 0.15, 300, 0),
                         Vector3d(x - 0.15, 300, 0)},
                        cv::Scalar(200, 205, 205), 1e8});
  }
  for (int m = 0; m < 30; ++m) {
    const double y = -28 + 8 * m;
    polygons.push_back({{Vector3d(-0.1, y, 0), Vector3d(0.1, y, 0), Vector3d(0.1, y + 3, 0), Vector3d(-0.1, y + 3, 0)},
                        cv::Scalar(230, 235, 235), 1e8});
  }
}

/// A grid of dark window rectangles just in front of the face from a to b
/// (its lower edge) of height h, pointing `outward`.
inline void add_windows(std::vector<Polygon>& polygons, const Vector3d& a, const Vector3d& b, double h,
                        const Vector3d& outward, double shade, double depth) {
  const Vector3d along = b - a, out = 0.05 * outward;
  const int columns = std::max(2, int(along.norm() / 3)), rows = std::max(2, int(h / 3.5));
  for (int i = 0; i < columns; ++i) {
    for (int j = 0; j < rows; ++j) {
      const double s0 = (i + 0.25) / columns, s1 = (i + 0.75) / columns;
      const double t0 = (j + 0.3) / rows * h, t1 = (j + 0.75) / rows * h;
      polygons.push_back({{a + s0 * along + Vector3d(0, 0, t0) + out, a + s1 * along + Vector3d(0, 0, t0) + out,
                           a + s1 * along + Vector3d(0, 0, t1) + out, a + s0 * along + Vector3d(0, 0, t1) + out},
                          cv::Scalar(70 * shade, 60 * shade, 50 * shade),
                          depth});
    }
  }
}

/// Buildings: boxes on both sides of the street, with windows on the faces
/// that face the camera (back faces culled; each box is convex, so its
/// visible faces do not overlap and are drawn in any order). Draws two
/// numbers from rng per building.
template <class DepthOf, class Uniform>
void add_buildings(std::vector<Polygon>& polygons, const Vector3d& eye, DepthOf&& depth_of, Uniform&& u) {
  const double lots[][4] = {{-40, -5, 18, 14}, {-24, 12, 14, 22}, {-42, 32, 20, 30}, {8, -8, 12, 10},
                            {10, 12, 16, 26}, {9, 36, 18, 16}, {-30, 62, 20, 24}, {8, 60, 22, 34}};
  for (const auto& lot : lots) {
    const double x0 = lot[0], y0 = lot[1], w = lot[2], h = lot[3], d = 10 + 8 * u();
    const Vector3d c000(x0, y0, 0), c100(x0 + w, y0, 0), c010(x0, y0 + d, 0), c110(x0 + w, y0 + d, 0);
    const Vector3d up(0, 0, h);
    const double tone = 150 + 60 * u();
    const double depth = depth_of(Vector3d(x0 + w / 2, y0 + d / 2, h / 2));
    // south, west, east, north faces, each from its lower-left corner seen from outside
    const std::array<std::array<Vector3d, 4>, 4> faces = {{{c000, c100, c100 + up, c000 + up},
                                                           {c010, c000, c000 + up, c010 + up},
                                                           {c100, c110, c110 + up, c100 + up},
                                                           {c110, c010, c010 + up, c110 + up}}};
    const double shade[4] = {1.0, 0.75, 0.85, 0.7};
    for (std::size_t f = 0; f < faces.size(); ++f) {
      const Vector3d a = faces[f][0], b = faces[f][1];
      const Vector3d outward = (b - a).cross(up).normalized();
      if (outward.dot(eye - a) <= 0) continue;  // a back face
      polygons.push_back({faces[f], cv::Scalar(tone * shade[f], tone * shade[f] * 0.95, tone * shade[f] * 0.9), depth});
      add_windows(polygons, a, b, h, outward, shade[f], depth);
    }
  }
}

/// The painter's algorithm: far to near, each polygon clipped to the near
/// plane and projected with io.
inline void draw_polygons(cv::Mat& image, std::vector<Polygon> polygons, const Eigen::Matrix3d& camera_from_world,
                          const Vector3d& eye, const rotkit::legoland::InteriorOrientation& io) {
  std::stable_sort(polygons.begin(), polygons.end(),
                   [](const Polygon& a, const Polygon& b) { return a.depth > b.depth; });
  const double near = 0.5;
  for (const Polygon& p : polygons) {
    std::vector<Vector3d> camera;  // the corners in the camera frame, clipped to z ≥ near
    for (std::size_t i = 0; i < p.corners.size(); ++i) {
      const Vector3d a = camera_from_world * (p.corners[i] - eye);
      const Vector3d b = camera_from_world * (p.corners[(i + 1) % p.corners.size()] - eye);
      if (a.z() >= near) camera.push_back(a);
      if ((a.z() >= near) != (b.z() >= near)) camera.push_back(a + (b - a) * ((near - a.z()) / (b.z() - a.z())));
    }
    if (camera.size() < 3) continue;
    std::vector<cv::Point> points;
    for (const Vector3d& x : camera) {
      const double px = io.principal_point.x() + io.principal_distance * x.x() / x.z();
      const double py = io.principal_point.y() + io.principal_distance * x.y() / x.z();
      points.emplace_back(int(std::lround(std::clamp(px, -1e5, 1e5) * 16)), int(std::lround(std::clamp(py, -1e5, 1e5) * 16)));
    }
    cv::fillConvexPoly(image, points, p.colour, cv::LINE_AA, 4);
  }
}

/// Clutter: trees and bushes (ellipses), a few wires (slanted lines). One
/// draw per statement: the evaluation order of call arguments differs
/// between compilers, and the picture must not.
template <class Uniform>
void draw_clutter(cv::Mat& image, Uniform&& u) {
  const int width = image.cols, height = image.rows;
  for (int n = 0; n < 12; ++n) {
    const double x = u(), y = u(), rx = u(), ry = u(), green = u();
    cv::ellipse(image, cv::Point(int(x * width), int(height * (0.55 + 0.4 * y))),
                cv::Size(8 + int(20 * rx), 10 + int(25 * ry)), 0, 0, 360, cv::Scalar(40, 90 + 60 * green, 40),
                cv::FILLED, cv::LINE_AA);
  }
  for (int n = 0; n < 3; ++n) {
    const double left = u(), right = u();
    cv::line(image, cv::Point(0, int(height * 0.1 * left)), cv::Point(width, int(height * 0.3 * right)),
             cv::Scalar(30, 30, 30), 1, cv::LINE_AA);
  }
}

/// Sensor noise (σ 3 grey levels) and a slight blur. The noise comes from a
/// generator of the scene's own seed, not OpenCV's global one, so that the
/// same seed renders the same image whatever the process drew before.
inline cv::Mat with_sensor_noise(const cv::Mat& image, std::uint64_t seed) {
  cv::Mat noise(image.size(), CV_16SC3);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(3));
  cv::Mat noisy, out;
  image.convertTo(noisy, CV_16SC3);
  noisy += noise;
  noisy.convertTo(out, CV_8UC3);
  cv::GaussianBlur(out, out, cv::Size(3, 3), 0.6);
  return out;
}

}  // namespace detail

/// Renders the demo scene. World frame: x east, y north, z up; the camera
/// stands at `eye`, turned by yaw about z, pitched and rolled a little, and
/// then by `turn` (in its own frame: the scene's rotation becomes turn R,
/// the picture a camera turned by `turn` takes; the tracker's sequences).
inline DemoScene render_demo_scene(int width = 640, int height = 480, std::uint64_t seed = 7,
                                   const rotkit::Rotationd& turn = rotkit::Rotationd::identity()) {
  using Eigen::Vector3d;
  DemoScene scene;
  scene.io = {Eigen::Vector2d((width - 1) / 2.0, (height - 1) / 2.0), 0.95 * width};
  const double deg = rotkit::kDegree;
  // camera axes in world coordinates: x right, y down, z forward
  const rotkit::Rotationd look = rotkit::Rotationd::from_euler("ZXY", Vector3d(-18 * deg, 10 * deg, -3 * deg));
  const Eigen::Matrix3d world_from_camera_base = (Eigen::Matrix3d() << 1, 0, 0, 0, 0, 1, 0, -1, 0).finished();
  const Eigen::Matrix3d world_from_camera = look.as_matrix() * world_from_camera_base;
  const Eigen::Matrix3d camera_from_world = turn.as_matrix() * world_from_camera.transpose();
  scene.rotation = rotkit::Rotationd::from_matrix(camera_from_world);
  const Vector3d eye(-2, -40, 1.7);

  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0, 1);
  auto u = [&] { return uniform(rng); };
  auto depth_of = [&](const Vector3d& world) { return (camera_from_world * (world - eye)).z(); };
  std::vector<detail::Polygon> polygons;
  detail::add_street(polygons);
  detail::add_buildings(polygons, eye, depth_of, u);

  cv::Mat image(height, width, CV_8UC3, cv::Scalar(235, 215, 190));  // sky
  detail::draw_polygons(image, std::move(polygons), camera_from_world, eye, scene.io);
  detail::draw_clutter(image, u);
  scene.image = detail::with_sensor_noise(image, seed);
  return scene;
}

}  // namespace rotkit::legoland::demo
