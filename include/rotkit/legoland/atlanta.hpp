#pragma once
// rotkit::legoland — the Atlanta world (Schindler & Dellaert 2004): one
// vertical and any number of horizontal directions, not necessarily
// orthogonal to each other — the street of several buildings at angles.
//
// It grows from a Manhattan estimate: the frame's column closest to the
// image's vertical is the vertical, its two others are horizontal and
// orthogonal to each other (one building), and every other direction the
// estimate found beyond the frame (other_directions.hpp: each beat chance
// on its own) that is horizontal is added with an angle φ_j of its own
// about the vertical. The frame and the angles are then fitted to the free
// vanishing directions of all groups, each with its covariance
// (detail/frame_fit.hpp's fit_frame, c held), and a direction that is not
// horizontal within its covariance (a roof, a ramp) is rejected by a χ²
// test. The vertical, and so the horizon, is then fixed by every
// horizontal direction, not by one building alone.
//
// The model the evidence prefers: atlanta when at least one horizontal
// direction outside the frame survives both tests, else manhattan, whose
// estimate is then the Manhattan one unchanged.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "rotkit/groups.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/legoland/estimator.hpp"
#include "rotkit/legoland/horizon.hpp"
#include "rotkit/legoland/detail/frame_fit.hpp"
#include "rotkit/legoland/detail/noise_model.hpp"

namespace rotkit {
namespace legoland {

/// Which scene model an estimate is.
enum class Model { manhattan, atlanta };

inline const char* to_string(Model m) { return m == Model::atlanta ? "atlanta" : "manhattan"; }

/// One direction of an Atlanta estimate.
template <typename S = double>
struct BasicSceneDirection {
  Vector3<S> direction = Vector3<S>::Zero();        ///< unit, camera frame
  Vector3<S> vanishing_point = Vector3<S>::Zero();  ///< K d, homogeneous with w ≥ 0 (w = 0: at infinity)
  int support = 0;                                  ///< its segments
  S log10_nfa = std::numeric_limits<S>::quiet_NaN();  ///< its evidence against random directions
};
using SceneDirection = BasicSceneDirection<double>;

/// An Atlanta-world estimate.
template <typename S = double>
struct BasicAtlantaEstimate {
  Status status = Status::too_few_segments;
  std::string message;
  Model model = Model::manhattan;
  BasicSceneDirection<S> vertical;
  /// The horizontal directions, best supported first: the frame's two and
  /// those beyond it.
  std::vector<BasicSceneDirection<S>> horizontal;
  /// The frame of the vertical and the best-supported horizontal direction
  /// (the third column their cross product), reduced to the central cell of
  /// the octahedral group as a ManhattanEstimate's rotation.
  Rotation<S> rotation;
  /// Covariance of the rotation's left error (camera frame); NaN without an estimate.
  Matrix3<S> covariance = Matrix3<S>::Constant(std::numeric_limits<S>::quiet_NaN());
  BasicHorizon<S> horizon;
  /// Per input segment: 0 background, 1 the vertical, 2 + j horizontal[j].
  std::vector<int> labels;

  bool ok() const { return status == Status::ok; }
  /// ok, or grown from an ambiguous Manhattan estimate's best frame.
  bool has_rotation() const { return status == Status::ok || status == Status::ambiguous; }
};
using AtlantaEstimate = BasicAtlantaEstimate<double>;

/// Options of estimate_atlanta.
struct AtlantaOptions {
  /// The Manhattan estimator the Atlanta estimate grows from; its
  /// refinement() is the noise model of the free directions too.
  ManhattanEstimator estimator{};
  /// The image's width for the horizon's band (pixels); 0: 2 x0 + 1, an
  /// image centred on the principal point.
  double image_width = 0;

