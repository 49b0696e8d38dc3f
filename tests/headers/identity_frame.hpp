#pragma once
// Twelve segments of the identity frame for the header-alone tests of the
// legoland internals: x lines horizontal, y lines vertical, z lines through
// the principal point. Like alone.hpp it includes nothing: the header under
// test must bring Segment, InteriorOrientation and <vector> itself.

namespace rotkit_test {

inline const rotkit::legoland::InteriorOrientation identity_frame_camera{Eigen::Vector2d(320, 240), 500};

inline std::vector<rotkit::legoland::Segment> identity_frame_segments() {
  std::vector<rotkit::legoland::Segment> segments;
  for (int i = 0; i < 4; ++i) {
    segments.push_back({Eigen::Vector2d(100 + 10 * i, 60 + 40 * i), Eigen::Vector2d(220 + 10 * i, 60 + 40 * i)});
    segments.push_back({Eigen::Vector2d(400 + 30 * i, 50), Eigen::Vector2d(400 + 30 * i, 170)});
    segments.push_back({Eigen::Vector2d(320 + 20 * (i + 1), 240 + 15 * (2 - i)),
                        Eigen::Vector2d(320 + 80 * (i + 1), 240 + 60 * (2 - i))});
  }
  return segments;
}

}  // namespace rotkit_test
