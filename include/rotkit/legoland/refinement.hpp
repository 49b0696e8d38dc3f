#pragma once
// rotkit::legoland — what both Manhattan estimators share (Förstner 1999,
// sec. 4.2.2 steps 3–4, PAPER.md erratum 8): the result type, the noise model
// of a segment, the classification of segments into C0…C3, the weighted
// vanishing point of a group, the joint estimate of the rotation under the
// orthogonality constraint with its covariance, and the reduction of the
// result to the central Voronoi cell of the octahedral group.
//
// Noise model. A segment's interpretation plane has the normal
// n = N(a × b), a and b the endpoint rays (x − x0, y − y0, c). For a scene
// direction d the residual is r = n·d (the sine of the angle between d and
// the plane). With isotropic endpoint noise σ (pixels), first-order
// propagation through m = a × b gives
//   var r = σ² (|(b × d)_xy|² + |(d × a)_xy|²) / |m|²  +  σ_model²,
// which grows for short segments and for segments far from d's vanishing
// point; σ_model is a floor for what the pinhole-and-Manhattan model misses
// (lens distortion, not quite orthogonal buildings). z = r / √(var r).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "rotkit/detail/checks.hpp"
#include "rotkit/estimators.hpp"
#include "rotkit/groups.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/vanishing_points.hpp"
#include "rotkit/rotation.hpp"

namespace rotkit {
namespace legoland {

/// Why an estimate exists or not.
enum class Status {
  ok,                  ///< an estimate with at least two supported directions
  too_few_segments,    ///< fewer usable segments than two per direction
  no_pronounced_peak,  ///< no histogram or accumulator peak stood out
  one_direction_only,  ///< only one direction found: the rotation about it is free
};

inline const char* to_string(Status s) {
  switch (s) {
    case Status::ok:
      return "ok";
    case Status::too_few_segments:
      return "too_few_segments";
    case Status::no_pronounced_peak:
      return "no_pronounced_peak";
    case Status::one_direction_only:
      return "one_direction_only";
  }
  return "unknown";
}

/// A Manhattan estimate (DESIGN.md): the rotation whose columns are the three
/// scene directions in the camera frame, reported as the representative of
/// its octahedral class closest to the identity.
struct ManhattanEstimate {
  Status status = Status::too_few_segments;
  std::string message;
  Rotationd rotation;
  /// Covariance of the left error δ (R̂ = exp([δ]×) R, camera frame), scaled
  /// by the estimated variance factor; invariant under the octahedral
  /// ambiguity. NaN when there is no estimate.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
  /// K r_k for the columns r_k, homogeneous with w ≥ 0 (w = 0: at infinity).
  std::array<Eigen::Vector3d, 3> vanishing_points{};
  /// Per input segment: 0 background (or unusable), k = 1..3 column k.
  std::vector<int> labels;
  /// Directions with at least two segments.
  int directions_found = 0;
  /// Diagnostics: segments per direction, and the estimated standard
  /// deviation of unit weight (≈ 1 when the a-priori noise model fits).
  std::array<int, 3> support{{0, 0, 0}};
  double sigma0 = std::numeric_limits<double>::quiet_NaN();

