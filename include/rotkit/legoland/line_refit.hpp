#pragma once
// rotkit::legoland — the sub-pixel refit of a line segment on the image
// gradient, with the covariance of its position (Segment::covariance).
//
// A detector's segment is a hypothesis: somewhere near it lies a straight
// intensity edge. The refit looks for that edge across the segment at every
// pixel column (or row) it spans, to sub-pixel precision, and fits a line to
// the edge points by weighted least squares:
//
// 1. Stations: the segment runs mostly along one image axis (the major
//    axis); at each integer coordinate u of that axis, from `extension`
//    pixels before its start to `extension` pixels past its end, the pixels
//    of the minor axis within `search_halfwidth` of the segment (measured
//    across it) are read, without interpolation.
// 2. Edge point: the derivative across the segment, g·ν (ν the segment's
//    unit normal, signed by the edge's polarity), must have a strict local
//    maximum there, above `min_peak_snr` times its noise σ and within
//    `max_angle_deg` of ν in direction. A parabola through the logarithms
//    of the maximum and its two neighbours (exact for the Gaussian profile
//    of a blurred step edge) places the edge to sub-pixel precision,
//    δ = (ℓ₋ − ℓ₊) / (2 (ℓ₋ − 2ℓ₀ + ℓ₊)), ℓ = ln v; κ = v₀ (ℓ₋ − 2ℓ₀ + ℓ₊)
//    sets the point's relative weight κ² (the peak's position error is
//    about σ_v / |κ|).
// 3. Line: in the segment's frame (s along, o across) the edge points obey
//    o = a + b (s − s̄) with s̄ their weighted mean, so that a and b are
//    uncorrelated. Points beyond `outlier_threshold` σ are rejected (the
//    scale is started from the median absolute residual), three times.
// 4. Covariance: σ̂₀² = Σ w r² / (n − 2) from the residuals, the image's
//    own noise rather than an assumed σ. Neighbouring stations share the
//    smoothing kernel and the residuals of a real edge are correlated along
//    it, so the least-squares covariance of independent points is inflated
//    by (1 + ρ)/(1 − ρ), ρ the lag-one autocorrelation of the residuals
//    (the variance of the mean of an AR(1) series). Then
//    Σ_ab = (1 + ρ)/(1 − ρ) σ̂₀² diag(1 / Σw, 1 / Σ w (s − s̄)²).
// 5. Segment: the endpoints are the fitted line at the first and last
//    inlier station (the edge's supported extent), and the 2×2 covariance of
//    their displacements across the segment is J Σ_ab Jᵀ with
//    J = [1, s₁ − s̄; 1, s₂ − s̄].
//
// "Across" is ν = (−t_y, t_x), t = N(end − start): a positive displacement
// moves an endpoint to the left of the segment's direction in an image with
// y down (to the right in the usual drawing).

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "rotkit/constants.hpp"
#include "rotkit/detail/checks.hpp"
#include "rotkit/legoland/detail/statistics.hpp"
#include "rotkit/legoland/camera.hpp"

namespace rotkit {
namespace legoland {

/// Options of the sub-pixel refit (line_refit.hpp's header comment).
struct RefitOptions {
  /// Pixels across the segment searched for its edge. A detector's segment
  /// lies within about a pixel of its edge (LSD's rectangles are at most
  /// 1–2 px off), so 2.5 px holds it without reaching a neighbouring edge.
  double search_halfwidth = 2.5;
  /// Pixels beyond each end searched, so that the refit endpoints can reach
  /// the end of the edge a detector stopped short of.
  double extension = 3.0;
  /// The gradient's direction may deviate this much (degrees) from the
  /// segment's normal: LSD's own angle tolerance.
  double max_angle_deg = 22.5;
  /// An edge point's derivative peak must exceed this many σ of its noise
  /// (the noise measured on the image): below that a peak is as likely
  /// noise as edge.
  double min_peak_snr = 3.0;
  /// The fit needs edge points at this fraction of the segment's stations
  /// (and at least `min_points`); else the segment keeps its detector's
  /// position and no covariance.
  double min_support = 0.6;
  int min_points = 6;
  /// Edge points beyond this many σ of the line are rejected.
  double outlier_threshold = 3.0;

