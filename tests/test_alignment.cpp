// Rotation from directions (paper 3.3: SVD, quaternion, Cayley) with covariances
// checked by Monte Carlo, and the shortest arc; degenerate and malformed input.

#include <rotkit/constants.hpp>
#include <rotkit/alignment.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "support/catch.hpp"
#include "synthetic/draws.hpp"
#include "support/estimation.hpp"
#include "support/matchers.hpp"
#include "support/reference.hpp"

using namespace rotkit_test;
using namespace rotkit_synthetic;
using namespace rotkit_test::estimation;
using rotkit::AlignMethod;
using rotkit::kDegree;
using rotkit::Rotation;

TEMPLATE_TEST_CASE("all three methods recover a noise-free rotation and agree to 1e-12", "[estimators][align]",
                   double, float) {
  using S = TestType;
  const double tol = std::is_same<S, double>::value ? 1e-12 : 2e-5;
  std::mt19937_64 rng(10);
  for (int trial = 0; trial < 300; ++trial) {
    const Rotation<S> r = random_rotation<S>(rng);
    const int n = 2 + trial % 20;  // from the minimal two directions up
    const auto x = random_directions<S>(rng, n);
    const auto y = rotate_noisy<S>(rng, r, x, 0.0);
    for (AlignMethod m : kMethods) {
      CAPTURE(name(m), n);
      const auto a = rotkit::align_directions<S>(x, y, {}, m);
      CHECK_THAT(a.rotation, IsRotationNear(r, tol));
      CHECK(double(a.rms) < tol);
    }
  }
}

TEST_CASE("a relative rotation of 180 degrees: svd and quaternion, and cayley through its fallback",
          "[estimators][align]") {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d axis = random_directions<double>(rng, 1).col(0);
    const auto half = rotkit::Rotationd::from_quaternion(0, axis.x(), axis.y(), axis.z());
    const auto x = random_directions<double>(rng, 6);
    const auto y = rotate_noisy<double>(rng, half, x, 0.0);
    for (AlignMethod m : kMethods) {
      CAPTURE(name(m));
      CHECK_THAT(rotkit::align_directions<double>(x, y, {}, m).rotation, IsRotationNear(half, 1e-12));
    }
  }
}

TEST_CASE("directions are normalised and weights act", "[estimators][align]") {
  std::mt19937_64 rng(12);
  const auto r = random_rotation<double>(rng);
  const auto x = random_directions<double>(rng, 8);
  auto y = rotate_noisy<double>(rng, r, x, 0.0);
  rotkit::Matrix3X<double> xs = x;
  for (int i = 0; i < 8; ++i) xs.col(i) *= 1 + i;  // lengths are not weights
  CHECK_THAT(rotkit::align_directions<double>(xs, y).rotation, IsRotationNear(r, 1e-13));
  y.col(0) = -y.col(0);  // one gross outlier, weight 0
  rotkit::VectorX<double> w = rotkit::VectorX<double>::Ones(8);
  w(0) = 0;
  for (AlignMethod m : kMethods) CHECK_THAT(rotkit::align_directions<double>(x, y, w, m).rotation, IsRotationNear(r, 1e-12));
  // Directions of any finite magnitude: |x|² under- or overflows for these,
  // which were once rejected as if they were zero or infinite.
  for (double scale : {1e-300, 1e-200, 1e200, 1e308}) {
    CAPTURE(scale);
    rotkit::Matrix3X<double> xt = scale * x, yt = y;
    yt.col(3) *= scale;
    CHECK_THAT(rotkit::align_directions<double>(xt, yt).rotation, IsRotationNear(r, 1e-13));
  }
}

