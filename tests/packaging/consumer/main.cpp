// Uses each exported target once; exits 0 when the results are right.
#include <rotkit/legoland.hpp>
#include <rotkit/rotkit.hpp>
#ifdef CONSUMER_WITH_OPENCV
#include <rotkit/legoland/image_record.hpp>
#include <rotkit/legoland/opencv.hpp>
#ifndef ROTKIT_LEGOLAND_PRECOMPILED
#error "rotkit::legoland_precompiled should define ROTKIT_LEGOLAND_PRECOMPILED"
#endif
#endif

#include <cstdio>

int main() {
  const auto a = rotkit::Rotationd::from_axis_angle(Eigen::Vector3d::UnitZ(), 0.5);
  const auto b = rotkit::Rotationd::from_euler("xyz", Eigen::Vector3d(0.1, 0.2, 0.3));
  const double err = (a * b).angle_to(rotkit::Rotationd::from_matrix(a.as_matrix() * b.as_matrix()));
  const rotkit::legoland::InteriorOrientation io{Eigen::Vector2d(320, 240), 500};
  const Eigen::Vector3d ray = rotkit::legoland::direction(Eigen::Vector2d(320, 240), io);
  std::printf("rotkit consumer: composition error %.3g, principal ray z %.3f\n", err, ray.z());
  bool record_ok = true;
#ifdef CONSUMER_WITH_OPENCV
  // rotkit::image_record: a record of no segments says why there is no estimate
  const rotkit::legoland::ImageInput input;
  const auto camera = rotkit::legoland::estimate_camera(input.segments, rotkit::legoland::ImageSize{640, 480});
  record_ok = rotkit::legoland::estimate_record(input, camera, rotkit::legoland::Method::grouping, 0)["status"] ==
              "too_few_segments";
#endif
  return (err < 1e-15 && ray.z() == 1.0 && record_ok) ? 0 : 1;
}