  bool ok() const { return status == Status::ok; }
};

/// Options of the classification and the refinement, shared by both estimators.
struct RefinementOptions {
  /// Endpoint noise σ (pixels, per coordinate) of the noise model above;
  /// 0.5 suits LSD segments of real images (hand-clicked endpoints, ~1).
  double endpoint_sigma = 0.5;
  /// σ_model (degrees): the model-error floor of a residual's deviation
  /// (lens distortion, edges that are not quite straight).
  double model_sigma_deg = 0.2;
  /// σ_direction (degrees): how far each scene direction may deviate from
  /// the orthogonal triple (real buildings are not exactly Manhattan). When
  /// > 0, the rotation is finally fused from the three vanishing directions,
  /// each estimated alone with its covariance plus σ_direction² — so that a
  /// direction with many segments no longer dictates the others through the
  /// orthogonality constraint. 0: the joint estimate only. The defaults of
  /// σ_model and σ_direction were chosen on the training half of the York
  /// Urban Database (a flat optimum: 0.4–1.0° and 0.1–0.3° change the median
  /// error by ≤ 0.05°); synthetic, exactly Manhattan data want both 0.
  double direction_sigma_deg = 0.6;
  /// A segment belongs to direction k when |z_k| ≤ this (and is the
  /// smallest of the three); else it is background (C0).
  double inlier_threshold = 3.0;
  /// γ: the prior probability that a segment lies along one of the three
  /// directions, in the evidence that ranks hypotheses (evidence_cost).
  double inlier_prior = 0.5;
  /// Refinement starts by grouping segments within this angle (degrees) of
  /// the hypothesis' directions: about the precision of a hypothesis.
  double start_tolerance_deg = 1.5;
  /// Gauss–Newton iterations per classification, and reclassifications.
  int max_iterations = 15;
  int max_reclassifications = 10;
};

namespace detail {

constexpr double kDegree = 3.14159265358979323846 / 180;

/// A usable segment, prepared once.
struct Observation {
  Eigen::Vector3d n;  // unit normal of the interpretation plane
  Eigen::Vector3d a;  // ray of the start point (x − x0, y − y0, c)
  Eigen::Vector3d b;  // ray of the end point
  Eigen::Vector3d along_a;  // (n × a)/|a|: d·along_a is the sine from a to d about n
  Eigen::Vector3d along_b;  // (b × n)/|b|: d·along_b is the sine from d to b about n
  double inv_m2;      // 1 / |a × b|²
  double length;      // pixels
  int index;          // position in the input
};

/// The usable segments (finite, at least `min_length` long), in input order.
/// Throws for non-finite coordinates and a bad interior orientation.
inline std::vector<Observation> prepare(const std::vector<Segment>& segments, const InteriorOrientation& io,
                                        double min_length, const char* where) {
  check_interior_orientation(io, where);
  std::vector<Observation> obs;
  obs.reserve(segments.size());
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const Segment& s = segments[i];
    if (!s.start.allFinite() || !s.end.allFinite()) {
      std::ostringstream out;
      out << "segment " << i << " has a non-finite coordinate";
      rotkit::detail::fail(where, out.str());
    }
    const double length = s.length();
    if (!(length >= min_length) || length == 0) continue;
    Observation o;
    o.a = ray(s.start, io);
    o.b = ray(s.end, io);
    const Eigen::Vector3d m = o.a.cross(o.b);
    const double m2 = m.squaredNorm();
    if (!(m2 > 0) || !std::isfinite(m2)) continue;
    o.n = m / std::sqrt(m2);
    o.along_a = o.n.cross(o.a) / o.a.norm();
    o.along_b = o.b.cross(o.n) / o.b.norm();
    o.inv_m2 = 1 / m2;
    o.length = length;
    o.index = int(i);
    obs.push_back(o);
  }
  return obs;
}

/// The noise model in the units of r = n·d.
struct NoiseModel {
  double sigma2;  // endpoint σ² (pixels²)
  double floor2;  // sin²(σ_model)
  double threshold2;
  /// E[z² | |z| ≤ t] for z ~ N(0, 1): the inliers are the residuals within
  /// the threshold t, so Σ z² over them falls short of its untruncated
  /// expectation by this factor, 1 − 2tφ(t)/(2Φ(t) − 1) (0.973 for t = 3).
  /// The variance factor divides by it; without, the covariance was 7 %
  /// optimistic on the synthetic protocol (mean NEES 3.37 for 3.11).
  double truncation;

  explicit NoiseModel(const RefinementOptions& o)
      : sigma2(o.endpoint_sigma * o.endpoint_sigma),
        floor2(std::pow(std::sin(o.model_sigma_deg * kDegree), 2)),
        threshold2(o.inlier_threshold * o.inlier_threshold),
        truncation(truncated_second_moment(o.inlier_threshold)) {}

  static double truncated_second_moment(double t) {
    if (!(t > 0)) return 1;
    const double density = std::exp(-0.5 * t * t) / std::sqrt(2 * 3.14159265358979323846);
    const double mass = std::erf(t / std::sqrt(2.0));
    return mass > 0 ? std::max(1 - 2 * t * density / mass, 1e-3) : 1;
  }