TEST_CASE("only the weights' ratios act: weights of 1e-300 and 1e300 give the same answer", "[estimators][align][edge]") {
  // A fuzz finding: weights of 1e-105 underflowed the normal matrix's
  // determinant test and gave an infinite covariance.
  std::mt19937_64 rng(19);
  const auto r = random_rotation<double>(rng);
  const auto x = random_directions<double>(rng, 6);
  const auto y = rotate_noisy<double>(rng, r, x, 1e-3);
  rotkit::VectorX<double> w(6);
  for (int i = 0; i < 6; ++i) w(i) = 1 + 0.25 * i;
  for (AlignMethod m : kMethods) {
    const auto reference = rotkit::align_directions<double>(x, y, w, m);
    for (double scale : {1e-300, 1e-105, 1e250}) {
      CAPTURE(name(m), scale);
      const auto a = rotkit::align_directions<double>(x, y, rotkit::VectorX<double>(scale * w), m);
      CHECK_THAT(a.rotation, IsRotationNear(reference.rotation, 1e-14));
      REQUIRE(a.covariance.allFinite());
      INFO("covariance " << a.covariance.norm() << " vs " << reference.covariance.norm() << ", rms " << a.rms << " vs " << reference.rms);
      // scale * w rounds, and the residual sum of squares comes from a
      // difference (Σw − Σ R∘H), which turns 1e-16 into ~1e-10 here
      CHECK((a.covariance - reference.covariance).norm() <= 1e-8 * reference.covariance.norm());
      CHECK(std::abs(a.rms - reference.rms) <= 1e-8 * reference.rms);
    }
  }
}

TEST_CASE("covariances are consistent: mean NEES ~ 3 over 1000 noisy trials", "[estimators][align][statistics]") {
  // 50 directions, 0.01 per component on y: the estimated variance factor has
  // 97 degrees of freedom, so E[NEES] = 3 · 97/95 = 3.06.
  const std::uint64_t seed = 13;
  CAPTURE(seed);
  std::mt19937_64 rng(seed);
  for (AlignMethod m : kMethods) {
    CAPTURE(name(m));
    double sum = 0, sum_rms = 0;
    const int trials = 1000;
    for (int t = 0; t < trials; ++t) {
      const auto r = random_rotation<double>(rng);
      const auto x = random_directions<double>(rng, 50);
      const auto y = rotate_noisy<double>(rng, r, x, 0.01);
      const auto a = rotkit::align_directions<double>(x, y, {}, m);
      sum += nees(r, a.rotation, a.covariance);
      sum_rms += a.rms;
    }
    CHECK_THAT(sum / trials, Catch::Matchers::WithinAbs(3.0, 0.3));
    // each residual has two components of 0.01 across the direction
    CHECK_THAT(sum_rms / trials, Catch::Matchers::WithinAbs(0.01 * std::sqrt(2.0), 0.0015));
  }
}

TEST_CASE("the error grows with the noise", "[estimators][align][statistics]") {
  std::mt19937_64 rng(14);
  double previous = 0;
  for (double sigma : {1e-5, 1e-4, 1e-3, 1e-2}) {
    double err = 0;
    for (int t = 0; t < 200; ++t) {
      const auto r = random_rotation<double>(rng);
      const auto x = random_directions<double>(rng, 20);
      err += rotkit::align_directions<double>(x, rotate_noisy<double>(rng, r, x, sigma)).rotation.angle_to(r) / 200;
    }
    CHECK(err > 5 * previous);
    CHECK(err < 2 * sigma);
    previous = err;
  }
}

