// Rotation<S>: the property battery over every representation, both scalar
// types, random and nasty inputs; and the errors.

#include <rotkit/constants.hpp>
#include <rotkit/rotation.hpp>

#include <limits>
#include <random>
#include <vector>

#include "support/catch.hpp"
#include "synthetic/draws.hpp"
#include "support/matchers.hpp"
#include "support/reference.hpp"

using namespace rotkit_test;
using namespace rotkit_synthetic;
using rotkit::Rotation;

namespace {

template <typename S>
constexpr double eps() {
  return double(std::numeric_limits<S>::epsilon());
}

/// The fixtures every property runs on: identity, 1e-8 rad, π exactly (as
/// a quaternion with w = 0), π − 1e-6, π about generic axes, and seeded
/// random rotations.
template <typename S>
std::vector<Rotation<S>> fixtures(std::uint64_t seed, int random_count) {
  using V = Eigen::Matrix<S, 3, 1>;
  const S pi = rotkit::pi<S>();
  std::vector<Rotation<S>> r = {
      Rotation<S>::identity(),
      Rotation<S>::from_axis_angle(V(1, 2, 3), S(1e-8)),
      Rotation<S>::from_quaternion(S(0), S(1), S(0), S(0)),               // exactly π about x
      Rotation<S>::from_quaternion(S(0), S(0.6), S(0), S(-0.8)),          // exactly π, generic axis
      Rotation<S>::from_quaternion(S(0), S(2), S(-3), S(6)),              // exactly π, generic axis
      Rotation<S>::from_axis_angle(V(-1, S(0.5), S(0.25)), pi - S(1e-6)),       //
      Rotation<S>::from_axis_angle(V(S(0.3), S(-0.2), S(0.9)), pi),                //
      Rotation<S>::from_axis_angle(V(0, 0, 1), S(1e-30)),                 // tiny
  };
  std::mt19937_64 rng(seed);
  for (int n = 0; n < random_count; ++n) {
    const Vec4L q = random_quaternion_ld(rng);
    r.push_back(Rotation<S>::from_quaternion(S(q(0)), S(q(1)), S(q(2)), S(q(3))));
  }
  return r;
}

template <typename S>
bool is_unit(const Eigen::Matrix<S, 3, 1>& v, double tol) {
  return std::abs(double(v.norm()) - 1.0) <= tol;
}

}  // namespace

TEMPLATE_TEST_CASE("round trips land in their output ranges", "[rotation][properties]", double, float) {
  using S = TestType;
  const double pi = rotkit::kPi;
  const std::uint64_t seed = 1;
  CAPTURE(seed);
  for (const Rotation<S>& r : fixtures<S>(seed, 2000)) {
    CAPTURE(r.as_wxyz());
    const auto q = r.as_quaternion();
    CHECK(q.w() >= S(0));
    CHECK(std::abs(double(q.norm()) - 1) <= 4 * eps<S>());

    const auto aa = r.as_axis_angle();
    CHECK(aa.angle >= S(0));
    CHECK(aa.angle <= S(pi));  // π rounded to S
    CHECK(is_unit(aa.axis, 4 * eps<S>()));
    CHECK_THAT(Rotation<S>::from_axis_angle(aa), IsRotationNear(r, 8 * eps<S>()));

    const auto v = r.as_rotation_vector();
    CHECK(double(v.norm()) <= double(S(pi)) * (1 + 2 * eps<S>()));
    CHECK_THAT(Rotation<S>::from_rotation_vector(v), IsRotationNear(r, 8 * eps<S>()));

    CHECK_THAT(Rotation<S>::from_matrix(r.as_matrix()), IsRotationNear(r, 8 * eps<S>()));
    CHECK_THAT(Rotation<S>::from_wxyz(r.as_wxyz()), IsRotationNear(r, 4 * eps<S>()));
    CHECK(std::abs(double(r.angle() - aa.angle)) <= 4 * eps<S>());

    if (q.w() > S(1e-3)) {  // Rodrigues and Cayley exist, and are well conditioned here
      CHECK_THAT(Rotation<S>::from_rodrigues(r.as_rodrigues()), IsRotationNear(r, 8 * eps<S>()));
      CHECK_THAT(Rotation<S>::from_cayley(r.as_cayley()), IsRotationNear(r, 8 * eps<S>()));
      CHECK_THAT(r.as_rodrigues(), IsMatrixNear(Eigen::Matrix<S, 3, 1>(S(2) * r.as_cayley()), 8 * eps<S>() * (1 + double(r.as_rodrigues().norm()))));
    }
  }
}

