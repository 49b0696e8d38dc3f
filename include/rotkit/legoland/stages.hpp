#pragma once
// rotkit::legoland::stages — the steps inside the two estimators, for tests,
// benchmarks and users who study or replace one step. The estimators
// (grouping.hpp, sphere_clustering.hpp) are these steps in order:
//
//   observations  segments → interpretation-plane normals and end rays (eq. 20)
//   hypotheses    grouping (4.2) or the accumulator on the 3-sphere (4.3):
//                 draw_segment_surface, vote_and_find_peaks
//   refine        the joint robust refinement of a frame (noise model:
//                 NoiseModel; evidence: evidence_cost)
//   estimate_from the estimate of a refined frame: labels, covariance,
//                 vanishing points, central Voronoi cell
//   chance        the false-alarm control (direction_likelihood_ratio)
//
// This is the internal API, kept small and documented; everything in
// `detail` may change without notice, these names change only with a note.

#include <string>
#include <vector>

#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/evidence.hpp"
#include "rotkit/legoland/false_alarms.hpp"
#include "rotkit/legoland/finish.hpp"
#include "rotkit/legoland/noise_model.hpp"
#include "rotkit/legoland/refinement.hpp"
#include "rotkit/legoland/sphere_clustering.hpp"

namespace rotkit {
namespace legoland {
namespace stages {

/// One usable segment: its interpretation-plane normal n and the rays a, b
/// of its end points (noise_model.hpp).
using Observation = detail::Observation;
/// The a-priori noise model of a segment's normal (noise_model.hpp).
using NoiseModel = detail::NoiseModel;
/// A refined frame: rotation, labels, cost, covariance (refinement.hpp).
using Refined = detail::Refined;

/// The observations of the segments at least min_length px long, in input
/// order (each keeps its segment's index). Throws invalid_input for a bad
/// interior orientation or non-finite segments.
inline std::vector<Observation> observations(const std::vector<Segment>& segments, const InteriorOrientation& io,
                                             double min_length = 0) {
  return detail::prepare(segments, io, min_length, "legoland::stages::observations");
}

/// The frame refined from r0: classification and Gauss–Newton under the
/// orthogonality constraint, alternated (refinement.hpp).
inline Refined refine(const std::vector<Observation>& obs, const Eigen::Matrix3d& r0, const NoiseModel& model,
                      const RefinementOptions& options) {
  return detail::refine(obs, r0, model, options);
}

/// The estimate of a refined frame on obs, out of segment_count input
/// segments: labels, covariance, vanishing points, the representative in
/// the central Voronoi cell. Not yet checked against chance.
inline ManhattanEstimate estimate_from(const Refined& refined, const std::vector<Observation>& obs,
                                       std::size_t segment_count, const InteriorOrientation& io) {
  return detail::finish(refined, obs, segment_count, io);
}

/// The evidence cost of frame r (lower is better), with the prior
/// probability `prior` that a segment is structure (evidence.hpp).
inline double evidence_cost(const std::vector<Observation>& obs, const Eigen::Matrix3d& r, const NoiseModel& model,
                            double prior) {
  return detail::evidence_cost(obs, r, model, prior);
}

/// The likelihood ratio of "o points to direction d" against "o is a random
/// segment" (false_alarms.hpp).
inline double direction_likelihood_ratio(const Observation& o, const Eigen::Vector3d& d, const NoiseModel& model) {
  return detail::direction_likelihood_ratio(o, d, model);
}

/// Votes the surface of the rotations that map column k to a direction in
/// the plane of normal n, sampled every `step` radians (sphere_clustering.hpp).
inline void draw_segment_surface(GnomonicAccumulator& acc, const Eigen::Vector3d& n, int k, double step,
                                 bool full_circle) {
  detail::draw_segment_surface(acc, n, k, step, full_circle);
}

/// Votes every voter's three surfaces, smooths, and returns the peaks.
inline std::vector<GnomonicAccumulator::Peak> vote_and_find_peaks(GnomonicAccumulator& acc,
                                                                  const std::vector<Observation>& voters,
                                                                  const SphereOptions& options) {
  return detail::vote_and_find_peaks(acc, voters, options);
}

/// The sign a vanishing point leaves free, fixed: z ≥ 0 (in front of the
/// camera); at z = 0, x > 0, or y > 0 when x = 0 too (camera.hpp).
inline Eigen::Vector3d forward(const Eigen::Vector3d& d) { return detail::forward(d); }

}  // namespace stages
}  // namespace legoland
}  // namespace rotkit
