// Accuracy of every representation at every angle, against long-double
// references from the paper's closed forms (eqs. 1–5, Table 1), plus the
// Euler conventions pinned to scipy's.

#include <rotkit/constants.hpp>
#include <rotkit/rotation.hpp>

#include <iomanip>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "support/catch.hpp"
#include "support/matchers.hpp"
#include "support/reference.hpp"

using namespace rotkit_test;
using namespace rotkit_synthetic;
using rotkit::Rotation;

namespace {

template <typename S>
struct Accuracy;
// Issue #2 targets: double — matrix→quaternion→matrix 4e-15 (Frobenius),
// quaternion and rotation vector 3e-15 rad, Rodrigues/Cayley 1e-14 relative;
// float — 2e-6 throughout.
template <>
struct Accuracy<double> {
  static constexpr double matrix = 4e-15, angle = 3e-15, relative = 1e-14;
};
template <>
struct Accuracy<float> {
  static constexpr double matrix = 2e-6, angle = 2e-6, relative = 2e-6;
};

template <typename S>
Eigen::Quaternion<S> to_quaternion(const Vec4L& q) {
  return Eigen::Quaternion<S>(static_cast<S>(q(0)), static_cast<S>(q(1)), static_cast<S>(q(2)),
                              static_cast<S>(q(3)));
}

template <typename S>
Vec4L to_ld(const Eigen::Quaternion<S>& q) {
  return Vec4L(LD(q.w()), LD(q.x()), LD(q.y()), LD(q.z()));
}

LD relative_error(const Vec3L& got, const Vec3L& want) {
  const LD n = want.norm();
  return n == 0 ? got.norm() : (got - want).norm() / n;
}

// Worst errors over a set of cases, so that a failure reports the worst case.
struct Worst {
  LD value = 0;
  LD angle = 0;
  Vec3L axis = Vec3L::Zero();
  void update(LD err, const AngleCase& c) {
    if (!(err <= value)) {  // NaN counts as worst
      value = err;
      angle = c.angle;
      axis = c.axis;
    }
  }
};

template <typename S>
void check_case_set(const std::vector<AngleCase>& cases) {
  Worst quat_from_matrix, matrix_round_trip, rotvec_round_trip, rotvec_quat, rodrigues_round_trip,
      rodrigues_from_quat, rodrigues_matrix, cayley_round_trip, cayley_from_quat, cayley_matrix, angle_error;
  for (const AngleCase& c : cases) {
    const Vec4L q_ref = quaternion_ld(c.axis, c.angle);
    const Eigen::Matrix<S, 3, 3> r = matrix_ld(q_ref).cast<S>();

    // matrix → quaternion, against the reference quaternion.
    const Rotation<S> from_m = Rotation<S>::from_matrix(r);
    quat_from_matrix.update(quaternion_angle_ld(to_ld(from_m.as_quaternion()), q_ref), c);
    // matrix → quaternion → matrix, against the input matrix.
    matrix_round_trip.update(LD((from_m.as_matrix() - r).norm()), c);
    // the angle.
    angle_error.update(std::fabs(LD(from_m.angle()) - std::min(c.angle, 2 * kPiL - c.angle)), c);

    // rotation vector → rotation → rotation vector, and against the quaternion
    // of the (rounded) input vector computed in long double.
    const Eigen::Matrix<S, 3, 1> v = (c.axis * c.angle).cast<S>();
    const Rotation<S> from_v = Rotation<S>::from_rotation_vector(v);
    const Vec3L v_ld = v.template cast<LD>();
    const Vec4L q_v = v_ld.norm() == 0 ? Vec4L(1, 0, 0, 0) : quaternion_ld(v_ld, v_ld.norm());
    rotvec_quat.update(quaternion_angle_ld(to_ld(from_v.as_quaternion()), q_v), c);
    {
      const Eigen::Matrix<S, 3, 1> back = from_v.as_rotation_vector();
      LD err = (back.template cast<LD>() - v_ld).norm();
      if (v_ld.norm() > 0) {  // the other representation of the same rotation at |v| ≈ π
        const Vec3L twin = v_ld - (2 * kPiL / v_ld.norm()) * v_ld;
        err = std::min(err, (back.template cast<LD>() - twin).norm());
      }
      rotvec_round_trip.update(err, c);
    }

    // Rodrigues and Cayley, wherever finite (φ < π).
    if (c.angle < kPiL) {
      const LD t = std::tan(c.angle / 2);
      const Eigen::Matrix<S, 3, 1> m = (2 * t * c.axis).cast<S>();
      const Eigen::Matrix<S, 3, 1> u = (t * c.axis).cast<S>();
      const Rotation<S> from_rod = Rotation<S>::from_rodrigues(m);
      const Rotation<S> from_cay = Rotation<S>::from_cayley(u);
      rodrigues_round_trip.update(relative_error(from_rod.as_rodrigues().template cast<LD>(), m.template cast<LD>()),
                                  c);
      cayley_round_trip.update(relative_error(from_cay.as_cayley().template cast<LD>(), u.template cast<LD>()), c);
      // eq. 3 and eq. 5 in long double, against the matrices of the rotations.
      const Vec3L m_ld = m.template cast<LD>(), u_ld = u.template cast<LD>();
      rodrigues_matrix.update((from_rod.as_matrix().template cast<LD>() - rodrigues_matrix_ld(m_ld)).norm(), c);
      // Eq. 5 by inversion has condition ~|u|² even in long double; beyond
      // |u| = 100 use its equal closed form, eq. 3 with m = 2u.
      const Mat3L cayley_ref = u_ld.norm() <= 100 ? cayley_matrix_ld(u_ld) : rodrigues_matrix_ld(Vec3L(2 * u_ld));
      cayley_matrix.update((from_cay.as_matrix().template cast<LD>() - cayley_ref).norm(), c);
      // from a given (rounded) quaternion: m = 2 q/q0, u = q/q0 in long double.
      const Eigen::Quaternion<S> qs = to_quaternion<S>(q_ref);
      const Rotation<S> from_q = Rotation<S>::from_quaternion(qs);
      const Vec4L qn = to_ld(from_q.as_quaternion());
      if (qn(0) > 0) {
        rodrigues_from_quat.update(
            relative_error(from_q.as_rodrigues().template cast<LD>(), Vec3L(2 * qn.tail<3>() / qn(0))), c);
        cayley_from_quat.update(relative_error(from_q.as_cayley().template cast<LD>(), Vec3L(qn.tail<3>() / qn(0))),
                                c);
      }
    }
  }
  const double tol_m = Accuracy<S>::matrix, tol_a = Accuracy<S>::angle, tol_r = Accuracy<S>::relative;
  auto report = [](const char* what, const Worst& w) {
    std::ostringstream out;
    out.precision(3);
    out << what << ": worst " << double(w.value) << " at angle " << std::setprecision(17) << double(w.angle)
        << " about " << show(w.axis);
    return out.str();
  };
  INFO(report("matrix->quaternion", quat_from_matrix));
  CHECK(double(quat_from_matrix.value) <= tol_a);
  INFO(report("matrix round trip", matrix_round_trip));
  CHECK(double(matrix_round_trip.value) <= tol_m);
  INFO(report("angle", angle_error));
  CHECK(double(angle_error.value) <= tol_a);
  INFO(report("rotation vector -> quaternion", rotvec_quat));
  CHECK(double(rotvec_quat.value) <= tol_a);
  INFO(report("rotation vector round trip", rotvec_round_trip));
  CHECK(double(rotvec_round_trip.value) <= tol_a);
  INFO(report("Rodrigues round trip", rodrigues_round_trip));
  CHECK(double(rodrigues_round_trip.value) <= tol_r);
  INFO(report("Rodrigues from quaternion", rodrigues_from_quat));
  CHECK(double(rodrigues_from_quat.value) <= tol_r);
  INFO(report("Rodrigues matrix (eq. 3)", rodrigues_matrix));
  CHECK(double(rodrigues_matrix.value) <= tol_m);
  INFO(report("Cayley round trip", cayley_round_trip));
  CHECK(double(cayley_round_trip.value) <= tol_r);
  INFO(report("Cayley from quaternion", cayley_from_quat));
  CHECK(double(cayley_from_quat.value) <= tol_r);
  INFO(report("Cayley matrix (eq. 5)", cayley_matrix));
  CHECK(double(cayley_matrix.value) <= tol_m);
}

std::vector<AngleCase> random_cases(std::mt19937_64& rng, int n) {
  std::vector<AngleCase> cases;
  cases.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const Vec4L q = random_quaternion_ld(rng);
    const LD s = q.tail<3>().norm();
    cases.push_back({s > 0 ? Vec3L(q.tail<3>() / s) : Vec3L::UnitX(), 2 * std::atan2(s, q(0))});
  }
  return cases;
}

}  // namespace