TEMPLATE_TEST_CASE("composition is associative and matches the matrix product", "[rotation][properties]", double,
                   float) {
  using S = TestType;
  const auto rs = fixtures<S>(2, 300);
  for (std::size_t i = 0; i + 2 < rs.size(); ++i) {
    const auto &a = rs[i], &b = rs[i + 1], &c = rs[i + 2];
    CHECK_THAT((a * b) * c, IsRotationNear(a * (b * c), 16 * eps<S>()));
    CHECK_THAT((a * b).as_matrix(), IsMatrixNear(Eigen::Matrix<S, 3, 3>(a.as_matrix() * b.as_matrix()), 16 * eps<S>()));
    Rotation<S> ab = a;
    ab *= b;
    CHECK_THAT(ab, IsRotationNear(a * b, 0.0));
  }
}

TEMPLATE_TEST_CASE("r * r.inverse() is the identity", "[rotation][properties]", double, float) {
  using S = TestType;
  for (const auto& r : fixtures<S>(3, 1000)) {
    CHECK((r * r.inverse()).angle() <= S(4 * eps<S>()));
    CHECK((r.inverse() * r).angle() <= S(4 * eps<S>()));
    CHECK_THAT(r.inverse().as_matrix(), IsMatrixNear(Eigen::Matrix<S, 3, 3>(r.as_matrix().transpose()), 8 * eps<S>()));
  }
}

TEMPLATE_TEST_CASE("the action on vectors equals the matrix product", "[rotation][properties]", double, float) {
  using S = TestType;
  std::mt19937_64 rng(4);
  std::normal_distribution<double> g;
  for (const auto& r : fixtures<S>(4, 1000)) {
    const Eigen::Matrix<S, 3, 1> x = rotkit_synthetic::draw<3, S>(g, rng);
    const Eigen::Matrix<S, 3, 1> y = r * x;
    CHECK_THAT(y, IsMatrixNear(Eigen::Matrix<S, 3, 1>(r.as_matrix() * x), 8 * eps<S>() * double(x.norm())));
    CHECK(std::abs(double(y.norm() - x.norm())) <= 8 * eps<S>() * double(x.norm()));
  }
}

TEMPLATE_TEST_CASE("1000 compositions keep the quaternion unit and the matrix orthonormal",
                   "[rotation][properties]", double, float) {
  using S = TestType;
  const auto rs = fixtures<S>(5, 1000);
  Rotation<S> acc = Rotation<S>::identity();
  for (std::size_t n = 0; n < 1000; ++n) acc = acc * rs[n % rs.size()];
  const double drift = std::abs(double(acc.quaternion().norm()) - 1);
  INFO("norm drift " << drift);
  // Each product changes |q| by at most a few ulps; the bound is the
  // deterministic worst case, the typical drift is ~√1000 ulps.
  CHECK(drift <= 1000 * 2 * eps<S>());
  const Eigen::Matrix<S, 3, 3> m = acc.as_matrix();
  using M3 = Eigen::Matrix<S, 3, 3>;
  CHECK_THAT(M3(m.transpose() * m), IsMatrixNear(M3(M3::Identity()), 1000 * 8 * eps<S>()));
  // and it is still accepted as a rotation matrix
  CHECK_NOTHROW(Rotation<S>::from_matrix(m));
}

