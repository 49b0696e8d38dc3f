// Estimators (paper sec. 3): orthonormalisation, means with dispersions,
// rotation from directions with covariances (checked by Monte Carlo), the
// shortest arc and absolute orientation; minimal, over-determined, noisy,
// degenerate and outlier-laden input.

#include <rotkit/constants.hpp>
#include <rotkit/estimators.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "support/catch.hpp"
#include "support/draws.hpp"
#include "support/matchers.hpp"
#include "support/reference.hpp"

using namespace rotkit_test;
using rotkit::AlignMethod;
using rotkit::Rotation;

namespace {

using rotkit::kDegree;

template <typename S>
Rotation<S> random_rotation(std::mt19937_64& rng) {
  const Vec4L q = random_quaternion_ld(rng);
  return Rotation<S>::from_quaternion(S(q(0)), S(q(1)), S(q(2)), S(q(3)));
}

/// exp of an isotropic Gaussian rotation vector with `sigma_axis` per axis.
template <typename S>
Rotation<S> random_small(std::mt19937_64& rng, double sigma_axis) {
  std::normal_distribution<double> g(0, sigma_axis);
  return Rotation<S>::from_rotation_vector(rotkit_test::draw<3, S>(g, rng));
}

template <typename S>
rotkit::Matrix3X<S> random_directions(std::mt19937_64& rng, int n) {
  std::normal_distribution<double> g;
  rotkit::Matrix3X<S> x(3, n);
  for (int i = 0; i < n; ++i) x.col(i) = rotkit_test::draw<3, S>(g, rng).normalized();
  return x;
}

/// N(R x_i + noise), isotropic noise of `sigma` per component.
template <typename S>
rotkit::Matrix3X<S> rotate_noisy(std::mt19937_64& rng, const Rotation<S>& r, const rotkit::Matrix3X<S>& x,
                                 double sigma) {
  std::normal_distribution<double> g(0, sigma);
  rotkit::Matrix3X<S> y(3, x.cols());
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    y.col(i) = (r * Eigen::Matrix<S, 3, 1>(x.col(i)) + rotkit_test::draw<3, S>(g, rng)).normalized();
  }
  return y;
}

/// δ with a = exp([δ]×) b.
template <typename S>
Eigen::Matrix<S, 3, 1> left_error(const Rotation<S>& a, const Rotation<S>& b) {
  return (a * b.inverse()).as_rotation_vector();
}

template <typename S>
double nees(const Rotation<S>& truth, const Rotation<S>& estimate, const Eigen::Matrix<S, 3, 3>& cov) {
  const Eigen::Vector3d d = left_error(truth, estimate).template cast<double>();
  return d.dot(cov.template cast<double>().ldlt().solve(d));
}

/// |R a − b̂| with the action of R's quaternion evaluated in long double, so
/// that the rounding of a double-precision R a does not blur how exact R is.
template <typename S>
double exact_miss(const Rotation<S>& r, const Eigen::Matrix<S, 3, 1>& a, const Eigen::Matrix<S, 3, 1>& b) {
  const Eigen::Quaternion<S>& q = r.quaternion();
  const LD w = LD(q.w());
  const Vec3L u(LD(q.x()), LD(q.y()), LD(q.z()));
  const Vec3L v = a.template cast<LD>();
  const Vec3L t = 2 * u.cross(v);
  const Vec3L ra = (v + w * t + u.cross(t)) / (w * w + u.squaredNorm());
  const Vec3L bl = b.template cast<LD>();
  return double((ra - bl / bl.norm()).norm());
}

const AlignMethod kMethods[] = {AlignMethod::svd, AlignMethod::quaternion, AlignMethod::cayley};
const char* name(AlignMethod m) {
  return m == AlignMethod::svd ? "svd" : m == AlignMethod::quaternion ? "quaternion" : "cayley";
}

}  // namespace

// ---------------------------------------------------------------------------
// orthonormalize
// ---------------------------------------------------------------------------