TEMPLATE_TEST_CASE("every representation is accurate on 1e5 random rotations", "[representations][accuracy]",
                   double, float) {
  const std::uint64_t seed = 20261213;
  CAPTURE(seed);
  std::mt19937_64 rng(seed);
  check_case_set<TestType>(random_cases(rng, 100000));
}

TEMPLATE_TEST_CASE("every representation is accurate at 0, 1e-k, pi - 1e-k and pi", "[representations][accuracy]",
                   double, float) {
  const std::uint64_t seed = 7;
  CAPTURE(seed);
  std::mt19937_64 rng(seed);
  check_case_set<TestType>(edge_angle_cases(rng, 40));
}

TEST_CASE("matrix from quaternion is eq. 2 / eq. 4", "[representations]") {
  std::mt19937_64 rng(11);
  for (int n = 0; n < 1000; ++n) {
    const Vec4L q = random_quaternion_ld(rng);
    const Eigen::Quaterniond qd = to_quaternion<double>(q);
    CHECK_THAT(rotkit::matrix_from_unit_quaternion(qd), IsMatrixNear(Eigen::Matrix3d(matrix_ld(q).cast<double>()), 4e-15));
  }
}

TEST_CASE("skew(a) b is the cross product", "[representations]") {
  const Eigen::Vector3d a(0.3, -1.2, 2.5), b(-0.7, 0.4, 1.9);
  CHECK_THAT(Eigen::Vector3d(rotkit::skew(a) * b), IsMatrixNear(Eigen::Vector3d(a.cross(b)), 1e-15));
  CHECK_THAT(Eigen::Matrix3d(rotkit::skew(a).transpose()), IsMatrixNear(Eigen::Matrix3d(-rotkit::skew(a)), 0.0));
}