TEMPLATE_TEST_CASE("angle, angle_to and is_approx", "[rotation]", double, float) {
  using S = TestType;
  using V = Eigen::Matrix<S, 3, 1>;
  const S pi = rotkit::pi<S>();
  const auto a = Rotation<S>::from_axis_angle(V(0, 1, 0), S(0.25));
  const auto b = Rotation<S>::from_axis_angle(V(0, 1, 0), S(0.75));
  CHECK(std::abs(double(a.angle_to(b)) - 0.5) <= 8 * eps<S>());
  CHECK(std::abs(double(Rotation<S>::from_axis_angle(V(1, 1, 0), S(-0.5)).angle()) - 0.5) <= 8 * eps<S>());
  CHECK(Rotation<S>::from_quaternion(S(0), S(0), S(1), S(0)).angle() == pi);
  CHECK(a.is_approx(a));
  CHECK_FALSE(a.is_approx(b));
  CHECK(a.is_approx(b, S(0.6)));
  // angles larger than π wrap
  CHECK(std::abs(double(Rotation<S>::from_axis_angle(V(0, 0, 1), S(1.5) * pi).angle()) - 0.5 * double(pi)) <= 8 * eps<S>());
  CHECK(Rotation<S>::from_axis_angle(V(0, 0, 1), S(2) * pi).is_approx(Rotation<S>::identity(), S(8 * eps<S>())));
}

TEST_CASE("cast changes the scalar and keeps the rotation", "[rotation]") {
  const auto r = rotkit::Rotationd::from_axis_angle(Eigen::Vector3d(1, -2, 0.5), 2.0);
  const rotkit::Rotationf f = r.cast<float>();
  CHECK(f.cast<double>().angle_to(r) <= 1e-7);
  CHECK(r.cast<double>().angle_to(r) == 0.0);
}

TEST_CASE("tiny and huge inputs", "[rotation][edge]") {
  // 1e-300 rad: exact series, the axis survives |v|² underflow
  const Eigen::Vector3d tiny(1e-300, -2e-300, 0);
  const auto r = rotkit::Rotationd::from_rotation_vector(tiny);
  CHECK_THAT(r.as_rotation_vector(), IsMatrixNear(tiny, 1e-315));
  CHECK_THAT(r.as_axis_angle().axis, IsMatrixNear(Eigen::Vector3d(Eigen::Vector3d(1, -2, 0).normalized()), 1e-15));
  // quaternion norms far from 1
  CHECK_THAT(rotkit::Rotationd::from_quaternion(1e-300, 1e-300, 0, 0),
             IsRotationNear(rotkit::Rotationd::from_axis_angle(Eigen::Vector3d::UnitX(), rotkit::kPi / 2), 1e-15));
  CHECK_THAT(rotkit::Rotationd::from_quaternion(0, 3e300, 4e300, 0).as_axis_angle().axis,
             IsMatrixNear(Eigen::Vector3d(0.6, 0.8, 0), 1e-15));
  // Rodrigues vectors of norm 1e12 (within 4e-12 of 180°) and 1e200
  const auto near_pi = rotkit::Rotationd::from_rodrigues(Eigen::Vector3d(0, 0, 1e12));
  CHECK(std::abs(near_pi.angle() - (rotkit::kPi - 4e-12)) <= 1e-15);
  CHECK_THAT(near_pi.as_rodrigues(), IsMatrixNear(Eigen::Vector3d(0, 0, 1e12), 1e-3));
  CHECK(std::abs(rotkit::Rotationd::from_rodrigues(Eigen::Vector3d(1e200, 0, 0)).angle() - rotkit::kPi) <= 1e-15);
  // a huge rotation vector: the angle is taken modulo 2π exactly as given
  const auto big = rotkit::Rotationd::from_rotation_vector(Eigen::Vector3d(0, 1e6, 0));
  CHECK_THAT(big, IsRotationNear(rotkit::Rotationd::from_axis_angle(Eigen::Vector3d::UnitY(), std::remainder(1e6, 2 * rotkit::kPi)), 1e-9));
}