  /// Throws invalid_input for an option outside its range.
  void validate(const char* where) const {
    using rotkit::detail::require_option;
    using rotkit::detail::finite_positive;
    require_option(finite_positive(search_halfwidth), where, "RefitOptions::search_halfwidth", search_halfwidth,
                   "finite and positive");
    require_option(finite_positive(min_peak_snr), where, "RefitOptions::min_peak_snr", min_peak_snr, "finite and positive");
    require_option(finite_positive(outlier_threshold), where, "RefitOptions::outlier_threshold", outlier_threshold,
                   "finite and positive");
    require_option(extension >= 0 && std::isfinite(extension), where, "RefitOptions::extension", extension,
                   "finite and ≥ 0");
    require_option(max_angle_deg > 0 && max_angle_deg < 90, where, "RefitOptions::max_angle_deg", max_angle_deg,
                   "in (0, 90)");
    require_option(min_support >= 0 && min_support <= 1, where, "RefitOptions::min_support", min_support, "in [0, 1]");
    require_option(min_points >= 3, where, "RefitOptions::min_points", min_points, "at least 3");
  }
};

/// A gradient field to refit on: the x and y derivatives of the (smoothed)
/// image, row-major with `stride` elements per row, and the σ of one
/// derivative sample that the image noise alone causes.
template <typename T>
struct GradientView {
  const T* gx;
  const T* gy;
  int width;
  int height;
  std::ptrdiff_t stride;
  double noise_sigma;
};

/// The outcome of one refit: the refitted segment (with its covariance)
/// when the edge supports it.
struct LineFit {
  std::optional<Segment> segment;
  int stations = 0;  ///< stations searched within the segment's own extent
  int points = 0;    ///< inlier edge points
  double sigma0 = 0; ///< RMS weighted residual, pixels (scaled to the mean weight)
  double rho = 0;    ///< lag-one autocorrelation of the residuals
  double polarity = 1;  ///< +1: the gradient points along ν (the image is brighter to that side), −1 against
};

namespace detail {

/// One edge point in the segment's frame: s along, o across, weight w.
struct EdgePoint {
  double s, o, w;
};

/// The edge point of one station (step 2 of the header comment), if any.
template <typename T>
bool station_edge_point(const GradientView<T>& g, const Eigen::Vector2d& crossing, bool x_major,
                        const Eigen::Vector2d& nu, double polarity, double halfwidth, double cos_max_angle,
                        double min_peak, Eigen::Vector2d& point, double& curvature) {
  // Pixels of the minor axis whose offset across the segment is at most
  // `halfwidth`: moving one pixel along the minor axis moves |ν_minor| across.
  const double nu_minor = x_major ? nu.y() : nu.x();
  const double reach = halfwidth / std::abs(nu_minor);
  const double centre = x_major ? crossing.y() : crossing.x();
  const int u = int(std::lround(x_major ? crossing.x() : crossing.y()));
  const int minor_size = x_major ? g.height : g.width;
  const int major_size = x_major ? g.width : g.height;
  if (u < 0 || u >= major_size) return false;
  const int lo = std::max(1, int(std::ceil(centre - reach)));
  const int hi = std::min(minor_size - 2, int(std::floor(centre + reach)));
  if (hi < lo) return false;
  auto value = [&](int m, double* magnitude) {
    const std::ptrdiff_t at = x_major ? std::ptrdiff_t(m) * g.stride + u : std::ptrdiff_t(u) * g.stride + m;
    const double dx = double(g.gx[at]), dy = double(g.gy[at]);
    if (magnitude) *magnitude = std::hypot(dx, dy);
    return polarity * (dx * nu.x() + dy * nu.y());
  };
  int best = lo;
  double best_value = value(lo, nullptr);
  for (int m = lo + 1; m <= hi; ++m) {
    const double v = value(m, nullptr);
    if (v > best_value) {
      best_value = v;
      best = m;
    }
  }
  double magnitude = 0;
  const double v0 = value(best, &magnitude);
  if (!(v0 >= min_peak) || v0 < cos_max_angle * magnitude) return false;
  const double vm = value(best - 1, nullptr), vp = value(best + 1, nullptr);
  // A strict maximum whose neighbours are both read: a peak at the search
  // window's edge continues outside it and is not this segment's edge.
  if (!(v0 > vm && v0 > vp) || best == lo || best == hi) return false;
  // The derivative across a blurred step edge is a Gaussian: a parabola
  // through the logarithms of the three samples places its peak exactly,
  // where a parabola through the samples themselves is biased towards the
  // pixel centre (by 0.05 px for an axis-parallel edge 0.3 px off it).
  // Neighbours at or below zero (a very sharp edge) take the plain parabola.
  double delta;
  if (vm > 0 && vp > 0) {
    const double lm = std::log(vm), l0 = std::log(v0), lp = std::log(vp);
    const double log_curvature = lm - 2 * l0 + lp;  // < 0 at a strict maximum
    delta = (lm - lp) / (2 * log_curvature);
    // the peak's position error is about (σ_v / v0) / |κ_log|
    curvature = v0 * log_curvature;
  } else {
    curvature = vm - 2 * v0 + vp;  // < 0 at a strict maximum
    delta = (vm - vp) / (2 * curvature);
  }
  const double minor = best + delta;
  point = x_major ? Eigen::Vector2d(u, minor) : Eigen::Vector2d(minor, u);
  return true;
}

/// The weighted line o = a + b (s − s̄) through the points marked `in`, its
/// residuals, and σ̂₀² (step 3).
struct WeightedLine {
  double s_bar = 0, a = 0, b = 0, sum_w = 0, sum_wss = 0, sigma0_2 = 0;
};

inline WeightedLine fit_weighted_line(const std::vector<EdgePoint>& points, const std::vector<char>& in) {
  WeightedLine line;
  double sum_ws = 0, sum_wo = 0;
  int n = 0;
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (!in[k]) continue;
    line.sum_w += points[k].w;
    sum_ws += points[k].w * points[k].s;
    sum_wo += points[k].w * points[k].o;
    ++n;
  }
  if (n < 3 || !(line.sum_w > 0)) return line;
  line.s_bar = sum_ws / line.sum_w;
  line.a = sum_wo / line.sum_w;
  double sum_wso = 0;
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (!in[k]) continue;
    const double ds = points[k].s - line.s_bar;
    line.sum_wss += points[k].w * ds * ds;
    sum_wso += points[k].w * ds * points[k].o;
  }
  line.b = line.sum_wss > 0 ? sum_wso / line.sum_wss : 0;
  double chi2 = 0;
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (!in[k]) continue;
    const double r = points[k].o - line.a - line.b * (points[k].s - line.s_bar);
    chi2 += points[k].w * r * r;
  }
  line.sigma0_2 = chi2 / double(n - 2);
  return line;
}