TEMPLATE_TEST_CASE("orthonormalize returns the closest rotation, never a reflection", "[estimators][orthonormalize]",
                   double, float) {
  using S = TestType;
  using M = Eigen::Matrix<S, 3, 3>;
  const double eps = double(std::numeric_limits<S>::epsilon());
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 0.05);
  for (int n = 0; n < 500; ++n) {
    const Rotation<S> r = random_rotation<S>(rng);
    CHECK_THAT(rotkit::orthonormalize<S>(r.as_matrix()), IsRotationNear(r, 16 * eps));
    M a = r.as_matrix();
    for (int k = 0; k < 9; ++k) a(k) += S(g(rng));
    const Rotation<S> best = rotkit::orthonormalize<S>(a);
    CHECK_THAT(double(best.as_matrix().determinant()), Catch::Matchers::WithinAbs(1.0, 16 * eps));
    // no nearby rotation is closer to A
    const double d = double((best.as_matrix() - a).norm());
    for (int k = 0; k < 20; ++k) {
      const Rotation<S> other = random_small<S>(rng, 0.01) * best;
      CHECK(double((other.as_matrix() - a).norm()) >= d - 8 * eps);
    }
    // the reflection −R: det(A) < 0 still gives a proper rotation
    const M reflected = -r.as_matrix() + M::Identity() * S(0.01);
    CHECK(rotkit::orthonormalize<S>(reflected).as_matrix().determinant() > S(0));
  }
}

TEST_CASE("orthonormalize rejects non-finite and rank < 2 matrices", "[estimators][orthonormalize][errors]") {
  Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
  a(1, 1) = std::nan("");
  CHECK_THROWS_WITH(rotkit::orthonormalize<double>(a), Catch::Contains("finite"));
  CHECK_THROWS_WITH(rotkit::orthonormalize<double>(Eigen::Matrix3d::Zero()), Catch::Contains("rank < 2"));
  const Eigen::Vector3d v(1, 2, 3);
  CHECK_THROWS_WITH(rotkit::orthonormalize<double>(v * v.transpose()), Catch::Contains("not unique"));
  // rank 2 is fine: the determinant fixes the third axis
  Eigen::Matrix3d rank2 = Eigen::Matrix3d::Identity();
  rank2(2, 2) = 0;
  CHECK_THAT(rotkit::orthonormalize<double>(rank2), IsRotationNear(rotkit::Rotationd::identity(), 1e-15));
}

// ---------------------------------------------------------------------------
// means
// ---------------------------------------------------------------------------

TEMPLATE_TEST_CASE("the means of identical rotations are that rotation, with zero dispersion", "[estimators][means]",
                   double, float) {
  using S = TestType;
  const double eps = double(std::numeric_limits<S>::epsilon());
  std::mt19937_64 rng(4);
  for (int n = 0; n < 50; ++n) {
    const Rotation<S> r = random_rotation<S>(rng);
    const std::vector<Rotation<S>> rs(7, r);
    // The chordal and quaternion means take σ from 1 − (a sum of squares
    // near 1), a difference of order ε whose square root is of order √ε
    // (measured: at most 5.7 √ε over 2000 rotations, float and double); the
    // geodesic mean and the L1 median from angles, of order ε (measured:
    // at most 6 ε).
    for (const auto& m : {rotkit::mean_chordal(rs), rotkit::mean_quaternion(rs)}) {
      CHECK_THAT(m.mean, IsRotationNear(r, 64 * eps));
      CHECK(double(m.sigma_angle) <= 8 * std::sqrt(eps));
    }
    for (const auto& m : {rotkit::mean_geodesic(rs), rotkit::median_l1(rs)}) {
      CHECK_THAT(m.mean, IsRotationNear(r, 64 * eps));
      CHECK(double(m.sigma_angle) <= 16 * eps);
    }
  }
}

