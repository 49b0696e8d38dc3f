// Means of rotations (paper 3.2) with their dispersions: chordal, quaternion,
// geodesic, the L1 median; weights, outliers, bad input.

#include <rotkit/constants.hpp>
#include <rotkit/means.hpp>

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

TEST_CASE("means reject empty input and bad weights, one rotation has no dispersion", "[estimators][means][errors]") {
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

TEST_CASE("a mean keeps its total weight, and its covariance is sigma^2 / (3 sum w) I", "[estimators][means]") {
  std::mt19937_64 rng(515);
  const Rotation<double> centre = random_rotation<double>(rng);
  std::vector<Rotation<double>> rs;
  for (int i = 0; i < 40; ++i) rs.push_back(random_small<double>(rng, 0.02) * centre);
  Eigen::VectorXd w = Eigen::VectorXd::LinSpaced(40, 0.5, 2.0);
  for (const auto& m : {rotkit::mean_chordal(rs), rotkit::mean_quaternion(rs), rotkit::mean_geodesic(rs),
                        rotkit::median_l1(rs)}) {
    CHECK(m.total_weight == 40);
    CHECK_THAT(m.covariance()(1, 1), Catch::Matchers::WithinRel(m.sigma_angle * m.sigma_angle / 120, 1e-12));
    CHECK(m.covariance()(0, 1) == 0);
  }
  for (const auto& m : {rotkit::mean_chordal(rs, w), rotkit::mean_quaternion(rs, w), rotkit::mean_geodesic(rs, w),
                        rotkit::median_l1(rs, w)}) {
    CHECK_THAT(m.total_weight, Catch::Matchers::WithinRel(w.sum(), 1e-14));
    CHECK_THAT(m.covariance()(2, 2), Catch::Matchers::WithinRel(m.sigma_angle * m.sigma_angle / (3 * w.sum()), 1e-12));
  }
}