  /// r = n·d and its variance.
  void residual(const Observation& o, const Eigen::Vector3d& d, double& r, double& var) const {
    r = o.n.dot(d);
    const double bx = o.b.y() * d.z() - o.b.z() * d.y(), by = o.b.z() * d.x() - o.b.x() * d.z();
    const double ax = d.y() * o.a.z() - d.z() * o.a.y(), ay = d.z() * o.a.x() - d.x() * o.a.z();
    var = sigma2 * (bx * bx + by * by + ax * ax + ay * ay) * o.inv_m2 + floor2;
  }
  double z2(const Observation& o, const Eigen::Vector3d& d) const {
    double r, var;
    residual(o, d, r, var);
    return r * r / var;
  }
};

/// The evidence against a rotation, to rank hypotheses: −Σ_i max(0, max_k g_ik)
/// with g_ik = 2 log LR_ik, the log-likelihood ratio of "segment i lies along
/// direction k" (prior γ/3, residual r ~ N(0, var r)) against "segment i is
/// background" (prior 1 − γ). A background line's image orientation θ is
/// uniform, so its residual has the density 1/(π |dr/dθ|) near 0, and
///   g = 2 log(K / σ_θ) − z²,  K = γ √(π/2) / (3 (1 − γ)),  σ_θ = √(var r)/|dr/dθ|,
/// σ_θ the segment's angular precision: a long, precise segment agreeing
/// with a direction is strong evidence, a short vague one weak — which the
/// truncated quadratic Σ min(z², t²), giving every inlier the same reward,
/// cannot tell. Ranking by it cut the failures of both estimators on the
/// synthetic protocol by a third.
inline double evidence_cost(const std::vector<Observation>& obs, const Eigen::Matrix3d& r, const NoiseModel& model,
                            double prior) {
  const double k = prior * std::sqrt(3.14159265358979323846 / 2) / (3 * (1 - prior));
  // |dr/dθ| for a rotation of the segment about its midpoint: its endpoints
  // move by ∓(L/2) dθ along the image normal ν, and dr = (dp_s·(b × d)_xy +
  // dp_e·(d × a)_xy) / |m| (the propagation of the noise model).
  double cost = 0;
  for (const Observation& o : obs) {
    // the segment's unit normal in the image, and half its length
    const Eigen::Vector2d t = (o.b - o.a).head<2>().normalized();
    const Eigen::Vector2d nu(-t.y(), t.x());
    const double half = 0.5 * o.length;
    double best = 0;
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d d = r.col(j);
      double res, var;
      model.residual(o, d, res, var);
      const Eigen::Vector2d bd(o.b.y() * d.z() - o.b.z() * d.y(), o.b.z() * d.x() - o.b.x() * d.z());
      const Eigen::Vector2d da(d.y() * o.a.z() - d.z() * o.a.y(), d.z() * o.a.x() - d.x() * o.a.z());
      const double slope = half * std::abs(nu.dot(da) - nu.dot(bd)) * std::sqrt(o.inv_m2);
      if (!(slope > 0)) continue;
      const double sigma_theta = std::sqrt(var) / slope;
      const double gain = 2 * std::log(k / sigma_theta) - res * res / var;
      if (gain > best) best = gain;
    }
    cost -= best;
  }
  return cost;
}

/// Whether the vanishing point of d could belong to the segment: the image of
/// a 3D segment approaches its vanishing point but never contains it, so a
/// segment whose extent covers the point (d or −d strictly between the end
/// rays, beyond a margin of 0.003 in the sines, ~0.2°) is not along d —
/// such a line only passes through the point by chance.
inline bool admissible(const Observation& o, const Eigen::Vector3d& d) {
  // sines of the angles from a to d and from d to b, signed about the normal
  const double s = d.dot(o.along_a), t = d.dot(o.along_b);
  constexpr double margin = 0.003;
  return !((s > margin && t > margin) || (s < -margin && t < -margin));
}

/// Label (1..3, or 0) of each observation for the directions = columns of R
/// (the admissible direction with the smallest |z| ≤ t), and the
/// truncated-quadratic (MSAC) cost Σ min(z², t²) of that labelling.
inline double classify(const std::vector<Observation>& obs, const Eigen::Matrix3d& r, const NoiseModel& model,
                       std::vector<int>& labels) {
  labels.assign(obs.size(), 0);
  double cost = 0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    double best = model.threshold2;
    for (int k = 0; k < 3; ++k) {
      const double z2 = model.z2(obs[i], r.col(k));
      if (z2 <= best && admissible(obs[i], r.col(k))) {
        best = z2;
        labels[i] = k + 1;
      }
    }
    cost += best;
  }
  return cost;
}