TEST_CASE("the canonical quaternion has w >= 0, and a fixed sign at w = 0", "[representations]") {
  const auto c = rotkit::canonical(Eigen::Quaterniond(-0.5, 0.5, -0.5, 0.5));
  CHECK(c.w() == 0.5);
  CHECK(c.y() == 0.5);
  const auto h = rotkit::canonical(Eigen::Quaterniond(0.0, 0.0, -0.6, 0.8));
  CHECK(h.y() == 0.6);
  CHECK(h.z() == -0.8);
  const auto hz = rotkit::canonical(Eigen::Quaterniond(-0.0, 0.0, 0.0, -1.0));
  CHECK(hz.z() == 1.0);
}

// ---------------------------------------------------------------------------
// Euler angles
// ---------------------------------------------------------------------------

namespace {

const std::vector<std::string>& all_sequences() {
  static const std::vector<std::string> seqs = {"xyz", "xzy", "yxz", "yzx", "zxy", "zyx",  // Tait–Bryan
                                                "xyx", "xzx", "yxy", "yzy", "zxz", "zyz",  // proper
                                                "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX",  //
                                                "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ"};
  return seqs;
}

template <typename S>
Eigen::Matrix<S, 3, 1> random_euler_angles(std::mt19937_64& rng, bool proper, double margin) {
  const double pi = rotkit::kPi;
  std::uniform_real_distribution<double> outer(-pi, pi);
  std::uniform_real_distribution<double> middle(proper ? margin : -pi / 2 + margin,
                                                proper ? pi - margin : pi / 2 - margin);
  const double first = outer(rng);
  const double second = middle(rng);
  const double third = outer(rng);
  return Eigen::Matrix<S, 3, 1>(S(first), S(second), S(third));
}

}  // namespace