TEST_CASE("from_matrix accepts rotations within sqrt(eps) and rejects everything else", "[rotation][errors]") {
  const Eigen::Matrix3d r = rotkit::Rotationd::from_axis_angle(Eigen::Vector3d(1, 1, 1), 1.0).as_matrix();
  CHECK_NOTHROW(rotkit::Rotationd::from_matrix(r));
  Eigen::Matrix3d off = r;
  off(0, 1) += 1e-10;
  CHECK_NOTHROW(rotkit::Rotationd::from_matrix(off));
  off(0, 1) += 1e-6;  // a matrix printed with 6 digits: not a rotation in double
  CHECK_THROWS_WITH(rotkit::Rotationd::from_matrix(off), Catch::Contains("not a rotation") && Catch::Contains("orthonormalize"));
  // ... but within float's tolerance
  CHECK_NOTHROW(rotkit::Rotationf::from_matrix(off.cast<float>()));
  CHECK_THROWS_WITH(rotkit::Rotationd::from_matrix(-r), Catch::Contains("det -1"));  // a reflection
  CHECK_THROWS_AS(rotkit::Rotationd::from_matrix(2 * r), rotkit::invalid_input);
  CHECK_THROWS_AS(rotkit::Rotationd::from_matrix(Eigen::Matrix3d::Zero()), rotkit::invalid_input);
  Eigen::Matrix3d nan = r;
  nan(2, 2) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(rotkit::Rotationd::from_matrix(nan), Catch::Contains("must be finite"));
  // A symmetric perturbation that Shepperd's formula alone would not see.
  Eigen::Matrix3d sym = Eigen::Matrix3d::Identity();
  sym(1, 1) = 1.1;
  sym(2, 2) = 0.9;
  CHECK_THROWS_AS(rotkit::Rotationd::from_matrix(sym), rotkit::invalid_input);
}

TEST_CASE("every from_* rejects malformed input with a message", "[rotation][errors]") {
  using R = rotkit::Rotationd;
  const double inf = std::numeric_limits<double>::infinity(), nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(R::from_quaternion(0, 0, 0, 0), Catch::Contains("zero quaternion"));
  CHECK_THROWS_WITH(R::from_quaternion(1, nan, 0, 0), Catch::Contains("finite"));
  CHECK_THROWS_AS(R::from_quaternion(inf, 0, 0, 0), rotkit::invalid_input);
  CHECK_THROWS_WITH(R::from_axis_angle(Eigen::Vector3d::Zero(), 1.0), Catch::Contains("zero vector"));
  CHECK_THROWS_WITH(R::from_axis_angle(Eigen::Vector3d::UnitX(), inf), Catch::Contains("angle must be finite"));
  CHECK_THROWS_AS(R::from_axis_angle(Eigen::Vector3d(nan, 0, 1), 1.0), rotkit::invalid_input);
  CHECK_THROWS_AS(R::from_rotation_vector(Eigen::Vector3d(0, inf, 0)), rotkit::invalid_input);
  CHECK_THROWS_AS(R::from_rodrigues(Eigen::Vector3d(0, nan, 0)), rotkit::invalid_input);
  CHECK_THROWS_AS(R::from_cayley(Eigen::Vector3d(inf, 0, 0)), rotkit::invalid_input);
  CHECK_THROWS_AS(R::from_euler("xyz", Eigen::Vector3d(0, nan, 0)), rotkit::invalid_input);
  CHECK_THROWS_AS(R::from_euler("xyq", Eigen::Vector3d::Zero()), rotkit::invalid_input);
}

TEMPLATE_TEST_CASE("from_rotation_vector rejects every non-finite vector, however its norm comes out", "[rotation][errors]",
                   float, double) {
  using R = rotkit::Rotation<TestType>;
  using V = rotkit::Vector3<TestType>;
  const TestType inf = std::numeric_limits<TestType>::infinity(), nan = std::numeric_limits<TestType>::quiet_NaN();
  const TestType huge = std::numeric_limits<TestType>::max() / 2;
  // (0, NaN, 0): a norm that ignores the NaN is 0, and cos 0 = 1 looks
  // valid (found by fuzz_rotation in float)
  for (const V& v : {V(0, nan, 0), V(nan, 0, 0), V(0, 0, nan), V(0, inf, 0), V(-inf, 0, 0), V(huge, nan, 0),
                     V(huge, huge, inf), V(nan, nan, nan), V(TestType(1e-30), nan, 0)}) {
    CHECK_THROWS_WITH(R::from_rotation_vector(v), Catch::Contains("rotation vector must be finite"));
  }
  // finite ones whose |v|² overflows are rotations
  for (const V& v : {V(huge, huge, 0), V(huge, -huge, huge), V(huge, 0, 0)}) {
    CHECK(R::from_rotation_vector(v).quaternion().coeffs().allFinite());
  }
}

