#pragma once
// rotkit::legoland — a segment as both estimators see it (Observation), and
// its noise model.
//
// A segment's interpretation plane has the normal n = N(a × b), a and b the
// endpoint rays (x − x0, y − y0, c) (paper eq. 20). For a scene direction d
// the residual is r = n·d (the sine of the angle between d and the plane).
// With isotropic endpoint noise σ (pixels), first-order propagation through
// m = a × b gives
//   var r = σ² (|(b × d)_xy|² + |(d × a)_xy|²) / |m|²  +  σ_model²,
// which grows for short segments and for segments far from d's vanishing
// point; σ_model is a floor for what the pinhole-and-Manhattan model misses
// (lens distortion, not quite orthogonal buildings). z = r / √(var r).
//
// A segment with a covariance of its own (Segment::covariance: the endpoints'
// displacements e = (e_s, e_e) across it, from a line fit) uses it instead:
// only displacements across a segment move its plane (one along it leaves
// the line as it is), so with ν the segment's image normal
//   var r = k uᵀ C u / |m|²  +  σ_model²,   u = (ν·(b × d)_xy, ν·(d × a)_xy),
// the isotropic formula's across part with σ² I replaced by k C (k the
// refit's variance factor on real images, RefinementOptions::covariance_scale).

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <vector>

#include "rotkit/constants.hpp"
#include "rotkit/detail/checks.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/estimate.hpp"