/// The truncated-quadratic (MSAC) cost alone, Σ min(z², t²), without labels.
inline double msac_cost(const std::vector<Observation>& obs, const Eigen::Matrix3d& r, const NoiseModel& model) {
  double cost = 0;
  for (const Observation& o : obs) {
    double best = model.threshold2;
    for (int k = 0; k < 3; ++k) {
      const double z2 = model.z2(o, r.col(k));
      if (z2 < best && admissible(o, r.col(k))) best = z2;
    }
    cost += best;
  }
  return cost;
}

/// Each direction's segments on their own: A_k = Σ_{i∈C_k} n_i n_iᵀ / var r_i
/// (variances at d_k = column k of R), the group sizes, and the directions
/// alone, the eigenvectors of the A_k's smallest eigenvalues signed like d_k
/// (d_k itself for a group of fewer than two).
struct DirectionGroups {
  std::array<Eigen::Matrix3d, 3> information;
  std::array<int, 3> count;
  Eigen::Matrix3d directions;
};

inline DirectionGroups directions_alone(const std::vector<Observation>& obs, const std::vector<int>& labels,
                                        const Eigen::Matrix3d& r, const NoiseModel& model) {
  DirectionGroups g{{Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero()}, {{0, 0, 0}}, r};
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const int k = labels[i] - 1;
    if (k < 0) continue;
    double res, var;
    model.residual(obs[i], r.col(k), res, var);
    g.information[std::size_t(k)].noalias() += obs[i].n * obs[i].n.transpose() / var;
    ++g.count[std::size_t(k)];
  }
  for (int k = 0; k < 3; ++k) {
    if (g.count[std::size_t(k)] < 2) continue;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(g.information[std::size_t(k)]);
    const Eigen::Vector3d v = eig.eigenvectors().col(0);
    g.directions.col(k) = v.dot(r.col(k)) < 0 ? Eigen::Vector3d(-v) : v;
  }
  return g;
}

/// Weighted vanishing directions of the groups (erratum 8, 4.2.2 step 3), in
/// one pass: for group k the unit p minimising Σ w_i (n_i·p)², w_i = 1/var
/// at the current direction d_k = column k of R, i.e. the eigenvector of the
/// smallest eigenvalue of Σ w_i n_i n_iᵀ, signed like d_k. A group of fewer
/// than two segments keeps d_k.
inline Eigen::Matrix3d group_directions(const std::vector<Observation>& obs, const std::vector<int>& labels,
                                        const Eigen::Matrix3d& r, const NoiseModel& model) {
  return directions_alone(obs, labels, r, model).directions;
}

/// Result of a refinement, before the octahedral reduction.
struct Refined {
  Eigen::Matrix3d r;
  std::vector<int> labels;
  double cost;  // truncated quadratic Σ min(z², t²) at the result
  Eigen::Matrix3d covariance;
  double sigma0;
  std::array<int, 3> support;
  bool ok;
};

/// Gauss–Newton on SO(3) for min_R Σ_k Σ_{i ∈ C_k} w_ik (n_iᵀ R e_k)² with
/// the labels fixed, w_ik = 1 / var r_ik re-evaluated each iteration; the left
/// update R ← exp([δ]×) R with r_ik(δ) ≈ r_ik + δ·(d_k × n_i). Stops after
/// `iterations`, when |δ| < 1e-13, or when the normal matrix is singular.
inline Eigen::Matrix3d gauss_newton(const std::vector<Observation>& obs, const std::vector<int>& labels,
                                    Eigen::Matrix3d r, const NoiseModel& model, int iterations) {
  for (int it = 0; it < iterations; ++it) {
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
    Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < obs.size(); ++i) {
      const int k = labels[i] - 1;
      if (k < 0) continue;
      const Eigen::Vector3d d = r.col(k);
      double res, var;
      model.residual(obs[i], d, res, var);
      const Eigen::Vector3d j = d.cross(obs[i].n);
      normal.noalias() += j * j.transpose() / var;
      gradient += j * (res / var);
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(normal);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-12 * normal.trace())) break;
    const Eigen::Vector3d delta = -ldlt.solve(gradient);
    if (!delta.allFinite()) break;
    r = Rotationd::from_rotation_vector(delta).as_matrix() * r;
    if (delta.norm() < 1e-13) break;
  }
  return orthonormalize<double>(r).as_matrix();  // a rotation to working precision
}