TEST_CASE("the paper's one-step Cayley solution is biased, re-linearised it is the optimum (erratum 4)",
          "[estimators][align][erratum]") {
  // Errors in A: the linear solution's error from the truth has a mean that
  // is not zero (its angle is attenuated), while the least-squares optimum's
  // mean error is zero within its standard error. Over 2000 noisy trials at
  // one rotation, the sum of the squared t statistics of the three mean
  // error components (χ²₃ when unbiased; its 99.9 % quantile is 16.3) is
  // measured 63 for the one-step solution and 3.4 for the optimum.
  std::mt19937_64 rng(15);
  rotkit::AlignOptions one_step;
  one_step.cayley_iterations = 0;
  const int trials = 2000;
  const auto r = rotkit::Rotationd::from_axis_angle(Eigen::Vector3d(1, 2, -1), 80 * kDegree);
  Eigen::Vector3d sum_linear = Eigen::Vector3d::Zero(), sum_best = sum_linear;
  Eigen::Vector3d squares_linear = sum_linear, squares_best = sum_linear;
  double linear_off = 0, iterated_off = 0, attenuation = 0;
  for (int t = 0; t < trials; ++t) {
    const auto x = random_directions<double>(rng, 20);
    const auto y = rotate_noisy<double>(rng, r, x, 0.05);
    const auto best = rotkit::align_directions<double>(x, y, {}, AlignMethod::svd).rotation;
    const auto linear = rotkit::align_directions<double>(x, y, {}, AlignMethod::cayley, one_step).rotation;
    linear_off += linear.angle_to(best);
    iterated_off = std::max(iterated_off, rotkit::align_directions<double>(x, y, {}, AlignMethod::cayley).rotation.angle_to(best));
    attenuation += (linear.angle() - r.angle()) / trials;
    const Eigen::Vector3d e_linear = (r.inverse() * linear).as_rotation_vector();
    const Eigen::Vector3d e_best = (r.inverse() * best).as_rotation_vector();
    sum_linear += e_linear;
    sum_best += e_best;
    squares_linear += e_linear.cwiseAbs2();
    squares_best += e_best.cwiseAbs2();
  }
  auto chi2_of_mean = [&](const Eigen::Vector3d& sum, const Eigen::Vector3d& squares) {
    const Eigen::Vector3d mean = sum / trials;
    const Eigen::Vector3d variance_of_mean = (squares / trials - mean.cwiseAbs2()) / (trials - 1);
    return mean.cwiseAbs2().cwiseQuotient(variance_of_mean).sum();
  };
  const double chi2_linear = chi2_of_mean(sum_linear, squares_linear), chi2_best = chi2_of_mean(sum_best, squares_best);
  INFO("mean distance of the linear solution from the optimum " << linear_off / trials << ", mean angle error "
                                                                 << attenuation << ", chi2 of the mean error: linear "
                                                                 << chi2_linear << ", optimum " << chi2_best);
  CHECK(chi2_linear > 30);
  CHECK(chi2_best < 16.3);
  CHECK(attenuation < 0);  // shrunk towards the identity
  CHECK(linear_off / trials > 1e-4);
  CHECK(iterated_off < 1e-12);
}

TEST_CASE("align_directions rejects degenerate and malformed input", "[estimators][align][errors]") {
  rotkit::Matrix3X<double> x(3, 3), y(3, 3);
  x << 1, 2, -3, 0, 0, 0, 0, 0, 0;  // all along the x axis
  y = x;
  CHECK_THROWS_WITH(rotkit::align_directions<double>(x, y), Catch::Contains("all parallel"));
  CHECK_THROWS_WITH(rotkit::align_directions<double>(rotkit::Matrix3X<double>(x.leftCols(1)), rotkit::Matrix3X<double>(y.leftCols(1))),
                    Catch::Contains("at least two"));
  std::mt19937_64 rng(16);
  const auto good = random_directions<double>(rng, 4);
  CHECK_THROWS_WITH(rotkit::align_directions<double>(good, rotkit::Matrix3X<double>(good.leftCols(3))),
                    Catch::Contains("x has 4 directions and y has 3"));
  auto zero = good;
  zero.col(2).setZero();
  CHECK_THROWS_WITH(rotkit::align_directions<double>(zero, good), Catch::Contains("x column 2"));
  auto nan = good;
  nan(1, 1) = std::nan("");
  CHECK_THROWS_AS(rotkit::align_directions<double>(good, nan), rotkit::invalid_input);
  rotkit::VectorX<double> w(4);
  w << 1, 1, -1, 1;
  CHECK_THROWS_WITH(rotkit::align_directions<double>(good, good, w), Catch::Contains("non-negative"));
  w << 0, 0, 0, 0;
  CHECK_THROWS_WITH(rotkit::align_directions<double>(good, good, w), Catch::Contains("sum to zero"));
}

// ---------------------------------------------------------------------------
// rotation_between
// ---------------------------------------------------------------------------