TEST_CASE("the chordal mean is N(sum R_i), blind to quaternion signs", "[estimators][means]") {
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    const auto center = random_rotation<double>(rng);
    std::vector<rotkit::Rotationd> rs, flipped;
    Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
    for (int i = 0; i < 12; ++i) {
      const auto r = random_small<double>(rng, 0.3) * center;
      rs.push_back(r);
      const auto q = r.as_quaternion();
      flipped.push_back(i % 2 ? rotkit::Rotationd::from_quaternion(-q.w(), -q.x(), -q.y(), -q.z()) : r);
      sum += r.as_matrix();
    }
    const auto m = rotkit::mean_chordal(rs);
    CHECK_THAT(m.mean, IsRotationNear(rotkit::orthonormalize<double>(sum), 1e-13));
    CHECK_THAT(rotkit::mean_chordal(flipped).mean, IsRotationNear(m.mean, 1e-13));
    CHECK_THAT(rotkit::mean_quaternion(flipped).mean, IsRotationNear(rotkit::mean_quaternion(rs).mean, 1e-13));
  }
}

TEST_CASE("the quaternion sum of 3.2.2 approximates the chordal mean to third order in the spread",
          "[estimators][means]") {
  std::mt19937_64 rng(55);
  double previous = 1;
  for (double spread : {0.1, 0.01}) {  // rad per axis
    double worst = 0;
    for (int trial = 0; trial < 200; ++trial) {
      const auto center = random_rotation<double>(rng);
      std::vector<rotkit::Rotationd> rs;
      for (int i = 0; i < 12; ++i) rs.push_back(random_small<double>(rng, spread) * center);
      worst = std::max(worst, rotkit::mean_quaternion(rs).mean.angle_to(rotkit::mean_chordal(rs).mean));
    }
    CAPTURE(spread, worst);
    CHECK(worst < spread * spread * spread);  // measured 5.9e-4 at 0.1, 5e-7 at 0.01
    CHECK(worst < previous / 500);
    previous = worst;
  }
}

TEST_CASE("weights act, and a zero weight removes an observation", "[estimators][means]") {
  std::mt19937_64 rng(6);
  const auto a = random_rotation<double>(rng);
  std::vector<rotkit::Rotationd> rs = {a, a, a, random_rotation<double>(rng)};
  rotkit::VectorX<double> w(4);
  w << 1, 2, 3, 0;
  CHECK_THAT(rotkit::mean_chordal(rs, w).mean, IsRotationNear(a, 1e-14));
  CHECK_THAT(rotkit::mean_quaternion(rs, w).mean, IsRotationNear(a, 1e-14));
  CHECK_THAT(rotkit::mean_geodesic(rs, w).mean, IsRotationNear(a, 1e-14));
  CHECK_THAT(rotkit::median_l1(rs, w).mean, IsRotationNear(a, 1e-14));
  // weights pull the mean: two rotations about one axis, weights 1 and 3
  const auto r1 = rotkit::Rotationd::from_axis_angle(Eigen::Vector3d::UnitZ(), 0.0);
  const auto r2 = rotkit::Rotationd::from_axis_angle(Eigen::Vector3d::UnitZ(), 0.4);
  rotkit::VectorX<double> w2(2);
  w2 << 1, 3;
  CHECK_THAT(rotkit::mean_geodesic<double>({r1, r2}, w2).mean,
             IsRotationNear(rotkit::Rotationd::from_axis_angle(Eigen::Vector3d::UnitZ(), 0.3), 1e-14));
}