  void validate(const char* where) const {
    estimator.validate(where);
    rotkit::detail::require_option(image_width >= 0 && std::isfinite(image_width), where,
                                   "AtlantaOptions::image_width", image_width, "finite and ≥ 0");
  }
};

namespace detail {

template <typename S>
BasicSceneDirection<S> scene_direction(const Vector3<S>& d, int support, S log10_nfa,
                                       const BasicInteriorOrientation<S>& io) {
  BasicSceneDirection<S> out;
  out.direction = d.normalized();
  out.vanishing_point = vanishing_point_from_direction(out.direction, io);
  out.support = support;
  out.log10_nfa = log10_nfa;
  return out;
}

/// The fit of the frame and the offered directions at e's c: the frame, the
/// covariance of its left error (e's when no direction is kept), the kept
/// directions (indices into e.other_directions, their free points, their
/// angles about the vertical), whether the frame's horizontals stayed
/// orthogonal, and the covariance at a fixed c (NaN when not fitted).
template <typename S>
struct AtlantaFrameFit {
  Matrix3<S> frame;
  Matrix3<S> covariance;
  std::vector<std::size_t> kept;
  std::vector<FreePoint<S>> kept_points;
  std::vector<S> angles;
  bool orthogonal = true;
  Matrix3<S> fixed_c_covariance = Matrix3<S>::Constant(std::numeric_limits<S>::quiet_NaN());
};

template <typename S>
AtlantaFrameFit<S> fit_atlanta_frame(const BasicManhattanEstimate<S>& e, const std::array<FreePoint<S>, 3>& points,
                                     const std::array<bool, 3>& have, const OfferedDirections<S>& offered, int up,
                                     S sd) {
  const Matrix3<S> r = e.rotation.as_matrix();
  AtlantaFrameFit<S> out{r, e.covariance, {}, {}, {}};
  // the model needs its vertical observed: the horizontals alone would tilt it freely
  if (!have[std::size_t(up)]) return out;
  TestedFrameFit<S> tested;
  if (offered.points.empty()) {
    tested.rigid = fit_frame(points, have, offered.points, r, up, sd, false);
  } else {
    tested = fit_frame_tested(points, have, offered.points, r, up, sd, false);
  }
  out.orthogonal = tested.orthogonal;
  const FrameFit<S>& fit = tested.fit();
  Vector3<S> column;
  Matrix3<S> inverse;
  bool invertible = fit.ok;
  for (int k = 0; invertible && k < 3; ++k) {
    invertible = rotkit::detail::cholesky_solve<S, 3>(fit.normal.template topLeftCorner<3, 3>(),
                                                      Vector3<S>(Vector3<S>::Unit(k)), column);
    inverse.col(k) = column;
  }
  if (invertible) {
    out.fixed_c_covariance = variance_factor(fit) * inverse;
    for (std::size_t j = 0; j < offered.points.size(); ++j) {
      if (!fit.kept[j]) continue;
      out.kept.push_back(offered.source[j]);
      out.kept_points.push_back(offered.points[j]);
      out.angles.push_back(fit.angles[j]);
    }
  }
  if (!out.kept.empty()) {
    out.frame = fit.r;
    out.covariance = out.fixed_c_covariance;
  }
  return out;
}

/// c's effect, for a c known to σ_c: the fit repeated at c ± h. The horizon
/// passes through the horizontal vanishing points whatever c is, so the
/// vertical's turn with c and K's change largely cancel in it: its band
/// takes the total derivative (`rate`, pixels per pixel of c at the image's
/// first and last column), not the two apart. When directions were kept,
/// the rotation's own response to c is added to fit.covariance.
template <typename S>
struct HorizonRate {
  bool ok = false;
  std::array<S, 2> rate{};
};

template <typename S>
HorizonRate<S> horizon_rate_in_c(AtlantaFrameFit<S>& fit, const std::array<FreePoint<S>, 3>& points,
                                 const std::array<bool, 3>& have, const Matrix3<S>& r, int up, S sd,
                                 const BasicInteriorOrientation<S>& io, S width, S principal_distance_sigma) {
  HorizonRate<S> out;
  if (!(principal_distance_sigma > 0) || !fit.fixed_c_covariance.allFinite()) return out;
  const S c = io.principal_distance, h = principal_distance_step(c, principal_distance_sigma);
  auto refit = [&](S shifted) {
    const S t0 = std::log(shifted / c);
    return fit.orthogonal ? fit_frame(points, have, fit.kept_points, r, up, sd, false, t0)
                          : fit_frame_unorthogonal(points, have, fit.kept_points, r, up, sd, false, t0);
  };
  const FrameFit<S> plus = refit(c + h), minus = refit(c - h);
  if (!plus.ok || !minus.ok) return out;
  BasicInteriorOrientation<S> io_plus = io, io_minus = io;
  io_plus.principal_distance = c + h;
  io_minus.principal_distance = c - h;
  const Vector3<S> l_plus = vanishing_line(Vector3<S>(plus.r.col(up)), io_plus),
                   l_minus = vanishing_line(Vector3<S>(minus.r.col(up)), io_minus);
  const std::array<S, 2> xs{{S(0), width - 1}};
  for (std::size_t i = 0; i < 2; ++i) {
    out.rate[i] = (line_height(l_plus, xs[i]) - line_height(l_minus, xs[i])) / (2 * h);
  }
  out.ok = std::isfinite(out.rate[0]) && std::isfinite(out.rate[1]);
  if (!fit.kept.empty()) {
    // the rotation's own response to c (left error), as for a Manhattan estimate
    fit.covariance += parameter_covariance(Rotation<S>::from_matrix(plus.r), Rotation<S>::from_matrix(minus.r),
                                                    h, principal_distance_sigma);
  }
  return out;
}

/// The directions of the estimate and their segments (vertical 1,
/// horizontal 2 + j, best supported first), its model and its rotation: the
/// frame turned about the vertical onto the best-supported horizontal
/// direction, then reduced (a Manhattan scene: e's own).
template <typename S>
void describe_directions(BasicAtlantaEstimate<S>& out, const BasicManhattanEstimate<S>& e,
                         const AtlantaFrameFit<S>& fit, int up, const BasicInteriorOrientation<S>& io) {
  const Matrix3<S>& frame = fit.frame;
  const int a = (up + 1) % 3, b = (up + 2) % 3;
  out.vertical = scene_direction<S>(frame.col(up), e.support[std::size_t(up)], e.direction_log10_nfa[std::size_t(up)], io);
  struct Candidate {
    BasicSceneDirection<S> direction;
    int frame_label;                  ///< 1–3 for a frame column, else 0
    const std::vector<int>* segments;  ///< of an other direction
  };
  std::vector<Candidate> candidates;
  for (const int k : {a, b}) {
    // a frame direction is the Manhattan estimate's (two segments determine
    // it, and its segments keep their direction); kMinGroupSupport is the
    // rule for directions beyond the frame, which the estimate did not test
    if (e.support[std::size_t(k)] < 2) continue;
    candidates.push_back(
        {scene_direction<S>(frame.col(k), e.support[std::size_t(k)], e.direction_log10_nfa[std::size_t(k)], io), k + 1,
         nullptr});
  }
  for (std::size_t j = 0; j < fit.kept.size(); ++j) {
    const BasicOtherDirection<S>& other = e.other_directions[fit.kept[j]];
    const Vector3<S> d = std::cos(fit.angles[j]) * frame.col(a) + std::sin(fit.angles[j]) * frame.col(b);
    candidates.push_back({scene_direction<S>(d, int(other.segments.size()), other.log10_nfa, io), 0, &other.segments});
  }
  std::stable_sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) {
    return x.direction.support > y.direction.support;
  });
  for (std::size_t i = 0; i < out.labels.size(); ++i) {
    if (e.labels[i] == up + 1) out.labels[i] = 1;
  }
  for (std::size_t h = 0; h < candidates.size(); ++h) {
    out.horizontal.push_back(candidates[h].direction);
    const int label = 2 + int(h);
    if (candidates[h].segments) {
      for (const int i : *candidates[h].segments) out.labels[std::size_t(i)] = label;
    } else {
      for (std::size_t i = 0; i < out.labels.size(); ++i) {
        if (e.labels[i] == candidates[h].frame_label) out.labels[i] = label;
      }
    }
  }
  out.model = fit.kept.empty() ? Model::manhattan : Model::atlanta;
  if (out.model == Model::manhattan || candidates.empty() || candidates.front().frame_label != 0) {
    out.rotation = out.model == Model::manhattan ? e.rotation : Rotation<S>::from_matrix(frame);
  } else {
    const Vector3<S> h = candidates.front().direction.direction;
    Matrix3<S> turned;
    turned.col(up) = frame.col(up);
    turned.col(a) = h;
    turned.col(b) = frame.col(up).cross(h).normalized();
    if (turned.determinant() < 0) turned.col(b) = -turned.col(b);
    out.rotation = Rotation<S>::from_matrix(turned);
  }
  if (out.model == Model::atlanta) {
    out.rotation = FiniteGroup<S>::octahedral().reduce(out.rotation).rotation;
    out.message += "; Atlanta world: " + std::to_string(out.horizontal.size()) + " horizontal directions";
  }
}

/// An ambiguous Manhattan estimate whose competing frames all share its
/// vertical (column `up`, within kDistinctFrameDeg) differs only in the
/// horizontal pair: buildings at angles along one street. When the Atlanta
/// model holds (a horizontal direction beyond the frame survived its
/// tests), it needs no choice among them, and the Atlanta estimate is ok.
template <typename S>
void resolve_ambiguity(BasicAtlantaEstimate<S>& out, const BasicManhattanEstimate<S>& e, int up) {
  if (e.status != Status::ambiguous || out.model != Model::atlanta) return;
  const Vector3<S> vertical = e.rotation.as_matrix().col(up);
  const S cos_max = S(std::cos(kDistinctFrameDeg * kDegree));
  for (const BasicAlternative<S>& a : e.alternatives) {
    if (!((a.rotation.as_matrix().transpose() * vertical).cwiseAbs().maxCoeff() >= cos_max)) return;
  }
  out.status = Status::ok;
  out.message = e.message + "; the frames share the vertical: the Atlanta estimate holds their horizontal directions";
}

}  // namespace detail