TEMPLATE_TEST_CASE("rotation_between maps a onto b at every angle, antiparallel included", "[estimators][between]",
                   double, float) {
  using S = TestType;
  using V = Eigen::Matrix<S, 3, 1>;
  const double eps = double(std::numeric_limits<S>::epsilon());
  std::mt19937_64 rng(17);
  double worst = 0;
  for (int t = 0; t < 5000; ++t) {
    const V a = random_directions<S>(rng, 1).col(0);
    const V b = random_directions<S>(rng, 1).col(0);
    const auto r = rotkit::rotation_between<S>(a, b);
    worst = std::max(worst, exact_miss<S>(r, a, b));
    // shortest arc: the angle is the angle between the vectors
    const Eigen::Vector3d ad = a.template cast<double>(), bd = b.template cast<double>();
    CHECK(std::abs(double(r.angle()) - std::atan2(ad.cross(bd).norm(), ad.dot(bd))) < 8 * eps);
  }
  INFO("worst |R a - b| = " << worst << " = " << worst / eps << " eps");
  // issue #3: 1e-15 for double (measured 6.9e-16 here, 7.9e-16 over 2e5 pairs); float alike, 5 ulps
  CHECK(worst <= (std::is_same<S, double>::value ? 1e-15 : 5 * eps));
  // exactly antiparallel, and parallel
  const V a = V(S(1), S(-2), S(0.5)).normalized();
  CHECK(exact_miss<S>(rotkit::rotation_between<S>(a, V(-a)), a, V(-a)) <= 4 * eps);
  CHECK(double(rotkit::rotation_between<S>(a, a).angle()) <= 4 * eps);
  CHECK(exact_miss<S>(rotkit::rotation_between<S>(V(S(3) * a), V(-S(0.5) * a)), a, V(-a)) <= 4 * eps);
  // any finite magnitude: |v| overflows for the largest, |v|² underflows for the smallest
  const V b = V(S(-0.3), S(0.9), S(2)).normalized();
  const S huge = std::numeric_limits<S>::max(), tiny = std::numeric_limits<S>::denorm_min();
  CHECK(exact_miss<S>(rotkit::rotation_between<S>(V(huge, -huge, huge / 2), b), V(V(2, -2, 1) / 3), b) <= 4 * eps);
  CHECK(exact_miss<S>(rotkit::rotation_between<S>(V(S(1e4) * tiny, 0, 0), V(S(-huge), huge, 0)),
                      V::UnitX(), V(V(-1, 1, 0).normalized())) <= 4 * eps);
}

TEST_CASE("rotation_between stays exact near antiparallel, where Eigen's FromTwoVectors has a sqrt(eps) floor",
          "[estimators][between]") {
  std::mt19937_64 rng(18);
  double worst_rotkit = 0, worst_eigen = 0;
  for (int k = 4; k <= 12; ++k) {
    for (int t = 0; t < 200; ++t) {
      const Eigen::Vector3d a = random_directions<double>(rng, 1).col(0);
      const Eigen::Vector3d axis = a.unitOrthogonal();
      const Eigen::Vector3d b =
          rotkit::Rotationd::from_axis_angle(axis, rotkit::kPi - std::pow(10.0, -k)) * a;
      worst_rotkit = std::max(worst_rotkit, exact_miss<double>(rotkit::rotation_between<double>(a, b), a, b));
      const Eigen::Quaterniond qe = Eigen::Quaterniond::FromTwoVectors(a, b);
      worst_eigen = std::max(worst_eigen, exact_miss<double>(rotkit::Rotationd::from_quaternion(qe), a, b));
    }
  }
  INFO("worst |R a - b|: rotkit " << worst_rotkit << ", Eigen " << worst_eigen);
  CHECK(worst_rotkit <= 1e-15);
  CHECK(worst_eigen > 100 * worst_rotkit);
}

TEST_CASE("rotation_between rejects zero and non-finite vectors", "[estimators][between][errors]") {
  CHECK_THROWS_WITH(rotkit::rotation_between<double>(Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()),
                    Catch::Contains("a is the zero vector"));
  CHECK_THROWS_AS(rotkit::rotation_between<double>(Eigen::Vector3d::UnitX(), Eigen::Vector3d(std::nan(""), 0, 0)),
                  rotkit::invalid_input);
}

// ---------------------------------------------------------------------------
// align_points
// ---------------------------------------------------------------------------