TEMPLATE_TEST_CASE("from_euler matches the definition for all 24 conventions", "[representations][euler]", double,
                   float) {
  using S = TestType;
  const std::uint64_t seed = 99;
  CAPTURE(seed);
  std::mt19937_64 rng(seed);
  for (const std::string& name : all_sequences()) {
    CAPTURE(name);
    const auto seq = rotkit::EulerSequence::parse(name);
    for (int n = 0; n < 500; ++n) {
      const auto angles = random_euler_angles<S>(rng, seq.proper(), 0.0);
      const Eigen::Matrix<S, 3, 3> want =
          euler_matrix_ld(seq.axes().data(), seq.intrinsic(), angles.template cast<LD>()).template cast<S>();
      const Rotation<S> r = Rotation<S>::from_euler(name, angles);
      REQUIRE_THAT(r.as_matrix(), IsMatrixNear(want, 4 * Accuracy<S>::matrix));
    }
  }
}

TEMPLATE_TEST_CASE("as_euler inverts from_euler with scipy's ranges", "[representations][euler]", double, float) {
  using S = TestType;
  const double pi = rotkit::kPi;
  std::mt19937_64 rng(5);
  for (const std::string& name : all_sequences()) {
    CAPTURE(name);
    const auto seq = rotkit::EulerSequence::parse(name);
    for (int n = 0; n < 500; ++n) {
      // Away from gimbal lock the angles themselves are well conditioned.
      const auto angles = random_euler_angles<S>(rng, seq.proper(), 0.05);
      const auto back = Rotation<S>::from_euler(seq, angles).as_euler(seq);
      REQUIRE_THAT(back, IsMatrixNear(angles, 200 * Accuracy<S>::angle));
    }
    // Any rotation: the angles are in range and reproduce the rotation.
    for (int n = 0; n < 500; ++n) {
      const Vec4L q = random_quaternion_ld(rng);
      const auto r = Rotation<S>::from_quaternion(to_quaternion<S>(q));
      const auto e = r.as_euler(seq);
      CHECK(std::abs(double(e(0))) <= pi);
      CHECK(std::abs(double(e(2))) <= pi);
      if (seq.proper()) {
        CHECK(e(1) >= S(0));
        CHECK(double(e(1)) <= pi);
      } else {
        CHECK(std::abs(double(e(1))) <= pi / 2);
      }
      REQUIRE_THAT(Rotation<S>::from_euler(seq, e), IsRotationNear(r, 2 * Accuracy<S>::angle));
    }
  }
}

TEMPLATE_TEST_CASE("at gimbal lock the third Euler angle is 0", "[representations][euler]", double, float) {
  using S = TestType;
  const S pi = rotkit::pi<S>();
  for (const std::string& name : all_sequences()) {
    CAPTURE(name);
    const auto seq = rotkit::EulerSequence::parse(name);
    const S locks[2] = {seq.proper() ? S(0) : pi / 2, seq.proper() ? pi : -pi / 2};
    for (S lock : locks) {
      CAPTURE(lock);
      const Eigen::Matrix<S, 3, 1> angles(S(0.4), lock, S(-1.1));
      const Rotation<S> r = Rotation<S>::from_euler(seq, angles);
      const auto e = r.as_euler(seq);
      CHECK(e(2) == S(0));
      CHECK(std::abs(double(e(1) - lock)) <= 2 * Accuracy<S>::angle);
      CHECK_THAT(Rotation<S>::from_euler(seq, e), IsRotationNear(r, 4 * Accuracy<S>::angle));
    }
  }
}