inline double residual(const WeightedLine& line, const EdgePoint& p) {
  return p.o - line.a - line.b * (p.s - line.s_bar);
}

/// The polarity of the edge under a segment: the sign of Σ g·ν over its
/// pixels (the detector's direction does not say which side is brighter).
template <typename T>
double edge_polarity(const GradientView<T>& g, const Segment& s, const Eigen::Vector2d& nu) {
  const Eigen::Vector2d d = s.end - s.start;
  const int steps = std::max(1, int(std::ceil(d.norm())));
  double sum = 0;
  for (int k = 0; k <= steps; ++k) {
    const Eigen::Vector2d p = s.start + d * (double(k) / steps);
    const int x = int(std::lround(p.x())), y = int(std::lround(p.y()));
    if (x < 0 || y < 0 || x >= g.width || y >= g.height) continue;
    const std::ptrdiff_t at = std::ptrdiff_t(y) * g.stride + x;
    sum += double(g.gx[at]) * nu.x() + double(g.gy[at]) * nu.y();
  }
  return sum < 0 ? -1.0 : 1.0;
}

/// Step 1–2 of the refit: the edge points found at the stations, the
/// integer major coordinates from `extension` before the segment's start
/// to `extension` past its end, in (s, e) about the segment (ordered by s),
/// and how many stations lie on the segment itself.
struct StationPoints {
  std::vector<EdgePoint> points;
  int stations = 0;
};