TEST_CASE("mean_quaternion's sigma is unbiased for small noise (erratum 3)", "[estimators][means][statistics]") {
  // 3000 trials of I = 5, 10, 20 rotations with 1° per axis: E σ̂² equals the
  // true mean squared total angle 3 σ_axis² within 5 %; the paper's I − 3
  // would be (I−1)/(I−3) too large (2.0 at I = 5).
  const double sigma_axis = 1 * kDegree;
  std::mt19937_64 rng(7);
  for (int count : {5, 10, 20}) {
    CAPTURE(count);
    double sum_q = 0, sum_c = 0, sum_g = 0;
    const int trials = 3000;
    for (int t = 0; t < trials; ++t) {
      const auto center = random_rotation<double>(rng);
      std::vector<rotkit::Rotationd> rs;
      for (int i = 0; i < count; ++i) rs.push_back(center * random_small<double>(rng, sigma_axis));
      const double sq = rotkit::mean_quaternion(rs).sigma_angle;
      const double sc = rotkit::mean_chordal(rs).sigma_angle;
      const double sg = rotkit::mean_geodesic(rs).sigma_angle;
      sum_q += sq * sq;
      sum_c += sc * sc;
      sum_g += sg * sg;
    }
    const double truth = 3 * sigma_axis * sigma_axis;
    CHECK_THAT(sum_q / trials / truth, Catch::Matchers::WithinAbs(1.0, 0.05));
    CHECK_THAT(sum_c / trials / truth, Catch::Matchers::WithinAbs(1.0, 0.05));
    CHECK_THAT(sum_g / trials / truth, Catch::Matchers::WithinAbs(1.0, 0.05));
  }
}

TEST_CASE("the geodesic mean zeroes the mean log, and beats the chordal mean on its own cost",
          "[estimators][means]") {
  std::mt19937_64 rng(8);
  for (int trial = 0; trial < 100; ++trial) {
    const auto center = random_rotation<double>(rng);
    std::vector<rotkit::Rotationd> rs;
    for (int i = 0; i < 15; ++i) rs.push_back(center * random_small<double>(rng, 0.5));
    const auto m = rotkit::mean_geodesic(rs).mean;
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    double cost_g = 0, cost_c = 0;
    const auto c = rotkit::mean_chordal(rs).mean;
    for (const auto& r : rs) {
      g += (m.inverse() * r).as_rotation_vector();
      cost_g += std::pow(m.angle_to(r), 2);
      cost_c += std::pow(c.angle_to(r), 2);
    }
    CHECK(g.norm() < 1e-12);
    CHECK(cost_g <= cost_c + 1e-14);
  }
}

TEST_CASE("median_l1 resists 30 % outliers where the means do not", "[estimators][means][robust]") {
  std::mt19937_64 rng(9);
  double worst_median = 0, mean_chordal_error = 0;
  const int trials = 100;
  for (int trial = 0; trial < trials; ++trial) {
    const auto center = random_rotation<double>(rng);
    std::vector<rotkit::Rotationd> rs;
    for (int i = 0; i < 14; ++i) rs.push_back(center * random_small<double>(rng, 1 * kDegree));
    for (int i = 0; i < 6; ++i) rs.push_back(center * random_small<double>(rng, 40 * kDegree));  // outliers
    worst_median = std::max(worst_median, rotkit::median_l1(rs).mean.angle_to(center));
    mean_chordal_error += rotkit::mean_chordal(rs).mean.angle_to(center) / trials;
  }
  INFO("worst median error " << worst_median / kDegree << " deg, mean chordal error " << mean_chordal_error / kDegree);
  CHECK(worst_median < 2 * kDegree);
  CHECK(mean_chordal_error > 3 * worst_median / 2);
}