/// The rotation fused from the directions found, each estimated alone (the
/// smallest eigenvector of A_k = Σ_{i∈C_k} n_i n_iᵀ / var r_i) with the
/// covariance C_k = σ̂0² (T_kᵀ A_k T_k)⁻¹ + σ_d² I in its tangent plane T_k,
/// by Gauss–Newton on min_R Σ_k ρ_kᵀ C_k⁻¹ ρ_k, ρ_k = T_kᵀ R e_k; returns
/// false (and leaves r alone) when fewer than two directions have support.
/// The covariance of the left error δ is (Σ_k J_kᵀ C_k⁻¹ J_k)⁻¹ with
/// J_k = −T_kᵀ [R e_k]×. With σ_d = 0 it is the two-stage form of the joint
/// estimate (the same to first order).
inline bool fuse_directions(const std::vector<Observation>& obs, const std::vector<int>& labels,
                            const NoiseModel& model, double sigma0, double direction_sigma, Eigen::Matrix3d& r,
                            Eigen::Matrix3d& covariance) {
  const DirectionGroups groups = directions_alone(obs, labels, r, model);
  std::array<bool, 3> usable{{false, false, false}};
  std::array<Eigen::Matrix<double, 3, 2>, 3> tangent;
  std::array<Eigen::Matrix2d, 3> weight;
  int used = 0;
  const double sd2 = std::pow(std::sin(direction_sigma * kDegree), 2);
  for (std::size_t k = 0; k < 3; ++k) {
    if (groups.count[k] < 2) continue;
    const Eigen::Vector3d d = groups.directions.col(int(k));
    tangent[k].col(0) = d.unitOrthogonal();
    tangent[k].col(1) = d.cross(tangent[k].col(0));
    const Eigen::Matrix2d info = tangent[k].transpose() * groups.information[k] * tangent[k];
    const Eigen::Matrix2d c = sigma0 * sigma0 * info.inverse() + sd2 * Eigen::Matrix2d::Identity();
    if (!c.allFinite() || !(c.determinant() > 0)) continue;
    weight[k] = c.inverse();
    usable[k] = true;
    ++used;
  }
  if (used < 2) return false;
  Eigen::Matrix3d q = r, normal = Eigen::Matrix3d::Zero();
  for (int it = 0; it < 8; ++it) {
    normal.setZero();
    Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < 3; ++k) {
      if (!usable[k]) continue;
      const Eigen::Vector3d x = q.col(int(k));
      const Eigen::Vector2d rho = tangent[k].transpose() * x;
      const Eigen::Matrix<double, 2, 3> j = -tangent[k].transpose() * skew(x);
      normal.noalias() += j.transpose() * weight[k] * j;
      gradient.noalias() += j.transpose() * weight[k] * rho;
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(normal);
    if (ldlt.info() != Eigen::Success) return false;
    const Eigen::Vector3d delta = -ldlt.solve(gradient);
    if (!delta.allFinite()) return false;
    q = Rotationd::from_rotation_vector(delta).as_matrix() * q;
    if (delta.norm() < 1e-13) break;
  }
  const Eigen::Matrix3d cov = normal.inverse();
  if (!cov.allFinite()) return false;
  r = orthonormalize<double>(q).as_matrix();
  covariance = cov;
  return true;
}