TEST_CASE("Rodrigues and Cayley vectors of a 180 degree rotation throw", "[rotation][errors]") {
  const auto half_turn = rotkit::Rotationd::from_quaternion(0, 0.6, 0.8, 0);
  CHECK_THROWS_WITH(half_turn.as_rodrigues(), Catch::Contains("180°"));
  CHECK_THROWS_WITH(half_turn.as_cayley(), Catch::Contains("180°"));
  // The double nearest π is not π: the rotation is 1.2e-16 short of a half
  // turn, and its vectors are huge but finite.
  const auto almost = rotkit::Rotationd::from_axis_angle(Eigen::Vector3d::UnitZ(), rotkit::kPi);
  CHECK(almost.as_cayley().allFinite());
  const auto subnormal_w = rotkit::Rotationd::from_quaternion(1e-320, 0, 1, 0);
  CHECK_THROWS_WITH(subnormal_w.as_cayley(), Catch::Contains("too close to 180°"));
}

TEST_CASE("hostile magnitudes: Euler angles of 1e6 rad, subnormal and huge axes", "[rotation][edge]") {
  using R = rotkit::Rotationd;
  const double pi = rotkit::kPi;
  const auto off_orthonormal = [](const R& r) {
    const Eigen::Matrix3d m = r.as_matrix();
    return (m.transpose() * m - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  };
  // Euler angles of 1e6 rad are the angles modulo 2π (1e6 is exact, so is
  // the reduction inside sin and cos); the round trip returns the reduced ones.
  const Eigen::Vector3d huge(1e6, -1e6, 2e6);
  Eigen::Vector3d reduced;
  for (int k = 0; k < 3; ++k) reduced(k) = std::remainder(huge(k), 2 * pi);
  for (const char* seq : {"ZYX", "xyz", "ZXZ"}) {
    const R r = R::from_euler(seq, huge);
    CHECK_THAT(r, IsRotationNear(R::from_euler(seq, reduced), 1e-9));
    CHECK_THAT(R::from_euler(seq, r.as_euler(seq)), IsRotationNear(r, 1e-14));
  }
  // Fuzz finding (fuzz_rotation, corpus regression-subnormal-axis): an axis
  // of subnormal components came out 3.5e-9 off unit length, because
  // Eigen's stableNorm scales by the reciprocal of the largest component,
  // which overflows. Scaling by the component itself is exact enough.
  const R sub = R::from_axis_angle(Eigen::Vector3d(5.80557015e-316, 1.7484707e-317, 0), 2.817009053697094e+209);
  CHECK(off_orthonormal(sub) <= 1e-15);
  CHECK_THAT(R::from_axis_angle(Eigen::Vector3d(4e-320, 3e-320, 0), 1.0),
             IsRotationNear(R::from_axis_angle(Eigen::Vector3d(0.8, 0.6, 0), 1.0), 1e-12));
  CHECK_THAT(R::from_axis_angle(Eigen::Vector3d(1e308, -1e308, 0), 0.5),
             IsRotationNear(R::from_axis_angle(Eigen::Vector3d(1, -1, 0), 0.5), 1e-15));
  CHECK(R::from_rotation_vector(Eigen::Vector3d(1e308, 1e308, 1e308)).as_matrix().allFinite());
  // Fuzz finding (fuzz_rotation, corpus regression-rotation-vector-overflow):
  // |v| beyond the largest double made the angle inf and the rotation NaN.
  // rotkit uses h = v/2, whose norm is finite. At such magnitudes one ulp of
  // the angle is ~1e292 rad, so the angle carries no information; what is
  // defined is a valid rotation about v's direction.
  for (const Eigen::Vector3d& v : {Eigen::Vector3d(7.7e-308, -8.7076446995867195e307, -1.646645567573389e308),
                                   Eigen::Vector3d(1.7e308, 1.7e308, -1.7e308)}) {
    const R r = R::from_rotation_vector(v);
    CHECK(off_orthonormal(r) <= 1e-15);
    const Eigen::Vector3d direction = (0.5 * v).normalized();
    CHECK(r.as_axis_angle().axis.cross(direction).norm() <= 1e-15);
  }
  CHECK_THAT(R::from_rotation_vector(Eigen::Vector3d(4e-320, 0, 0)).angle(), Catch::Matchers::WithinRel(4e-320, 1e-3));
}