TEST_CASE("Euler angles agree with scipy's Rotation.from_euler / as_euler", "[representations][euler]") {
  // Values printed by scipy 1.17.1 (its quaternions reordered to w, x, y, z):
  // from_euler(seq, angles_in, degrees=True) and its as_euler(seq), which
  // also pins the canonical ranges (yxy) and gimbal lock (third angle 0).
  struct Pin {
    const char* seq;
    Eigen::Vector3d angles_in;
    Eigen::Vector4d wxyz;
    Eigen::Vector3d angles_out;
  };
  const Pin pins[] = {
      {"xyz", {10, 20, 30}, {0.9515485246437885, 0.03813457647485015, 0.18930785741199999, 0.2392983377447303}, {10, 20, 30}},
      {"XYZ", {10, 20, 30}, {0.943714364147489, 0.12767944069578063, 0.14487812541736914, 0.2685358227515692}, {10, 20, 30}},
      {"zxz", {45, 60, -30}, {0.8586164364012611, 0.3966766701456176, -0.3043807145043603, 0.11303899832181546}, {45, 60, -30}},
      {"ZYX", {-120, 35, 80}, {0.19790076775478443, 0.506011141230921, -0.41572899236006966, -0.7293541087726378}, {-120, 35, 80}},
      {"yxy", {170, -100, 5}, {0.02803800174055554, -0.09998886423165007, 0.6421758183121905, -0.759490826714273}, {-10, 100, -175}},
      {"XZY", {-179, 89, 33}, {-0.19309351543261788, -0.6855897491264429, 0.6737878153560275, -0.19670172868677696}, {-179, 89, 33}},
  };
  const double deg = rotkit::kDegree;
  for (const Pin& p : pins) {
    CAPTURE(p.seq);
    const auto r = rotkit::Rotationd::from_euler(p.seq, p.angles_in * deg);
    const Eigen::Quaterniond want(p.wxyz(0), p.wxyz(1), p.wxyz(2), p.wxyz(3));
    CHECK_THAT(r.as_quaternion(), IsQuaternionNear(want, 1e-15));
    CHECK_THAT(Eigen::Vector3d(r.as_euler(p.seq) / deg), IsMatrixNear(p.angles_out, 1e-12));
  }
  // Gimbal lock: scipy's as_euler of from_euler(seq, (23, lock, -41)).
  struct Lock {
    const char* seq;
    double middle;
    Eigen::Vector3d angles_out;
  };
  const Lock locks[] = {{"xyz", 90, {64, 90, 0}},  {"xyz", -90, {-18, -90, 0}}, {"XYZ", 90, {-18, 90, 0}},
                        {"XYZ", -90, {64, -90, 0}}, {"zxz", 0, {-18, 0, 0}},     {"zxz", 180, {64, 180, 0}},
                        {"ZXZ", 0, {-18, 0, 0}},    {"ZXZ", 180, {64, 180, 0}}};
  for (const Lock& l : locks) {
    CAPTURE(l.seq, l.middle);
    const auto r = rotkit::Rotationd::from_euler(l.seq, Eigen::Vector3d(23, l.middle, -41) * deg);
    const Eigen::Vector3d e = r.as_euler(l.seq) / deg;
    CHECK_THAT(e, IsMatrixNear(l.angles_out, 1e-12));
    CHECK(e(2) == 0.0);
  }
}

TEST_CASE("bad Euler sequences are rejected with a message", "[representations][euler][errors]") {
  for (const char* bad : {"xy", "xyzx", "xYz", "xxy", "xyy", "abc", "", "x z"}) {
    CAPTURE(bad);
    CHECK_THROWS_AS(rotkit::EulerSequence::parse(bad), rotkit::invalid_input);
  }
  CHECK_THROWS_WITH(rotkit::EulerSequence::parse("xYz"), Catch::Contains("mixed upper and lower case"));
  CHECK_THROWS_WITH(rotkit::EulerSequence::parse("zzy"), Catch::Contains("consecutive axes are equal"));
  CHECK_THROWS_WITH(rotkit::Rotationd::from_euler("xyw", Eigen::Vector3d::Zero()), Catch::Contains("'w' is not an axis"));
  CHECK_NOTHROW(rotkit::EulerSequence::parse("xyx"));
}