namespace rotkit {
namespace legoland {
namespace detail {

// kPi and kDegree: rotkit/constants.hpp


/// A usable segment, prepared once.
template <typename S = double>
struct Observation {
  // What classifying a segment reads first (NoiseModel::z2_at_most) comes
  // first, in one cache line.
  Vector3<S> n;  // unit normal of the interpretation plane
  S inv_m2;      // 1 / |a × b|²
  S spread2;     // (|a|² + |b|²) / |a × b|² (× the larger stretch²): bounds var r over all d (NoiseModel::variance_bound)
  S covariance_trace = 0;  // of cross_covariance
  /// The segment's own covariance (Segment::covariance) and its image
  /// normal ν, when it has one; else the isotropic endpoint σ applies.
  bool has_covariance = false;
  Vector3<S> a;  // ray of the start point (x − x0, y − y0, c)
  Vector3<S> b;  // ray of the end point
  /// The isotropic endpoint σ's stretch² at the start and the end (1 for a
  /// pinhole): the noise is the picture's, the rays the undistorted ones.
  S start_stretch2 = 1, end_stretch2 = 1;
  Vector3<S> along_a;  // (n × a)/|a|: d·along_a is the sine from a to d about n
  Vector3<S> along_b;  // (b × n)/|b|: d·along_b is the sine from d to b about n
  S inv_m;       // 1 / |a × b|
  S log_turn_bound2;  // 2 log of a bound of NoiseModel::turn_slope over all unit d
  S length;      // pixels
  int index;          // position in the input
  Vector2<S> turn_nu;  // unit image normal of the segment, for NoiseModel::turn_slope
  Vector2<S> nu = Vector2<S>::Zero();
  Matrix2<S> cross_covariance = Matrix2<S>::Zero();
};

/// The usable segments (finite, at least `min_length` long in the picture as
/// taken), in input order, undistorted by io's lens model (camera.hpp: their
/// endpoints and covariances; a segment beyond the model's reach is left
/// out). Throws for non-finite coordinates and a bad interior orientation.
template <typename S = double>
std::vector<Observation<S>> prepare(const std::vector<BasicSegment<S>>& segments, const BasicInteriorOrientation<S>& io,
                                        detail::NonDeduced<S> min_length, const char* where) {
  check_interior_orientation(io, where);
  std::vector<Observation<S>> obs;
  obs.reserve(segments.size());
  BasicSegment<S> undistorted;
  Vector2<S> stretch = Vector2<S>::Ones();
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const BasicSegment<S>& detected = segments[i];
    if (!detected.start.allFinite() || !detected.end.allFinite()) {
      std::ostringstream out;
      out << "segment " << i << " has a non-finite coordinate";
      rotkit::detail::fail(where, out.str());
    }
    // the minimum length is the detector's, in the picture as taken
    const S detected_length = detected.length();
    if (!(detected_length >= min_length) || detected_length == 0) continue;
    if (detected.covariance) {
      const Matrix2<S>& c = *detected.covariance;
      // |c01|² ≤ c00 c11 up to the rounding of a covariance computed in double
      constexpr S roundoff = 8 * std::numeric_limits<S>::epsilon();
      if (!c.allFinite() || !(c(0, 0) >= 0) || !(c(1, 1) >= 0) || c(0, 1) != c(1, 0) ||
          c(0, 1) * c(0, 1) > c(0, 0) * c(1, 1) * (1 + roundoff)) {
        std::ostringstream out;
        out << "segment " << i << " has a covariance that is not symmetric positive semi-definite";
        rotkit::detail::fail(where, out.str());
      }
    }
    if (io.distortion != 0) {
      // the segment of the pinhole camera (camera.hpp, undistort_segment)
      undistorted = undistort_unchecked(detected, io, stretch);
      if (!undistorted.start.allFinite() || !undistorted.end.allFinite() || !stretch.allFinite()) {
        continue;  // beyond the lens model
      }
    }
    const BasicSegment<S>& s = io.distortion != 0 ? undistorted : detected;
    const S length = io.distortion != 0 ? s.length() : detected_length;
    if (!(length > 0)) continue;
    Observation<S> o;
    o.a = ray(s.start, io);
    o.b = ray(s.end, io);
    const Vector3<S> m = o.a.cross(o.b);
    const S m2 = m.squaredNorm();
    if (!(m2 > 0) || !std::isfinite(m2)) continue;
    o.n = m / std::sqrt(m2);
    o.along_a = o.n.cross(o.a) / o.a.norm();
    o.along_b = o.b.cross(o.n) / o.b.norm();
    o.inv_m2 = 1 / m2;
    o.inv_m = std::sqrt(o.inv_m2);
    o.start_stretch2 = stretch.x() * stretch.x();
    o.end_stretch2 = stretch.y() * stretch.y();
    o.spread2 = (o.a.squaredNorm() + o.b.squaredNorm()) * o.inv_m2 * std::max(o.start_stretch2, o.end_stretch2);
    const Vector2<S> t = (o.b - o.a).template head<2>().normalized();
    o.turn_nu = Vector2<S>(-t.y(), t.x());
    // |ν·(d × a)_xy| ≤ |a| and |ν·(b × d)_xy| ≤ |b| in turn_slope
    o.log_turn_bound2 = 2 * std::log(S(0.5) * length * (o.a.norm() + o.b.norm()) * o.inv_m);
    o.length = length;
    o.index = int(i);
    if (s.covariance) {
      const Vector2<S> along = (s.end - s.start) / length;
      o.has_covariance = true;
      o.nu = Vector2<S>(-along.y(), along.x());
      o.cross_covariance = *s.covariance;
      o.covariance_trace = s.covariance->trace();
    }
    obs.push_back(o);
  }
  return obs;
}

/// The relative room variance_bound leaves for rounding: residual()'s
/// variance is computed to a few ulps, the bound is loose by far more.
template <typename S>
constexpr S kVarianceBoundSlack = 64 * std::numeric_limits<S>::epsilon();

/// The noise model in the units of r = n·d.
template <typename S = double>
struct NoiseModel {
  S sigma2;  // endpoint σ² (pixels²)
  S covariance_scale;  // factor of a segment's own covariance
  S floor2;  // sin²(σ_model)
  S threshold2;
  /// E[z² | |z| ≤ t] for z ~ N(0, 1): the inliers are the residuals within
  /// the threshold t, so Σ z² over them falls short of its untruncated
  /// expectation by this factor, 1 − 2tφ(t)/(2Φ(t) − 1) (0.973 for t = 3).
  /// The variance factor divides by it, or the covariance would be 7 %
  /// optimistic (synthetic protocol: mean NEES 3.37 for 3.11).
  S truncation;

  explicit NoiseModel(const RefinementOptions& o)
      : sigma2(S(o.endpoint_sigma * o.endpoint_sigma)),
        covariance_scale(S(positive_scale(o.covariance_scale))),
        floor2(S(std::pow(std::sin(o.model_sigma_deg * kDegree), 2))),
        threshold2(S(o.inlier_threshold * o.inlier_threshold)),
        truncation(S(truncated_second_moment(o.inlier_threshold))) {}

  static double positive_scale(double k) {
    rotkit::detail::require_option(k > 0 && std::isfinite(k), "legoland::RefinementOptions",
                                   "RefinementOptions::covariance_scale", k, "finite and positive");
    return k;
  }

  static double truncated_second_moment(double t) {
    if (!(t > 0)) return 1;
    const double density = std::exp(-0.5 * t * t) / std::sqrt(2 * kPi);
    const double mass = std::erf(t / std::sqrt(2.0));
    return mass > 0 ? std::max(1 - 2 * t * density / mass, 1e-3) : 1;
  }

