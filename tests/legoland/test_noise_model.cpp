// rotkit::legoland's noise model (noise_model.hpp): the variance of a
// segment's residual r = n·d from the isotropic endpoint σ and from the
// segment's own covariance (Segment::covariance), checked by Monte Carlo.

#include "support/catch.hpp"

#include <rotkit/errors.hpp>
#include <rotkit/legoland/detail/noise_model.hpp>
#include <rotkit/legoland/detail/statistics.hpp>

#include <Eigen/Cholesky>

#include <cmath>
#include <random>
#include <vector>

using namespace rotkit::legoland;

namespace {

const InteriorOrientation kModelIo{Eigen::Vector2d(320, 240), 600};

/// A direction in the segment's interpretation plane (r = 0), not along
/// either endpoint ray.
Eigen::Vector3d direction_in_plane(const Segment& s) {
  const Eigen::Vector3d n = normal(s, kModelIo);
  return n.cross(Eigen::Vector3d(0.3, -0.2, 1)).normalized();
}

RefinementOptions no_floor() {
  RefinementOptions o;
  o.model_sigma_deg = 0;
  o.covariance_scale = 1;
  return o;
}

}  // namespace

TEST_CASE("a segment's own covariance gives the variance of its residual", "[legoland][noise_model]") {
  Segment s{Eigen::Vector2d(100, 200), Eigen::Vector2d(300, 150)};
  Eigen::Matrix2d c;
  c << 0.04, 0.01, 0.01, 0.09;
  s.covariance = c;
  const Eigen::Vector3d d = direction_in_plane(s);
  const std::vector<rotkit::legoland::detail::Observation<double>> obs =
      rotkit::legoland::detail::prepare(std::vector<rotkit::legoland::Segment>{s}, kModelIo, 0.0, "test");
  REQUIRE(obs.size() == 1);
  REQUIRE(obs[0].has_covariance);
  const rotkit::legoland::detail::NoiseModel<double> model(no_floor());
  double r = 0, var = 0;
  model.residual(obs[0], d, r, var);
  CHECK_THAT(r, Catch::Matchers::WithinAbs(0, 1e-15));

  // The displacements across the segment drawn from c: the sample variance
  // of n·d matches the model's to the Monte Carlo error (2 % at 20 000).
  const Eigen::Vector2d t = (s.end - s.start).normalized(), nu(-t.y(), t.x());
  const Eigen::LLT<Eigen::Matrix2d> chol(c);
  std::mt19937_64 rng(99);
  std::normal_distribution<double> unit(0, 1);
  double sum2 = 0;
  constexpr int draws = 20000;
  for (int k = 0; k < draws; ++k) {
    const Eigen::Vector2d e = chol.matrixL() * Eigen::Vector2d(unit(rng), unit(rng));
    const Segment moved{s.start + e[0] * nu, s.end + e[1] * nu};
    const double rk = normal(moved, kModelIo).dot(d);
    sum2 += rk * rk;
  }
  CHECK_THAT(sum2 / draws / var, Catch::Matchers::WithinAbs(1, 0.05));

  // covariance_scale multiplies it; the floor adds sin²(σ_model)
  RefinementOptions scaled = no_floor();
  scaled.covariance_scale = 2.5;
  scaled.model_sigma_deg = 0.1;
  double r2 = 0, var2 = 0;
  rotkit::legoland::detail::NoiseModel<double>(scaled).residual(obs[0], d, r2, var2);
  CHECK_THAT(var2, Catch::Matchers::WithinRel(2.5 * var + std::pow(std::sin(0.1 * rotkit::kDegree), 2), 1e-12));
}

TEST_CASE("σ² I as a segment's covariance is the isotropic model for its inliers", "[legoland][noise_model]") {
  const double sigma = 0.7;
  Segment plain{Eigen::Vector2d(50, 400), Eigen::Vector2d(420, 90)};
  Segment with = plain;
  with.covariance = sigma * sigma * Eigen::Matrix2d::Identity();
  RefinementOptions o = no_floor();
  o.endpoint_sigma = sigma;
  const rotkit::legoland::detail::NoiseModel<double> model(o);
  const auto a = rotkit::legoland::detail::prepare(std::vector<rotkit::legoland::Segment>{plain}, kModelIo, 0.0, "test");
  const auto b = rotkit::legoland::detail::prepare(std::vector<rotkit::legoland::Segment>{with}, kModelIo, 0.0, "test");
  const Eigen::Vector3d d = direction_in_plane(plain);
  double r = 0, var_iso = 0, var_cov = 0;
  model.residual(a[0], d, r, var_iso);
  model.residual(b[0], d, r, var_cov);
  // along-segment displacements move r by a term proportional to r itself
  CHECK_THAT(var_cov, Catch::Matchers::WithinRel(var_iso, 1e-9));
}