TEST_CASE("means reject empty input and bad weights; one rotation has no dispersion", "[estimators][means][errors]") {
  const std::vector<rotkit::Rotationd> none;
  CHECK_THROWS_WITH(rotkit::mean_chordal(none), Catch::Contains("no rotations"));
  CHECK_THROWS_AS(rotkit::mean_quaternion(none), rotkit::invalid_input);
  CHECK_THROWS_AS(rotkit::mean_geodesic(none), rotkit::invalid_input);
  CHECK_THROWS_AS(rotkit::median_l1(none), rotkit::invalid_input);
  const std::vector<rotkit::Rotationd> two(2, rotkit::Rotationd::identity());
  rotkit::VectorX<double> w(3);
  w << 1, 1, 1;
  CHECK_THROWS_WITH(rotkit::mean_chordal(two, w), Catch::Contains("3 weights for 2"));
  w.resize(2);
  w << 1, -1;
  CHECK_THROWS_WITH(rotkit::mean_quaternion(two, w), Catch::Contains("non-negative"));
  w << 0, 0;
  CHECK_THROWS_WITH(rotkit::mean_geodesic(two, w), Catch::Contains("sum to zero"));
  w << 1, std::nan("");
  CHECK_THROWS_AS(rotkit::median_l1(two, w), rotkit::invalid_input);
  const auto one = rotkit::mean_chordal(std::vector<rotkit::Rotationd>(1, rotkit::Rotationd::identity()));
  CHECK(one.mean.angle() == 0.0);
  CHECK(std::isnan(one.sigma_angle));
  // four half turns about the axes spread evenly: no unique chordal mean
  const std::vector<rotkit::Rotationd> spread = {
      rotkit::Rotationd::identity(), rotkit::Rotationd::from_quaternion(0, 1, 0, 0),
      rotkit::Rotationd::from_quaternion(0, 0, 1, 0), rotkit::Rotationd::from_quaternion(0, 0, 0, 1)};
  CHECK_THROWS_WITH(rotkit::mean_chordal(spread), Catch::Contains("no unique mean"));
}

// ---------------------------------------------------------------------------
// align_directions
// ---------------------------------------------------------------------------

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

TEST_CASE("the paper's one-step Cayley solution is biased; re-linearised it is the optimum (erratum 4)",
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

TEMPLATE_TEST_CASE("align_points recovers a similarity and a rigid motion", "[estimators][points]", double, float) {
  using S = TestType;
  const double tol = std::is_same<S, double>::value ? 1e-12 : 5e-5;
  std::mt19937_64 rng(19);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 200; ++trial) {
    const auto r = random_rotation<S>(rng);
    const Eigen::Matrix<S, 3, 1> t = rotkit_test::draw<3, S>(g, rng);
    const S s = S(0.5 + (trial % 7));
    const int n = 3 + trial % 10;
    rotkit::Matrix3X<S> x(3, n), y(3, n);
    for (int i = 0; i < n; ++i) {
      x.col(i) = rotkit_test::draw<3, S>(g, rng);
      y.col(i) = s * (r * Eigen::Matrix<S, 3, 1>(x.col(i))) + t;
    }
    const auto a = rotkit::align_points<S>(x, y);
    CHECK_THAT(a.rotation, IsRotationNear(r, tol));
    CHECK(std::abs(double(a.scale - s)) < tol * double(s));
    CHECK(double((a.translation - t).norm()) < tol * 10 * double(s));
    rotkit::Matrix3X<S> rigid(3, n);
    for (int i = 0; i < n; ++i) rigid.col(i) = r * Eigen::Matrix<S, 3, 1>(x.col(i)) + t;
    const auto b = rotkit::align_points<S>(x, rigid, {}, false);
    CHECK_THAT(b.rotation, IsRotationNear(r, tol));
    CHECK(b.scale == S(1));
    CHECK(b.covariance.row(6).isZero());
  }
}

TEST_CASE("align_points covariance is consistent (NEES of the 7 parameters ~ 7)", "[estimators][points][statistics]") {
  std::mt19937_64 rng(20);
  std::normal_distribution<double> g, noise(0, 0.01);
  double sum = 0;
  const int trials = 1000;
  for (int trial = 0; trial < trials; ++trial) {
    const auto r = random_rotation<double>(rng);
    const Eigen::Vector3d t = rotkit_test::draw<3>(g, rng);
    const double s = 2;
    rotkit::Matrix3X<double> x(3, 30), y(3, 30);
    for (int i = 0; i < 30; ++i) {
      x.col(i) = rotkit_test::draw<3>(g, rng);
      y.col(i) = s * (r * Eigen::Vector3d(x.col(i))) + t + rotkit_test::draw<3>(noise, rng);
    }
    const auto a = rotkit::align_points<double>(x, y);
    Eigen::Matrix<double, 7, 1> e;  // estimate minus truth: R̂ = exp([δ]×) R
    e << left_error(a.rotation, r), a.translation - t, a.scale - s;
    sum += e.dot(a.covariance.ldlt().solve(e));
  }
  // 83 degrees of freedom in the variance factor: E = 7 · 83/81 = 7.17
  CHECK_THAT(sum / trials, Catch::Matchers::WithinAbs(7.17, 0.5));
}