template <typename T>
StationPoints station_points(const GradientView<T>& g, const Segment& segment, const Eigen::Vector2d& t,
                             const Eigen::Vector2d& nu, double length, double polarity, const RefitOptions& options) {
  StationPoints out;
  const bool x_major = std::abs(t.x()) >= std::abs(t.y());
  const double t_major = x_major ? t.x() : t.y();
  const double cos_max_angle = std::cos(options.max_angle_deg * kDegree);
  const double min_peak = options.min_peak_snr * g.noise_sigma;
  const double u_start = x_major ? segment.start.x() : segment.start.y();
  const double u_end = x_major ? segment.end.x() : segment.end.y();
  const double reach = options.extension * std::abs(t_major);
  const double u_lo = std::min(u_start, u_end) - reach, u_hi = std::max(u_start, u_end) + reach;
  out.points.reserve(std::size_t(u_hi - u_lo) + 2);
  for (int u = int(std::ceil(u_lo)); u <= int(std::floor(u_hi)); ++u) {
    const double s = (u - u_start) / t_major;
    if (s >= 0 && s <= length) ++out.stations;
    Eigen::Vector2d point;
    double curvature = 0;
    if (!station_edge_point(g, segment.start + s * t, x_major, nu, polarity, options.search_halfwidth, cos_max_angle,
                            min_peak, point, curvature)) {
      continue;
    }
    const Eigen::Vector2d rel = point - segment.start;
    out.points.push_back(EdgePoint{rel.dot(t), rel.dot(nu), curvature * curvature});
  }
  if (t_major < 0) std::reverse(out.points.begin(), out.points.end());  // ordered by s
  return out;
}

/// Step 3: the weighted line through the points, robustly. The scale comes
/// from the median absolute weighted residual of the fit to all points,
/// then three rounds of rejection beyond `threshold` σ and refit. Nothing
/// when fewer than `needed` points stay or the fit is degenerate.
struct RobustLine {
  WeightedLine line;
  std::vector<char> in;
  int inliers = 0;
};

inline std::optional<RobustLine> robust_line(const std::vector<EdgePoint>& points, int needed, double threshold) {
  RobustLine out;
  out.in.assign(points.size(), 1);
  out.line = fit_weighted_line(points, out.in);
  std::vector<double> scaled(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    scaled[k] = std::abs(residual(out.line, points[k])) * std::sqrt(points[k].w);
  }
  std::nth_element(scaled.begin(), scaled.begin() + std::ptrdiff_t(scaled.size() / 2), scaled.end());
  double sigma = scaled[scaled.size() / 2] / kNormalMedianAbsolute;  // a normal σ from its MAD
  out.inliers = int(points.size());
  for (int round = 0; round < 3; ++round) {
    if (!(sigma > 0)) sigma = std::sqrt(std::max(out.line.sigma0_2, 0.0));
    if (!(sigma > 0)) break;  // an exact line: nothing to reject
    out.inliers = 0;
    for (std::size_t k = 0; k < points.size(); ++k) {
      out.in[k] = std::abs(residual(out.line, points[k])) * std::sqrt(points[k].w) <= threshold * sigma;
      out.inliers += out.in[k];
    }
    if (out.inliers < needed) return std::nullopt;
    out.line = fit_weighted_line(points, out.in);
    sigma = std::sqrt(std::max(out.line.sigma0_2, 0.0));
  }
  if (!(out.line.sum_wss > 0) || !std::isfinite(out.line.a) || !std::isfinite(out.line.b)) return std::nullopt;
  return out;
}