  /// r = n·d and its variance.
  void residual(const Observation<S>& o, const Vector3<S>& d, S& r, S& var) const {
    r = o.n.dot(d);
    const S bx = o.b.y() * d.z() - o.b.z() * d.y(), by = o.b.z() * d.x() - o.b.x() * d.z();
    const S ax = d.y() * o.a.z() - d.z() * o.a.y(), ay = d.z() * o.a.x() - d.x() * o.a.z();
    if (o.has_covariance) {
      const S us = o.nu.x() * bx + o.nu.y() * by, ue = o.nu.x() * ax + o.nu.y() * ay;
      const Matrix2<S>& c = o.cross_covariance;
      var = covariance_scale * (us * us * c(0, 0) + 2 * us * ue * c(0, 1) + ue * ue * c(1, 1)) * o.inv_m2 + floor2;
    } else {
      var = sigma2 * (o.start_stretch2 * (bx * bx + by * by) + o.end_stretch2 * (ax * ax + ay * ay)) * o.inv_m2 + floor2;
    }
  }
  S z2(const Observation<S>& o, const Vector3<S>& d) const {
    S r, var;
    residual(o, d, r, var);
    return r * r / var;
  }

  /// An upper bound of var r over all unit d, with room for the rounding of
  /// residual(): |(b × d)_xy| ≤ |b| and |(d × a)_xy| ≤ |a|, and a segment's
  /// own covariance adds at most its trace (it is positive semi-definite).
  S variance_bound(const Observation<S>& o) const {
    const S scale = o.has_covariance ? covariance_scale * o.covariance_trace : sigma2;
    return (scale * o.spread2 + floor2) * (1 + kVarianceBoundSlack<S>);
  }

  /// Whether z² ≤ `bound` at d, with z² then in `z2` (the value z2() gives).
  /// Most segments are far from most directions: their residual alone,
  /// beyond `bound` even at the largest variance they can have, decides.
  bool z2_at_most(const Observation<S>& o, const Vector3<S>& d, S bound, S& z2_out) const {
    const S r = o.n.dot(d);
    if (r * r > bound * variance_bound(o)) return false;
    z2_out = z2(o, d);
    return z2_out <= bound;
  }

  /// |dr/dθ| for a turn of the segment about its midpoint by θ: its endpoints
  /// move by ∓(L/2) dθ along the image normal ν, and dr = (dp_s·(b × d)_xy +
  /// dp_e·(d × a)_xy) / |m| (the propagation of residual()).
  static S turn_slope(const Observation<S>& o, const Vector3<S>& d) {
    const Vector2<S>& nu = o.turn_nu;
    const Vector2<S> bd(o.b.y() * d.z() - o.b.z() * d.y(), o.b.z() * d.x() - o.b.x() * d.z());
    const Vector2<S> da(d.y() * o.a.z() - d.z() * o.a.y(), d.z() * o.a.x() - d.x() * o.a.z());
    return S(0.5) * o.length * std::abs(nu.dot(da) - nu.dot(bd)) * o.inv_m;
  }