/// The joint estimate (erratum 8, 4.2.2 steps 3–4) from a hypothesis R0:
///  1. A hypothesis is good to about a degree, which the statistical test of a
///     long segment (σ of a tenth of a degree) would reject; so first group
///     the segments by angle, |n·d| ≤ sin(tolerance), with the tolerance
///     shrinking from start_tolerance_deg by factors of 3, each time followed
///     by the joint estimate on those groups; the step of lowest statistical
///     cost is kept.
///  2. Each group's vanishing point alone (group_directions), orthonormalised,
///     is kept when it lowers the cost.
///  3. Alternate classification (z-scores) and Gauss–Newton until the labels
///     no longer change.
/// The covariance of δ is σ̂0² (Σ w J Jᵀ)⁻¹ with σ̂0² = Σ w r² / ((n − 3) κ)
/// over the n inliers (1 when n ≤ 3), κ = NoiseModel::truncation.
inline Refined refine(const std::vector<Observation>& obs, const Eigen::Matrix3d& r0, const NoiseModel& model,
                      const RefinementOptions& options) {
  Refined out;
  out.r = r0;
  out.cost = classify(obs, out.r, model, out.labels);
  out.ok = false;
  auto keep_if_better = [&](const Eigen::Matrix3d& q) {
    std::vector<int> labels;
    const double cost = classify(obs, q, model, labels);
    if (cost < out.cost) {
      out.r = q;
      out.cost = cost;
      out.labels = labels;
    }
  };
  {
    Eigen::Matrix3d q = out.r;
    double tolerance = options.start_tolerance_deg;
    for (int step = 0; step < 3; ++step, tolerance /= 3) {
      const double coarse = std::sin(tolerance * kDegree);
      std::vector<int> coarse_labels(obs.size(), 0);
      for (std::size_t i = 0; i < obs.size(); ++i) {
        double best = coarse;
        for (int k = 0; k < 3; ++k) {
          const double a = std::abs(obs[i].n.dot(q.col(k)));
          if (a <= best && admissible(obs[i], q.col(k))) {
            best = a;
            coarse_labels[i] = k + 1;
          }
        }
      }
      q = gauss_newton(obs, coarse_labels, q, model, 5);
      keep_if_better(q);
    }
  }
  {
    const Eigen::Matrix3d p = group_directions(obs, out.labels, out.r, model);
    if (p.determinant() > 0.5) keep_if_better(orthonormalize<double>(p).as_matrix());
  }
  for (int round = 0; round <= options.max_reclassifications; ++round) {
    out.r = gauss_newton(obs, out.labels, out.r, model, options.max_iterations);
    std::vector<int> labels;
    const double cost = classify(obs, out.r, model, labels);
    const bool same = labels == out.labels;
    out.labels = labels;
    out.cost = cost;
    if (same) break;
  }
  // Support, covariance and variance factor on the final labels.
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  double weighted_ss = 0;
  int inliers = 0;
  out.support = {{0, 0, 0}};
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const int k = out.labels[i] - 1;
    if (k < 0) continue;
    const Eigen::Vector3d d = out.r.col(k);
    double res, var;
    model.residual(obs[i], d, res, var);
    const Eigen::Vector3d j = d.cross(obs[i].n);
    normal.noalias() += j * j.transpose() / var;
    weighted_ss += res * res / var;
    ++inliers;
    ++out.support[std::size_t(k)];
  }
  int found = 0;
  for (int s : out.support) found += s >= 2 ? 1 : 0;
  const double third = normal.trace() / 3;
  out.ok = found >= 2 && normal.determinant() > 1e-12 * third * third * third;
  out.sigma0 = inliers > 3 ? std::sqrt(weighted_ss / ((inliers - 3) * model.truncation)) : 1.0;
  out.covariance = out.ok ? Eigen::Matrix3d(out.sigma0 * out.sigma0 * normal.inverse())
                          : Eigen::Matrix3d::Constant(std::numeric_limits<double>::quiet_NaN());
  if (out.ok && options.direction_sigma_deg > 0) {
    fuse_directions(obs, out.labels, model, out.sigma0, options.direction_sigma_deg, out.r, out.covariance);
  }
  return out;
}

/// A refined candidate and its evidence (evidence_cost, lower is better).
struct Mode {
  Refined refined;
  double evidence;
};

/// The estimate from the refined candidates of a search. The best evidence
/// wins, unless other distinct optima within `window` of its evidence lie
/// nearby (within 6°, in its octahedral class): then the data do not decide
/// between them, and the estimate is their posterior-weighted mean (weights
/// exp(−Δ/2), Δ the evidence above the best's; a weighted chordal mean), the
/// segments are classified at it, and its covariance is the best optimum's
/// plus the weighted spread of the optima about the mean — the uncertainty a
/// single optimum would hide.
inline Refined combine_modes(const std::vector<Mode>& modes, const std::vector<Observation>& obs,
                             const NoiseModel& model, double window = 6.0) {
  const Mode* best = nullptr;
  for (const Mode& m : modes) {
    if (m.refined.ok && (!best || m.evidence < best->evidence)) best = &m;
  }
  if (!best) return modes.empty() ? Refined{Eigen::Matrix3d::Identity(), {}, 0, Eigen::Matrix3d::Zero(), 1, {{0, 0, 0}}, false}
                                  : modes.front().refined;
  const auto& octahedral = FiniteGroup<double>::octahedral();
  const Rotationd b = Rotationd::from_matrix(best->refined.r);
  std::vector<Rotationd> rotations;
  std::vector<double> weights;
  for (const Mode& m : modes) {
    const double excess = m.evidence - best->evidence;
    if (!m.refined.ok || excess > window) continue;
    const Rotationd r = b * octahedral.reduce(b.inverse() * Rotationd::from_matrix(m.refined.r)).rotation;
    if (b.angle_to(r) > 6 * kDegree) continue;
    bool seen = false;
    for (const Rotationd& q : rotations) seen = seen || q.angle_to(r) < 0.2 * kDegree;
    if (seen) continue;
    rotations.push_back(r);
    weights.push_back(std::exp(-0.5 * excess));
  }
  Refined out = best->refined;
  if (rotations.size() < 2) return out;
  VectorX<double> w(Eigen::Index(weights.size()));
  for (std::size_t k = 0; k < weights.size(); ++k) w(Eigen::Index(k)) = weights[k];
  const Rotationd mean = mean_chordal(rotations, w).mean;
  out.r = mean.as_matrix();
  out.cost = classify(obs, out.r, model, out.labels);
  out.support = {{0, 0, 0}};
  for (int l : out.labels) {
    if (l > 0) ++out.support[std::size_t(l - 1)];
  }
  Eigen::Matrix3d spread = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < rotations.size(); ++k) {
    const Eigen::Vector3d d = (rotations[k] * mean.inverse()).as_rotation_vector();
    spread += weights[k] * d * d.transpose();
  }
  out.covariance += spread / w.sum();
  return out;
}

