// Estimators beside Eigen::umeyama on the same data: align_directions per
// method, align_points, and the means, over N. Eigen's umeyama computes no
// covariance; rotkit's alignments include theirs (and the residual pass).
// Counter err_deg: the angle to the true rotation (the same for all methods
// up to rounding: they share the optimum).

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <rotkit/constants.hpp>
#include <rotkit/rotkit.hpp>

#include <map>
#include <random>
#include <vector>

#include "synthetic/draws.hpp"

namespace {

using rotkit::kDegree;
constexpr int kSets = 8;

struct DirectionSet {
  rotkit::Rotationd truth;
  rotkit::Matrix3X<double> x, y;
};

const std::vector<DirectionSet>& direction_sets(int n) {
  static std::map<int, std::vector<DirectionSet>> cache;
  auto& sets = cache[n];
  if (sets.empty()) {
    std::mt19937_64 rng{static_cast<std::uint64_t>(n)};
    std::normal_distribution<double> g, noise(0, 0.01);
    for (int s = 0; s < kSets; ++s) {
      const Eigen::Vector4d c = rotkit_synthetic::draw<4>(g, rng);
      Eigen::Quaterniond q(c(0), c(1), c(2), c(3));
      DirectionSet d{rotkit::Rotationd::from_quaternion(q), rotkit::Matrix3X<double>(3, n),
                     rotkit::Matrix3X<double>(3, n)};
      for (int i = 0; i < n; ++i) {
        d.x.col(i) = rotkit_synthetic::draw<3>(g, rng).normalized();
        d.y.col(i) = (d.truth * Eigen::Vector3d(d.x.col(i)) + rotkit_synthetic::draw<3>(noise, rng)).normalized();
      }
      sets.push_back(std::move(d));
    }
  }
  return sets;
}

void BM_align(benchmark::State& state, rotkit::AlignMethod method) {
  const auto& sets = direction_sets(int(state.range(0)));
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& d = sets[i++ % kSets];
    benchmark::DoNotOptimize(rotkit::align_directions<double>(d.x, d.y, {}, method));
  }
  const auto& d = sets[0];
  state.counters["err_deg"] = rotkit::align_directions<double>(d.x, d.y, {}, method).rotation.angle_to(d.truth) / kDegree;
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
void BM_align_svd(benchmark::State& state) { BM_align(state, rotkit::AlignMethod::svd); }
void BM_align_quaternion(benchmark::State& state) { BM_align(state, rotkit::AlignMethod::quaternion); }
void BM_align_cayley(benchmark::State& state) { BM_align(state, rotkit::AlignMethod::cayley); }

void BM_align_points(benchmark::State& state) {
  const auto& sets = direction_sets(int(state.range(0)));
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& d = sets[i++ % kSets];
    benchmark::DoNotOptimize(rotkit::align_points<double>(d.x, d.y, {}, rotkit::PointTransform::rigid));
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

void BM_eigen_umeyama(benchmark::State& state) {
  const auto& sets = direction_sets(int(state.range(0)));
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& d = sets[i++ % kSets];
    benchmark::DoNotOptimize(Eigen::umeyama(d.x, d.y, false));
  }
  const auto& d = sets[0];
  const Eigen::Matrix4d t = Eigen::umeyama(d.x, d.y, false);
  state.counters["err_deg"] =
      rotkit::orthonormalize<double>(t.topLeftCorner<3, 3>()).angle_to(d.truth) / kDegree;
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

struct RotationSet {
  rotkit::Rotationd truth;
  std::vector<rotkit::Rotationd> rotations;
};

const std::vector<RotationSet>& rotation_sets(int n) {
  static std::map<int, std::vector<RotationSet>> cache;
  auto& sets = cache[n];
  if (sets.empty()) {
    std::mt19937_64 rng{static_cast<std::uint64_t>(n) + 1};
    std::normal_distribution<double> g, noise(0, 2 * kDegree);
    for (int s = 0; s < 2; ++s) {
      RotationSet r{rotkit_synthetic::random_rotation(rng), {}};
      for (int i = 0; i < n; ++i) {
        r.rotations.push_back(r.truth * rotkit::Rotationd::from_rotation_vector(
                                            rotkit_synthetic::draw<3>(noise, rng)));
      }
      sets.push_back(std::move(r));
    }
  }
  return sets;
}

template <typename Mean>
void BM_mean(benchmark::State& state, Mean mean) {
  const auto& sets = rotation_sets(int(state.range(0)));
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(mean(sets[i++ % sets.size()].rotations));
  state.counters["err_deg"] = mean(sets[0].rotations).mean.angle_to(sets[0].truth) / kDegree;
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
void BM_mean_chordal(benchmark::State& state) {
  BM_mean(state, [](const std::vector<rotkit::Rotationd>& r) { return rotkit::mean_chordal(r); });
}
void BM_mean_quaternion(benchmark::State& state) {
  BM_mean(state, [](const std::vector<rotkit::Rotationd>& r) { return rotkit::mean_quaternion(r); });
}
void BM_mean_geodesic(benchmark::State& state) {
  BM_mean(state, [](const std::vector<rotkit::Rotationd>& r) { return rotkit::mean_geodesic(r); });
}
void BM_mean_median_l1(benchmark::State& state) {
  BM_mean(state, [](const std::vector<rotkit::Rotationd>& r) { return rotkit::median_l1(r); });
}

}  // namespace

BENCHMARK(BM_align_svd)->RangeMultiplier(10)->Range(10, 10000);
BENCHMARK(BM_align_quaternion)->RangeMultiplier(10)->Range(10, 10000);
BENCHMARK(BM_align_cayley)->RangeMultiplier(10)->Range(10, 10000);
BENCHMARK(BM_align_points)->RangeMultiplier(10)->Range(10, 10000);
BENCHMARK(BM_eigen_umeyama)->RangeMultiplier(10)->Range(10, 10000);
BENCHMARK(BM_mean_chordal)->RangeMultiplier(10)->Range(10, 100000);
BENCHMARK(BM_mean_quaternion)->RangeMultiplier(10)->Range(10, 100000);
BENCHMARK(BM_mean_geodesic)->RangeMultiplier(10)->Range(10, 100000);
BENCHMARK(BM_mean_median_l1)->RangeMultiplier(10)->Range(10, 100000);

BENCHMARK_MAIN();