TEST_CASE("a covariance that is not positive semi-definite, or a bad scale, is rejected", "[legoland][noise_model]") {
  Segment s{Eigen::Vector2d(10, 10), Eigen::Vector2d(200, 20)};
  Eigen::Matrix2d c;
  c << 0.01, 0.02, 0.02, 0.01;  // |c01| > √(c00 c11)
  s.covariance = c;
  CHECK_THROWS_WITH(rotkit::legoland::detail::prepare(std::vector<rotkit::legoland::Segment>{s}, kModelIo, 0.0, "test"), Catch::Contains("segment 0 has a covariance"));
  c << 0.01, 0.0, 0.001, 0.01;  // not symmetric
  s.covariance = c;
  CHECK_THROWS_AS(rotkit::legoland::detail::prepare(std::vector<rotkit::legoland::Segment>{s}, kModelIo, 0.0, "test"), rotkit::invalid_input);
  RefinementOptions bad;
  bad.covariance_scale = 0;
  CHECK_THROWS_WITH(rotkit::legoland::detail::NoiseModel<double>(bad), Catch::Contains("covariance_scale"));
}

TEST_CASE("variance_bound bounds a residual's variance over all directions, and closely", "[legoland][noise_model]") {
  // The grouping's speed-up rejects a residual beyond its threshold at
  // variance_bound before computing its variance: the bound must hold for
  // every unit direction (with and without a segment's own covariance) and
  // not be so loose that it rejects nothing.
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  const rotkit::legoland::detail::NoiseModel<double> model{RefinementOptions()};
  double tightest = 0;
  for (int k = 0; k < 200; ++k) {
    Segment s{Eigen::Vector2d(640 * u(rng), 480 * u(rng)), Eigen::Vector2d(640 * u(rng), 480 * u(rng))};
    if (k % 2 == 1) {
      const Eigen::Matrix2d a = Eigen::Matrix2d::NullaryExpr([&] { return 0.3 * g(rng); });
      s.covariance = a * a.transpose();
    }
    const auto obs = rotkit::legoland::detail::prepare(std::vector<Segment>{s}, kModelIo, 0.0, "test");
    if (obs.empty()) continue;
    const double bound = model.variance_bound(obs[0]);
    double largest = 0;
    for (int j = 0; j < 200; ++j) {
      const Eigen::Vector3d d = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
      double r = 0, var = 0;
      model.residual(obs[0], d, r, var);
      CHECK(var <= bound);
      largest = std::max(largest, var);
    }
    tightest = std::max(tightest, largest / bound);
  }
  CHECK(tightest > 0.5);  // for some segment the sampled directions come within 2× of the bound
}

TEST_CASE("the quantiles of chi-square and F match the tables", "[legoland][statistics]") {
  using detail::chi2_quantile;
  using detail::f_quantile;
  const double z = detail::kNormalQuantile99;
  // 99 % points, from the tables
  CHECK_THAT(chi2_quantile(2, z), Catch::Matchers::WithinRel(9.2103, 0.01));
  CHECK_THAT(chi2_quantile(10, z), Catch::Matchers::WithinRel(23.2093, 0.005));
  CHECK_THAT(f_quantile(2, 10, z), Catch::Matchers::WithinRel(7.5594, 0.01));
  CHECK_THAT(f_quantile(4, 20, z), Catch::Matchers::WithinRel(4.4307, 0.01));
  CHECK_THAT(f_quantile(6, 100, z), Catch::Matchers::WithinRel(2.9877, 0.01));
  CHECK_THAT(f_quantile(1, 10, z), Catch::Matchers::WithinRel(10.0443, 0.01));
  CHECK_THAT(f_quantile(20, 40, z), Catch::Matchers::WithinRel(2.3689, 0.01));
  // the pooled residual's own uncertainty: F's quantile is χ²/k only as k2 → ∞
  CHECK_THAT(f_quantile(2, 1e9, z), Catch::Matchers::WithinRel(chi2_quantile(2, z) / 2, 1e-6));
  CHECK(f_quantile(2, 30, z) > 1.15 * chi2_quantile(2, z) / 2);
  // few degrees of freedom: above the exact 13.2739, never below it
  CHECK(f_quantile(2, 5, z) >= 13.2739);
}