/// The estimate from a refinement: R reduced to the central cell of the
/// octahedral group, labels renumbered to the reduced columns, vanishing
/// points, status.
inline ManhattanEstimate finish(const Refined& refined, const std::vector<Observation>& obs,
                                std::size_t segment_count, const InteriorOrientation& io) {
  ManhattanEstimate e;
  e.labels.assign(segment_count, 0);
  int found = 0;
  for (int s : refined.support) found += s >= 2 ? 1 : 0;
  e.directions_found = found;
  if (!refined.ok) {
    e.status = found <= 1 ? Status::one_direction_only : Status::no_pronounced_peak;
    e.message = found <= 1 ? "only one direction has support: the rotation about it is not determined"
                           : "the supported directions do not determine the rotation";
    return e;
  }
  const auto reduction = FiniteGroup<double>::octahedral().reduce(Rotationd::from_matrix(refined.r));
  e.rotation = reduction.rotation;
  // Column j of R G is ±column π(j) of R: old label π(j) becomes j.
  const Eigen::Matrix3d g = FiniteGroup<double>::octahedral().elements()[reduction.element].as_matrix();
  int renumber[4] = {0, 0, 0, 0};
  for (int j = 0; j < 3; ++j) {
    Eigen::Index old;
    g.col(j).cwiseAbs().maxCoeff(&old);
    renumber[old + 1] = j + 1;
    e.support[std::size_t(j)] = refined.support[std::size_t(old)];
  }
  for (std::size_t i = 0; i < obs.size(); ++i) {
    e.labels[std::size_t(obs[i].index)] = renumber[refined.labels[i]];
  }
  e.covariance = refined.covariance;
  e.sigma0 = refined.sigma0;
  e.vanishing_points = vanishing_points_of(e.rotation, io);
  e.status = Status::ok;
  std::ostringstream out;
  out << found << " directions, " << e.support[0] + e.support[1] + e.support[2] << " of " << segment_count
      << " segments";
  e.message = out.str();
  return e;
}

/// The estimate of a search whose candidates were refined and ranked on
/// `scoring`, the longest segments (a subset of `obs`, or all of them): the
/// combined modes and, when there are more segments, the winner refined
/// again on all of them. Ranking on the longest keeps a flood of short
/// clutter from outvoting the structure.
inline ManhattanEstimate finish_search(const std::vector<Mode>& modes, const std::vector<Observation>& scoring,
                                       const std::vector<Observation>& obs, const NoiseModel& model,
                                       const RefinementOptions& options, std::size_t segment_count,
                                       const InteriorOrientation& io) {
  const Refined best = combine_modes(modes, scoring, model);
  if (scoring.size() < obs.size()) return finish(refine(obs, best.r, model, options), obs, segment_count, io);
  return finish(best, scoring, segment_count, io);  // labels go by each observation's index
}

/// An estimate without an answer.
inline ManhattanEstimate no_estimate(Status status, const std::string& message, std::size_t segment_count) {
  ManhattanEstimate e;
  e.status = status;
  e.message = message;
  e.labels.assign(segment_count, 0);
  return e;
}

}  // namespace detail
}  // namespace legoland
}  // namespace rotkit