/// The Atlanta estimate grown from the Manhattan estimate `e` of `segments`
/// at `io` (see the header comment). `refinement` is the noise model e was
/// computed with; `principal_distance_sigma` is the σ of a c known only to
/// it (e's covariance then includes c's effect, as estimate_camera's does):
/// it widens the rotation's covariance and the horizon's band, the band by
/// the horizon's total derivative in c (the fit repeated at c ± σ_c);
/// `width` is the image's (the band's columns); segments shorter than
/// `min_length` (the estimator's) take no part, as in e. An estimate that is
/// not ok stays so. Throws invalid_input for bad options, interior
/// orientation, or labels that are not e's of these segments.
template <typename S = double>
BasicAtlantaEstimate<S> atlanta_from(const BasicManhattanEstimate<S>& e, const std::vector<BasicSegment<S>>& segments,
                                     const BasicInteriorOrientation<S>& io, const RefinementOptions& refinement,
                                     detail::NonDeduced<S> width, detail::NonDeduced<S> principal_distance_sigma = 0,
                                     detail::NonDeduced<S> min_length = 0) {
  const char* where = "legoland::atlanta_from";
  refinement.validate(where);
  detail::check_interior_orientation(io, where);
  using rotkit::detail::require_option;
  require_option(width >= 0 && std::isfinite(double(width)), where, "width", double(width), "finite and ≥ 0");
  require_option(principal_distance_sigma >= 0 && std::isfinite(double(principal_distance_sigma)), where,
                 "principal_distance_sigma", double(principal_distance_sigma), "finite and ≥ 0");
  require_option(min_length >= 0 && std::isfinite(double(min_length)), where, "min_length", double(min_length),
                 "finite and ≥ 0");
  if (e.has_rotation() && e.labels.size() != segments.size()) {
    throw invalid_input(std::string(where) + ": the estimate has " + std::to_string(e.labels.size()) +
                        " labels for " + std::to_string(segments.size()) + " segments (not its segments)");
  }
  BasicAtlantaEstimate<S> out;
  out.status = e.status;
  out.message = e.message;
  out.labels.assign(segments.size(), 0);
  if (!e.has_rotation()) return out;
  const detail::NoiseModel<S> model(refinement);
  const std::vector<detail::Observation<S>> obs = detail::prepare(segments, io, S(min_length), where);
  std::vector<int> labels(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) labels[i] = e.labels[std::size_t(obs[i].index)];
  const Matrix3<S> r = e.rotation.as_matrix();
  const int up = vertical_column(r);
  std::array<detail::FreePoint<S>, 3> points;
  const std::array<bool, 3> have = detail::frame_free_points(obs, labels, e, model, false, refinement.max_log10_nfa, points);
  const detail::OfferedDirections<S> offered =
      detail::horizontal_free_points(obs, labels, e, Vector3<S>(r.col(up)), model, detail::kMinGroupSupport);
  const S sd = S(std::sin(refinement.direction_sigma_deg * kDegree));
  detail::AtlantaFrameFit<S> fit = detail::fit_atlanta_frame(e, points, have, offered, up, sd);
  const detail::HorizonRate<S> rate =
      detail::horizon_rate_in_c(fit, points, have, r, up, sd, io, S(width), S(principal_distance_sigma));
  detail::describe_directions(out, e, fit, up, io);
  detail::resolve_ambiguity(out, e, up);
  out.covariance = fit.covariance;
  if (rate.ok) {
    out.horizon = horizon(out.rotation, fit.fixed_c_covariance, io, width);
    for (std::size_t i = 0; i < 2; ++i) {
      out.horizon.sigma[i] = std::hypot(out.horizon.sigma[i], rate.rate[i] * principal_distance_sigma);
    }
  } else {
    out.horizon = horizon(out.rotation, out.covariance, io, width, principal_distance_sigma);
  }
  return out;
}

