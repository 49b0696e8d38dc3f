#pragma once
// Independent references for the tests, in long double (x87 extended, ε ≈ 1e-19)
// straight from the paper's closed forms; never computed by the code under test.

#include <Eigen/Core>
#include <Eigen/LU>

#include <cmath>
#include <random>
#include <vector>

#include "rotkit/constants.hpp"
#include "synthetic/draws.hpp"

namespace rotkit_test {

using LD = long double;
using Vec3L = Eigen::Matrix<LD, 3, 1>;
using Vec4L = Eigen::Matrix<LD, 4, 1>;  // (w, x, y, z)
using Mat3L = Eigen::Matrix<LD, 3, 3>;

inline const LD kPiL = rotkit::pi<long double>();

inline Mat3L skew_ld(const Vec3L& v) {
  Mat3L m;
  m << 0, -v(2), v(1), v(2), 0, -v(0), -v(1), v(0), 0;
  return m;
}

/// Eq. 4, R_Q(q) = ((q0² − q·q) I + 2 q qᵀ + 2 q0 S_q) / |q|², q = (w, x, y, z).
inline Mat3L matrix_ld(const Vec4L& q) {
  const LD q0 = q(0);
  const Vec3L v = q.tail<3>();
  return ((q0 * q0 - v.dot(v)) * Mat3L::Identity() + 2 * v * v.transpose() + 2 * q0 * skew_ld(v)) /
         q.squaredNorm();
}

/// Eq. 1, R(r, φ) = cos φ I + (1 − cos φ) r rᵀ + sin φ S_r.
inline Mat3L axis_angle_matrix_ld(const Vec3L& axis, LD angle) {
  const Vec3L r = axis.normalized();
  return std::cos(angle) * Mat3L::Identity() + (1 - std::cos(angle)) * r * r.transpose() +
         std::sin(angle) * skew_ld(r);
}

/// Eq. 3, the Rodrigues matrix.
inline Mat3L rodrigues_matrix_ld(const Vec3L& m) {
  const LD a = m(0), b = m(1), c = m(2);
  Mat3L r;
  r << 4 + a * a - b * b - c * c, 2 * a * b - 4 * c, 2 * a * c + 4 * b,  //
      2 * a * b + 4 * c, 4 - a * a + b * b - c * c, 2 * b * c - 4 * a,   //
      2 * a * c - 4 * b, 2 * b * c + 4 * a, 4 - a * a - b * b + c * c;
  return r / (4 + a * a + b * b + c * c);
}

/// Eq. 5, R(u) = (I − S_u)⁻¹ (I + S_u).
inline Mat3L cayley_matrix_ld(const Vec3L& u) {
  const Mat3L s = skew_ld(u);
  return (Mat3L::Identity() - s).inverse() * (Mat3L::Identity() + s);
}

inline Mat3L elementary_matrix_ld(int axis, LD angle) {
  return axis_angle_matrix_ld(Vec3L::Unit(axis), angle);
}

/// Euler angles by their definition: extrinsic "ijk" R = R_k(c) R_j(b) R_i(a),
/// intrinsic "IJK" R = R_i(a) R_j(b) R_k(c).
inline Mat3L euler_matrix_ld(const int axes[3], bool intrinsic, const Vec3L& angles) {
  const Mat3L r1 = elementary_matrix_ld(axes[0], angles(0));
  const Mat3L r2 = elementary_matrix_ld(axes[1], angles(1));
  const Mat3L r3 = elementary_matrix_ld(axes[2], angles(2));
  return intrinsic ? Mat3L(r1 * r2 * r3) : Mat3L(r3 * r2 * r1);
}

/// Quaternion (w, x, y, z) of axis-angle, in long double.
inline Vec4L quaternion_ld(const Vec3L& axis, LD angle) {
  const Vec3L r = axis.normalized();
  Vec4L q;
  q << std::cos(angle / 2), std::sin(angle / 2) * r;
  return q;
}

/// Angle (rad) between the rotations of two quaternions (w, x, y, z), sign-blind:
/// 2 atan2(|vec(p̄ q)|, |w(p̄ q)|).
inline LD quaternion_angle_ld(const Vec4L& p, const Vec4L& q) {
  const Vec4L pn = p.normalized(), qn = q.normalized();
  const LD w = pn(0) * qn(0) + pn.tail<3>().dot(qn.tail<3>());
  const Vec3L v = pn(0) * qn.tail<3>() - qn(0) * pn.tail<3>() - pn.tail<3>().cross(qn.tail<3>());
  return 2 * std::atan2(v.norm(), std::fabs(w));
}

/// Angle between two rotation matrices via the quaternion of Rᵀ S (accurate).
inline LD matrix_angle_ld(const Mat3L& r, const Mat3L& s) {
  const Mat3L d = r.transpose() * s;
  const Vec3L a(d(2, 1) - d(1, 2), d(0, 2) - d(2, 0), d(1, 0) - d(0, 1));
  return std::atan2(a.norm(), d.trace() - 1);
}

/// One test angle set: random axes at the given angle.
struct AngleCase {
  Vec3L axis;
  LD angle;
};

/// Dense angle fixtures: exactly 0, 1e-k and π − 1e-k for k = 1…15, exactly π
/// (in long double), each about `per_angle` random axes plus the coordinate
/// axes and a generic fixed axis.
inline std::vector<AngleCase> edge_angle_cases(std::mt19937_64& rng, int per_angle) {
  std::normal_distribution<double> g;
  std::vector<LD> angles = {0.0L, kPiL, kPiL - 1e-6L, 1e-8L};
  for (int k = 1; k <= 15; ++k) {
    angles.push_back(std::pow(10.0L, -k));
    angles.push_back(kPiL - std::pow(10.0L, -k));
  }
  std::vector<Vec3L> axes = {Vec3L::UnitX(), Vec3L::UnitY(), Vec3L::UnitZ(), Vec3L(1, 2, 3).normalized(),
                             Vec3L(-0.3L, 0.1L, 0.9L).normalized()};
  std::vector<AngleCase> cases;
  for (LD a : angles) {
    for (const Vec3L& ax : axes) cases.push_back({ax, a});
    for (int n = 0; n < per_angle; ++n) {
      cases.push_back({rotkit_synthetic::draw<3, LD>(g, rng).normalized(), a});
    }
  }
  return cases;
}

/// Uniformly distributed random unit quaternion (w, x, y, z), w ≥ 0.
inline Vec4L random_quaternion_ld(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  Vec4L q = rotkit_synthetic::draw<4, LD>(g, rng);
  q.normalize();
  if (q(0) < 0) q = -q;
  return q;
}

/// A uniformly distributed random rotation in S, drawn in long double.
template <typename S>
rotkit::Rotation<S> random_rotation(std::mt19937_64& rng) {
  const Vec4L q = random_quaternion_ld(rng);
  return rotkit::Rotation<S>::from_quaternion(S(q(0)), S(q(1)), S(q(2)), S(q(3)));
}

}  // namespace rotkit_test