/// Step 4: the lag-one autocorrelation of the standardised residuals of
/// neighbouring inliers, clipped to [0, 0.95] (negative correlation would
/// shrink the covariance below the independent case, which a smoothed image
/// does not give), and the first and last inlier's s.
struct ResidualCorrelation {
  double rho = 0;
  double s_first = 0, s_last = 0;
};

inline ResidualCorrelation residual_correlation(const std::vector<EdgePoint>& points, const RobustLine& fit) {
  ResidualCorrelation out;
  double lag0 = 0, lag1 = 0, previous = 0;
  bool have_previous = false, first = true;
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (!fit.in[k]) {
      have_previous = false;
      continue;
    }
    const double r = residual(fit.line, points[k]) * std::sqrt(points[k].w);
    lag0 += r * r;
    if (have_previous) lag1 += r * previous;
    previous = r;
    have_previous = true;
    if (first) out.s_first = points[k].s;
    out.s_last = points[k].s;
    first = false;
  }
  out.rho = lag0 > 0 ? std::clamp(lag1 / lag0, 0.0, 0.95) : 0.0;
  return out;
}

}  // namespace detail

/// Refits one segment on a gradient field (the header comment's five steps).
/// `fit.segment` is empty when the edge does not support a line there: too
/// few edge points, or a degenerate fit.
template <typename T>
LineFit refit_segment(const GradientView<T>& g, const Segment& segment, const RefitOptions& options) {
  options.validate("legoland::refit_segment");
  LineFit fit;
  const Eigen::Vector2d d = segment.end - segment.start;
  const double length = d.norm();
  if (!(length > 0) || !segment.start.allFinite() || !segment.end.allFinite()) return fit;
  const Eigen::Vector2d t = d / length, nu(-t.y(), t.x());
  const double polarity = detail::edge_polarity(g, segment, nu);
  const detail::StationPoints found = detail::station_points(g, segment, t, nu, length, polarity, options);
  const std::vector<detail::EdgePoint>& points = found.points;
  fit.stations = found.stations;
  const int needed = std::max(options.min_points, int(std::ceil(options.min_support * fit.stations)));
  if (int(points.size()) < needed) return fit;

  // The mean weight scales σ̂₀ back to pixels for the diagnostics.
  double mean_w = 0;
  for (const detail::EdgePoint& p : points) mean_w += p.w;
  mean_w /= double(points.size());
  if (!(mean_w > 0)) return fit;

  const std::optional<detail::RobustLine> robust = detail::robust_line(points, needed, options.outlier_threshold);
  if (!robust) return fit;
  const detail::WeightedLine& line = robust->line;
  const detail::ResidualCorrelation correlation = detail::residual_correlation(points, *robust);
  const double rho = correlation.rho;
  const double inflation = (1 + rho) / (1 - rho);
  const double var_a = inflation * line.sigma0_2 / line.sum_w;
  const double var_b = inflation * line.sigma0_2 / line.sum_wss;

  // Step 5: the endpoints on the line at the first and last inlier, and
  // their covariance across it.
  auto on_line = [&](double s) {
    return Eigen::Vector2d(segment.start + s * t + (line.a + line.b * (s - line.s_bar)) * nu);
  };
  const double s_first = correlation.s_first, s_last = correlation.s_last;
  Segment out;
  out.start = on_line(s_first);
  out.end = on_line(s_last);
  if (!((out.end - out.start).norm() > 0)) return fit;
  const double j1 = s_first - line.s_bar, j2 = s_last - line.s_bar;
  Eigen::Matrix2d c;
  c << var_a + j1 * j1 * var_b, var_a + j1 * j2 * var_b, var_a + j1 * j2 * var_b, var_a + j2 * j2 * var_b;
  out.covariance = c;
  fit.segment = out;
  fit.points = robust->inliers;
  fit.sigma0 = std::sqrt(std::max(line.sigma0_2, 0.0) / mean_w);
  fit.rho = rho;
  fit.polarity = polarity;
  return fit;
}

}  // namespace legoland
}  // namespace rotkit