/// The Atlanta estimate of `segments` at `io`: options.estimator's Manhattan
/// estimate grown by atlanta_from. Throws invalid_input for bad options,
/// interior orientation or segments.
template <typename S = double>
BasicAtlantaEstimate<S> estimate_atlanta(const std::vector<BasicSegment<S>>& segments,
                                         const BasicInteriorOrientation<S>& io,
                                         const AtlantaOptions& options = AtlantaOptions()) {
  const char* where = "legoland::estimate_atlanta";
  options.validate(where);
  detail::check_interior_orientation(io, where);
  const BasicManhattanEstimate<S> e = options.estimator(segments, io);
  const S width = options.image_width > 0 ? S(options.image_width) : 2 * io.principal_point.x() + 1;
  return atlanta_from(e, segments, io, options.estimator.refinement(), width, S(0), S(options.estimator.min_length()));
}

}  // namespace legoland
}  // namespace rotkit

// The double versions: with ROTKIT_LEGOLAND_PRECOMPILED declared extern here
// and compiled once in rotkit::legoland_precompiled.
#define ROTKIT_LEGOLAND_ATLANTA_INSTANTIATIONS(EXTERN) \
  namespace rotkit { \
  namespace legoland { \
  EXTERN template AtlantaEstimate estimate_atlanta<double>(const std::vector<Segment>&, const InteriorOrientation&, const AtlantaOptions&); \
  EXTERN template AtlantaEstimate atlanta_from<double>(const ManhattanEstimate&, const std::vector<Segment>&, const InteriorOrientation&, const RefinementOptions&, double, double, double); \
  } \
  }
#ifdef ROTKIT_LEGOLAND_PRECOMPILED
ROTKIT_LEGOLAND_ATLANTA_INSTANTIATIONS(extern)
#endif