  /// σ_θ = √(var r) / |dr/dθ|: the segment's angular precision in the image
  /// (radians) towards the vanishing point of d; +∞ where r does not depend
  /// on the turn.
  S angular_sigma(const Observation<S>& o, const Vector3<S>& d) const {
    S r, var;
    residual(o, d, r, var);
    const S slope = turn_slope(o, d);
    return slope > 0 ? std::sqrt(var) / slope : std::numeric_limits<S>::infinity();
  }
};

/// Whether the vanishing point of d could belong to the segment: the image of
/// a 3D segment approaches its vanishing point but never contains it, so a
/// segment whose extent covers the point (d or −d strictly between the end
/// rays, beyond a margin of 0.003 in the sines, ~0.2°) is not along d —
/// such a line only passes through the point by chance.
template <typename S = double>
bool admissible(const Observation<S>& o, const detail::NonDeduced<Vector3<S>>& d) {
  // sines of the angles from a to d and from d to b, signed about the normal
  const S s = d.dot(o.along_a), t = d.dot(o.along_b);
  constexpr S margin = S(0.003);
  return !((s > margin && t > margin) || (s < -margin && t < -margin));
}

/// Planes meeting at less than this angle fix no point of the great circle
/// ⊥ one of them: their intersection is all noise (the paper's t1).
constexpr double kMinPlaneAngleDeg = 1.0;
/// A segment consistent with more than this interval of a great circle
/// (degrees, full width) carries no information about where on it a
/// vanishing point lies.
constexpr double kMaxIntervalDeg = 20.0;

/// The votes of the segments of `pool` on the great circle ⊥ `axis` (erratum
/// 6): segment i (all but `skip`, and those `excluded` marks when it is not
/// null) puts a vanishing point at d = N(axis × n_i), consistent within an
/// arc of half-width t σ / |axis × n_i| (|z| ≤ t), σ² the variance of r_i at
/// d, plus that of segment `skip` when the axis is its normal (skip ≥ 0).
/// Calls vote(d, half_width) for each segment whose plane meets the axis'
/// at more than asin(min_sin), whose segments (i and skip) admit d, and whose
/// arc is at most max_half wide each side.
template <typename S, class Vote>
void circle_votes(const std::vector<Observation<S>>& pool, const Vector3<S>& axis, int skip,
                  const std::vector<char>* excluded, const NoiseModel<S>& model, S min_sin, S max_half, Vote&& vote) {
  const S t = std::sqrt(model.threshold2);
  for (std::size_t i = 0; i < pool.size(); ++i) {
    if (int(i) == skip || (excluded && (*excluded)[i])) continue;
    const Vector3<S> c = axis.cross(pool[i].n);
    const S sin_angle = c.norm();
    if (!(sin_angle > min_sin)) continue;
    const Vector3<S> d = c / sin_angle;
    if (!admissible(pool[i], d) || (skip >= 0 && !admissible(pool[std::size_t(skip)], d))) continue;
    S r, var;
    model.residual(pool[i], d, r, var);
    if (skip >= 0) {
      S r_axis, var_axis;
      model.residual(pool[std::size_t(skip)], d, r_axis, var_axis);
      var += var_axis;
    }
    const S half = t * std::sqrt(var) / sin_angle;
    if (half > max_half) continue;  // too vague to vote
    vote(d, half);
  }
}

/// a += j jᵀ / var: the information that one residual of variance var with
/// the Jacobian j adds (for j = n, the normal of a segment, about the
/// direction d of r = n·d). Each symmetric pair is computed once.
/// Entry (R, C) and on, column by column through the lower triangle, unrolled
/// at compile time (GCC at -O2 kept the loops: a sixth of a grouping
/// estimate's instructions).
template <int R, int C, typename S, int N>
EIGEN_STRONG_INLINE void add_information_from(Eigen::Matrix<S, N, N>& a, const Eigen::Matrix<S, N, 1>& j, S var) {
  if constexpr (C < N) {
    if constexpr (R < N) {
      const S v = j(R) * j(C) / var;
      a(R, C) += v;
      if constexpr (R != C) a(C, R) += v;
      add_information_from<R + 1, C>(a, j, var);
    } else {
      add_information_from<C + 1, C + 1>(a, j, var);
    }
  }
}

template <typename S, int N>
EIGEN_STRONG_INLINE void add_information(Eigen::Matrix<S, N, N>& a, const Eigen::Matrix<S, N, 1>& j, S var) {
  add_information_from<0, 0>(a, j, var);
}

/// The vanishing direction of a group of segments alone (erratum 8): the
/// unit p minimising Σ w_i (n_i·p)², i.e. the eigenvector of the smallest
/// eigenvalue of its information Σ w_i n_i n_iᵀ, signed like `like`.
template <typename S = double>
Vector3<S> group_vanishing_direction(const Matrix3<S>& information, const NonDeduced<Vector3<S>>& like) {
  Eigen::SelfAdjointEigenSolver<Matrix3<S>> eig;
  eig.computeDirect(information);
  const Vector3<S> v = eig.eigenvectors().col(0);
  return v.dot(like) < 0 ? Vector3<S>(-v) : v;
}

/// The `count` longest observations, longest first (stable for equal lengths).
template <typename S = double>
std::vector<Observation<S>> longest(const std::vector<Observation<S>>& obs, int count) {
  std::vector<std::size_t> order(obs.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return obs[a].length > obs[b].length; });
  const std::size_t kept = std::min<std::size_t>(order.size(), std::size_t(std::max(1, count)));
  std::vector<Observation<S>> out;
  out.reserve(kept);
  for (std::size_t v = 0; v < kept; ++v) out.push_back(obs[order[v]]);
  return out;
}

}  // namespace detail
}  // namespace legoland
}  // namespace rotkit
