#include <rotkit/legoland/line_refit.hpp>
#include <rotkit/legoland/line_refit.hpp>  // and idempotent

#include <cmath>
#include <vector>

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/line_refit.hpp") {
  // The gradient of a blurred horizontal step edge at y = 20.3: gy is a
  // Gaussian of σ 1 px across it, gx zero; the detector's segment is 0.6 px off.
  const int w = 64, h = 40;
  std::vector<float> gx(std::size_t(w * h), 0.0f), gy(std::size_t(w * h), 0.0f);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) gy[std::size_t(y * w + x)] = float(50 * std::exp(-0.5 * (y - 20.3) * (y - 20.3)));
  }
  const rotkit::legoland::GradientView<float> view{gx.data(), gy.data(), w, h, w, 0.5};
  const rotkit::legoland::Segment detected{Eigen::Vector2d(10, 20.9), Eigen::Vector2d(50, 20.9)};
  const rotkit::legoland::LineFit fit = rotkit::legoland::refit_segment(view, detected, rotkit::legoland::RefitOptions());
  return fit.segment && std::abs(fit.segment->start.y() - 20.3) < 0.05 && std::abs(fit.segment->end.y() - 20.3) < 0.05 &&
         fit.segment->covariance.has_value();
}