TEST_CASE("align_points in any units: coordinates of 1e-200 and 1e-50, weights of 1e300", "[estimators][points][edge]") {
  // Fuzz finding (fuzz_estimators): sums of squares of coordinates near
  // 1e184 overflowed and the covariance came back NaN beside a valid
  // rotation; here |x|² underflows, which used to read as coincident
  // points. The data are now scaled to unit size first.
  std::mt19937_64 rng(23);
  std::normal_distribution<double> g;
  const auto r = random_rotation<double>(rng);
  const double s = 1e150;
  const Eigen::Vector3d t = 1e-50 * Eigen::Vector3d(1, 2, 3);
  rotkit::Matrix3X<double> x(3, 8), y(3, 8);
  for (int i = 0; i < 8; ++i) {
    x.col(i) = 1e-200 * rotkit_test::draw<3>(g, rng);
    y.col(i) = s * (r * Eigen::Vector3d(x.col(i))) + t;
  }
  const auto a = rotkit::align_points<double>(x, y, Eigen::VectorXd::Constant(8, 1e300));
  CHECK_THAT(a.rotation, IsRotationNear(r, 1e-12));
  CHECK(std::abs(a.scale / s - 1) < 1e-12);
  CHECK((a.translation - t).norm() < 1e-12 * t.norm());
  CHECK(a.covariance.allFinite());
  CHECK(std::isfinite(a.rms));
  // The same rotation from the same points in metres and in nanometres.
  rotkit::Matrix3X<double> xm(3, 8), ym(3, 8);
  for (int i = 0; i < 8; ++i) {
    xm.col(i) = rotkit_test::draw<3>(g, rng);
    ym.col(i) = r * Eigen::Vector3d(xm.col(i)) + rotkit_test::draw<3>(g, rng) * 1e-3;
  }
  const auto m = rotkit::align_points<double>(xm, ym, {}, false);
  const auto nm = rotkit::align_points<double>(1e9 * xm, 1e9 * ym, {}, false);
  CHECK(m.rotation.angle_to(nm.rotation) < 1e-13);
  CHECK_THAT(nm.rms, Catch::Matchers::WithinRel(1e9 * m.rms, 1e-9));
  CHECK_THAT(nm.covariance(0, 0), Catch::Matchers::WithinRel(m.covariance(0, 0), 1e-9));
  CHECK_THAT(nm.covariance(3, 3), Catch::Matchers::WithinRel(1e18 * m.covariance(3, 3), 1e-9));
  // A scale beyond the range of double is an error, not an inf.
  CHECK_THROWS_WITH(rotkit::align_points<double>(1e-300 * xm, 1e300 * ym), Catch::Contains("floating-point range"));
  // Weights whose sum overflows.
  CHECK_THROWS_WITH(rotkit::align_points<double>(xm, ym, Eigen::VectorXd::Constant(8, 1e308)),
                    Catch::Contains("overflows"));
}

TEST_CASE("align_points rejects collinear and too few points", "[estimators][points][errors]") {
  rotkit::Matrix3X<double> x(3, 4);
  x << 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3;
  CHECK_THROWS_WITH(rotkit::align_points<double>(x, x), Catch::Contains("collinear"));
  CHECK_THROWS_WITH(rotkit::align_points<double>(rotkit::Matrix3X<double>(x.leftCols(2)), rotkit::Matrix3X<double>(x.leftCols(2))),
                    Catch::Contains("at least three"));
  rotkit::Matrix3X<double> bad = rotkit::Matrix3X<double>::Random(3, 5);
  bad(0, 0) = std::nan("");
  CHECK_THROWS_AS(rotkit::align_points<double>(bad, bad), rotkit::invalid_input);
}
