#include <rotkit/legoland/segment_joining.hpp>
#include <rotkit/legoland/segment_joining.hpp>  // and idempotent

#include <cmath>
#include <vector>

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/segment_joining.hpp") {
  // One horizontal step edge at y = 20.3 (gy a Gaussian of σ 1 px across
  // it), detected as two pieces with a 3 px gap: they are joined into one.
  const int w = 96, h = 40;
  std::vector<float> gx(std::size_t(w * h), 0.0f), gy(std::size_t(w * h), 0.0f);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double noise = 0.01 * std::sin(12.9898 * x + 78.233 * y);  // a little, so that the fits have residuals
      gy[std::size_t(y * w + x)] = float(50 * std::exp(-0.5 * (y - 20.3) * (y - 20.3)) + noise);
    }
  }
  namespace ll = rotkit::legoland;
  const ll::GradientView<float> view{gx.data(), gy.data(), w, h, w, 0.01};
  std::vector<ll::EdgePiece> pieces;
  for (const ll::Segment& s : {ll::Segment{Eigen::Vector2d(10, 20.5), Eigen::Vector2d(45, 20.5)},
                               ll::Segment{Eigen::Vector2d(48, 20.1), Eigen::Vector2d(85, 20.1)}}) {
    const ll::LineFit fit = ll::refit_segment(view, s, ll::RefitOptions());
    if (!fit.segment) return false;
    pieces.push_back(ll::EdgePiece::of(fit));
  }
  const ll::JoinedSegments joined = ll::join_segments(view, pieces, ll::RefitOptions(), ll::JoinOptions());
  return joined.segments.size() == 1 && joined.lines_joined == 1 && joined.segments[0].length() > 70;
}
