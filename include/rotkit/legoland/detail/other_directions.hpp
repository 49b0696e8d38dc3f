#pragma once
// rotkit::legoland — vanishing directions outside the Manhattan frame
// (Atlanta world: a second building turned about the vertical, a fence, a
// path), found among the segments that the frame leaves to the background,
// and reported only when they beat chance (false_alarms.hpp).
//
// For a try segment j, every other background segment i puts a vanishing
// direction of the two at N(n_j × n_i), on the great circle ⊥ n_j (docs/paper.md,
// erratum 6), consistent within an arc of half-width t σ / |n_j × n_i|; the
// point of the circle covered by most arcs is the try's candidate. It is
// refined as a group's vanishing point (the smallest eigenvector of
// Σ n_i n_iᵀ / var r_i over its consistent segments). The candidate of all
// tries with the most consistent segments, not a direction already known,
// is kept when its NFA among the background segments is small enough; its
// segments leave the background, and the search repeats.

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <utility>
#include <vector>

#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/legoland/detail/false_alarms.hpp"
#include "rotkit/legoland/detail/noise_model.hpp"
#include "rotkit/legoland/vanishing_points.hpp"

namespace rotkit {
namespace legoland {
namespace detail {

/// The segments of `pool` consistent with direction d (|z| ≤ t, admissible).
template <typename S = double>
std::vector<std::size_t> consistent_with(const std::vector<Observation<S>>& pool, const detail::NonDeduced<Vector3<S>>& d,
                                                const NoiseModel<S>& model) {
  std::vector<std::size_t> members;
  for (std::size_t i = 0; i < pool.size(); ++i) {
    if (model.z2(pool[i], d) <= model.threshold2 && admissible(pool[i], d)) members.push_back(i);
  }
  return members;
}

/// The vanishing direction of a group alone: the smallest eigenvector of
/// Σ n_i n_iᵀ / var r_i (variances at d), signed like d; d itself for fewer
/// than two members.
template <typename S = double>
Vector3<S> group_direction(const std::vector<Observation<S>>& pool, const std::vector<std::size_t>& members,
                                       const detail::NonDeduced<Vector3<S>>& d, const NoiseModel<S>& model) {
  if (members.size() < 2) return d;
  Matrix3<S> information = Matrix3<S>::Zero();
  for (std::size_t i : members) {
    S r, var;
    model.residual(pool[i], d, r, var);
    add_information(information, pool[i].n, var);
  }
  return group_vanishing_direction(information, d);
}

/// The candidate of try segment j: the most covered point of the circle
/// ⊥ n_j by the arcs of the other segments of the pool (mod π), by a sweep
/// over the sorted arc ends. Returns false when no two arcs overlap.
template <typename S = double>
bool densest_on_circle(const std::vector<Observation<S>>& pool, std::size_t j, const NoiseModel<S>& model,
                              Vector3<S>& candidate) {
  const Vector3<S>& axis = pool[j].n;
  const Eigen::Matrix<S, 3, 2> plane = tangent_basis(axis);
  const Vector3<S> e1 = plane.col(0), e2 = plane.col(1);
  const S min_sin = S(std::sin(kMinPlaneAngleDeg * kDegree));
  const S max_half = S(0.5 * kMaxIntervalDeg * kDegree);
  std::vector<std::pair<S, int>> ends;  // (angle, +1 opens / −1 closes)
  circle_votes(pool, axis, int(j), nullptr, model, min_sin, max_half, [&](const Vector3<S>& d, S half) {
    S angle = std::atan2(d.dot(e2), d.dot(e1));
    angle -= pi<S>() * std::floor(angle / pi<S>());  // mod π: d and −d are one direction
    // an arc that crosses 0 is split in two
    const S lo = angle - half, hi = angle + half;
    if (lo < 0) {
      ends.emplace_back(lo + pi<S>(), +1);
      ends.emplace_back(pi<S>(), -1);
      ends.emplace_back(S(0), +1);
      ends.emplace_back(hi, -1);
    } else if (hi > pi<S>()) {
      ends.emplace_back(lo, +1);
      ends.emplace_back(pi<S>(), -1);
      ends.emplace_back(S(0), +1);
      ends.emplace_back(hi - pi<S>(), -1);
    } else {
      ends.emplace_back(lo, +1);
      ends.emplace_back(hi, -1);
    }
  });
  // closes sort before opens at the same angle: touching arcs do not overlap
  std::sort(ends.begin(), ends.end());
  int depth = 0, best = 0;
  S at = 0;
  for (std::size_t k = 0; k < ends.size(); ++k) {
    depth += ends[k].second;
    if (depth > best && k + 1 < ends.size()) {
      best = depth;
      at = S(0.5) * (ends[k].first + ends[k + 1].first);
    }
  }
  if (best < 2) return false;
  candidate = std::cos(at) * e1 + std::sin(at) * e2;
  return true;
}

/// Whether the segments fix a vanishing direction: pieces of one image line
/// (LSD breaks long lines) share its interpretation plane and are consistent
/// with every direction in it, so at least two of the planes must differ
/// beyond their precision, |n_i × n_j| > t √(var r_i + var r_j).
template <typename S = double>
bool determined(const std::vector<Observation<S>>& pool, const std::vector<std::size_t>& members,
                       const detail::NonDeduced<Vector3<S>>& d, const NoiseModel<S>& model) {
  if (members.size() < 2) return false;
  const Observation<S>& first = pool[members.front()];
  S r, var_first;
  model.residual(first, d, r, var_first);
  // the member whose plane is farthest from the first one's
  S widest = 0, var_widest = 0;
  for (std::size_t i : members) {
    const S sine = first.n.cross(pool[i].n).norm();
    if (sine > widest) {
      widest = sine;
      model.residual(pool[i], d, r, var_widest);
    }
  }
  return widest * widest > model.threshold2 * (var_first + var_widest);
}

/// The best-supported direction the longest `tries` segments of
/// `background` lead to (each the densest on its circle, regrouped twice),
/// ranked by their consistent segments, away from the directions `is_known`
/// and determined by its members; no members when none is.
template <typename S, class Known>
std::vector<std::size_t> best_candidate_direction(const std::vector<Observation<S>>& background, int tries,
                                                  const NoiseModel<S>& model, const Known& is_known,
                                                  Vector3<S>& best_direction) {
  std::vector<std::size_t> order(background.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return background[a].length > background[b].length; });
  std::vector<std::size_t> members;
  best_direction = Vector3<S>::Zero();
  const std::size_t count = std::min<std::size_t>(order.size(), std::size_t(std::max(1, tries)));
  for (std::size_t t = 0; t < count; ++t) {
    Vector3<S> d;
    if (!densest_on_circle(background, order[t], model, d)) continue;
    std::vector<std::size_t> consistent = consistent_with(background, d, model);
    for (int round = 0; round < 2; ++round) {
      d = group_direction(background, consistent, d, model);
      consistent = consistent_with(background, d, model);
    }
    if (consistent.size() <= members.size() || is_known(d) || !determined(background, consistent, d, model)) continue;
    members = std::move(consistent);
    best_direction = d;
  }
  return members;
}

/// `observations` without the (sorted) positions `members`.
template <typename S>
std::vector<Observation<S>> without(const std::vector<Observation<S>>& observations,
                                    const std::vector<std::size_t>& members) {
  std::vector<Observation<S>> rest;
  std::size_t next = 0;
  for (std::size_t i = 0; i < observations.size(); ++i) {
    if (next < members.size() && members[next] == i) {
      ++next;
      continue;
    }
    rest.push_back(observations[i]);
  }
  return rest;
}

/// Up to `max_count` directions among `background` (the observations the
/// frame left unlabelled), each with log10 NFA ≤ max_log10_nfa among the
/// background at the time it is found and more than `separation` from the
/// directions in `known` and from each other. `tries`: the longest segments
/// tried as the first of a pair (only the best determined candidate is
/// scored against chance).
template <typename S = double>
std::vector<BasicOtherDirection<S>> find_other_directions(std::vector<Observation<S>> background,
                                                         const detail::NonDeduced<Matrix3<S>>& frame, const NoiseModel<S>& model,
                                                         const BasicInteriorOrientation<S>& io, int max_count,
                                                         detail::NonDeduced<S> max_log10_nfa, int tries = 16,
                                                         detail::NonDeduced<S> separation = 2 * degree<S>()) {
  std::vector<BasicOtherDirection<S>> found;
  std::vector<Vector3<S>> known = {frame.col(0), frame.col(1), frame.col(2)};
  auto is_known = [&](const Vector3<S>& d) {
    for (const Vector3<S>& k : known) {
      if (std::abs(k.dot(d)) > std::cos(separation)) return true;
    }
    return false;
  };
  while (int(found.size()) < max_count && background.size() >= 3) {
    Vector3<S> best_direction;
    const std::vector<std::size_t> members = best_candidate_direction(background, tries, model, is_known, best_direction);
    if (members.size() < 3) break;
    const S best_nfa = direction_log10_nfa(background, best_direction, model);
    if (!(best_nfa <= max_log10_nfa)) break;
    BasicOtherDirection<S> other;
    other.direction = best_direction;
    other.vanishing_point = vanishing_point_from_direction(best_direction, io);
    other.log10_nfa = best_nfa;
    for (std::size_t i : members) other.segments.push_back(background[i].index);
    std::sort(other.segments.begin(), other.segments.end());
    for (int k = 0; k < 3; ++k) {
      other.angle_to_frame_deg[std::size_t(k)] =
          std::acos(std::min(S(1), std::abs(frame.col(k).dot(best_direction)))) / degree<S>();
    }
    found.push_back(other);
    known.push_back(best_direction);
    background = without(background, members);
  }
  return found;
}

}  // namespace detail
}  // namespace legoland
}  // namespace rotkit
