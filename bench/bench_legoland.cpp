// Legoland: grouping over segment counts; the accumulator's filling,
// smoothing and peak search separately over grid sizes; the whole sphere
// estimate; the division model's undistortion of segments with their
// covariances, and the camera estimate with κ estimated from the lines
// against the same estimate of a pinhole (BM_estimate_no_distortion) on a
// 640 × 480 scene seen through a κ = −0.135 lens. Scenes: 20 % of the segments along each of the three directions,
// 40 % background, 0.7 px endpoint noise (synthetic/scene.hpp).
// Counters: success (share of the scenes within 2°, modulo the octahedral
// group) and median_err_deg over the scenes cycled.

#include <benchmark/benchmark.h>

#include <rotkit/constants.hpp>
#include <rotkit/legoland.hpp>

#include <algorithm>
#include <map>
#include <random>
#include <vector>

#include "synthetic/scene.hpp"

namespace {

using namespace rotkit::legoland;
using rotkit::kDegree;
constexpr int kScenes = 8;

const std::vector<rotkit_synthetic::Scene>& scenes(int segments) {
  static std::map<int, std::vector<rotkit_synthetic::Scene>> cache;
  auto& s = cache[segments];
  if (s.empty()) {
    rotkit_synthetic::SceneOptions o;
    o.segments_per_direction = segments / 5;
    o.background_segments = segments - 3 * o.segments_per_direction;
    for (int k = 0; k < kScenes; ++k) {
      std::mt19937_64 rng(std::uint64_t(1000 * segments + k));
      s.push_back(rotkit_synthetic::make_scene(rng, o));
    }
  }
  return s;
}

template <typename Estimate>
void accuracy(benchmark::State& state, const std::vector<rotkit_synthetic::Scene>& set, Estimate estimate) {
  std::vector<double> errors;
  for (const auto& scene : set) {
    const ManhattanEstimate e = estimate(scene);
    errors.push_back(e.ok() ? rotkit::FiniteGroup<double>::octahedral().distance(e.rotation, scene.rotation) / kDegree
                            : 180.0);
  }
  std::sort(errors.begin(), errors.end());
  state.counters["success"] = double(std::count_if(errors.begin(), errors.end(), [](double e) { return e < 2; })) /
                              double(errors.size());
  state.counters["median_err_deg"] = errors[errors.size() / 2];
}

/// The grouping estimate with the shipped defaults (competing frames
/// weighed), or with `ambiguity_z` 0 (the best search mode alone): their
/// ratio is what the weighing costs.
void grouping(benchmark::State& state, double ambiguity_z) {
  const auto& set = scenes(int(state.range(0)));
  GroupingOptions o;
  o.refinement.endpoint_sigma = 0.7;
  o.refinement.ambiguity_z = ambiguity_z;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& scene = set[i++ % set.size()];
    benchmark::DoNotOptimize(estimate_by_grouping(scene.segments, scene.io, o));
  }
  accuracy(state, set, [&](const rotkit_synthetic::Scene& s) { return estimate_by_grouping(s.segments, s.io, o); });
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

void BM_grouping(benchmark::State& state) { grouping(state, RefinementOptions().ambiguity_z); }
void BM_grouping_unweighed(benchmark::State& state) { grouping(state, 0); }

/// The normals of a scene's segments, longest first (the voters).
std::vector<Eigen::Vector3d> normals(const rotkit_synthetic::Scene& scene) {
  std::vector<Segment> sorted = scene.segments;
  std::sort(sorted.begin(), sorted.end(), [](const Segment& a, const Segment& b) { return a.length() > b.length(); });
  std::vector<Eigen::Vector3d> n;
  for (const Segment& s : sorted) n.push_back(normal(s, scene.io));
  return n;
}

void fill(GnomonicAccumulator& acc, const std::vector<Eigen::Vector3d>& n) {
  const double step = detail::surface_sampling_step(acc);  // as estimate_by_sphere_clustering
  for (const auto& v : n) {
    acc.begin_voter();
    for (int k = 0; k < 3; ++k) detail::draw_segment_surface(acc, v, k, step, true);
  }
}

/// Filling with either rasterizer: the same voters' surfaces, the same
/// lines; the counter `cells` is the cells voted per fill.
void fill_benchmark(benchmark::State& state, Rasterizer rasterizer) {
  const auto n = normals(scenes(int(state.range(1)))[0]);
  GnomonicAccumulator acc(int(state.range(0)), 2, rasterizer);
  for (auto _ : state) {
    acc.clear();
    fill(acc, n);
    benchmark::DoNotOptimize(acc.raw_vote(Eigen::Vector3i::Zero()));
  }
  double voted = 0;
  for (int z = 0; z < acc.side(); ++z)
    for (int y = 0; y < acc.side(); ++y)
      for (int x = 0; x < acc.side(); ++x) voted += acc.raw_vote(Eigen::Vector3i(x, y, z));
  state.counters["cells"] = voted;
  state.SetItemsProcessed(state.iterations() * state.range(1));
}
void BM_accumulator_fill_bresenham(benchmark::State& state) { fill_benchmark(state, Rasterizer::bresenham); }
void BM_accumulator_fill_conservative(benchmark::State& state) { fill_benchmark(state, Rasterizer::conservative); }

void BM_accumulator_smooth(benchmark::State& state) {
  // smoothing reads the raw votes and leaves them as they are: no copy needed
  GnomonicAccumulator acc(int(state.range(0)), 2);
  fill(acc, normals(scenes(200)[0]));
  for (auto _ : state) {
    acc.smooth(0.7);
    benchmark::DoNotOptimize(acc.smoothed_values().data());
  }
  state.counters["cells"] = double(acc.side()) * acc.side() * acc.side();
}

void BM_accumulator_peaks(benchmark::State& state) {
  GnomonicAccumulator acc(int(state.range(0)), 2);
  fill(acc, normals(scenes(200)[0]));
  acc.smooth(0.7);
  for (auto _ : state) benchmark::DoNotOptimize(acc.peaks(6, 3, 3.0f));
}

void sphere_estimate(benchmark::State& state, double ambiguity_z) {
  const auto& set = scenes(int(state.range(1)));
  SphereOptions o;
  o.grid = int(state.range(0));
  o.refinement.endpoint_sigma = 0.7;
  o.refinement.ambiguity_z = ambiguity_z;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& scene = set[i++ % set.size()];
    benchmark::DoNotOptimize(estimate_by_sphere_clustering(scene.segments, scene.io, o));
  }
  accuracy(state, set,
           [&](const rotkit_synthetic::Scene& s) { return estimate_by_sphere_clustering(s.segments, s.io, o); });
}

void BM_sphere_estimate(benchmark::State& state) { sphere_estimate(state, RefinementOptions().ambiguity_z); }
/// The same without weighing competing frames: the weighing's cost.
void BM_sphere_estimate_unweighed(benchmark::State& state) { sphere_estimate(state, 0); }

/// Segments through a κ = −0.135 lens, each with a covariance, and the lens.
const rotkit_synthetic::Scene& lens_scene() {
  static const rotkit_synthetic::Scene scene = [] {
    std::mt19937_64 rng(135);
    rotkit_synthetic::SceneOptions o;
    o.distortion = -0.135;
    o.segments_per_direction = 25;
    o.background_segments = 30;
    rotkit_synthetic::Scene s = rotkit_synthetic::make_scene(rng, o);
    for (Segment& seg : s.segments) seg.covariance = Eigen::Matrix2d{{0.04, 0.01}, {0.01, 0.04}};
    return s;
  }();
  return scene;
}

void BM_undistort_segments(benchmark::State& state) {
  const rotkit_synthetic::Scene& scene = lens_scene();
  std::vector<Segment> segments;
  while (segments.size() < std::size_t(state.range(0))) {
    segments.push_back(scene.segments[segments.size() % scene.segments.size()]);
  }
  for (auto _ : state) benchmark::DoNotOptimize(undistort_segments(segments, scene.io));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

/// estimate_camera with c and the principal point given, κ estimated
/// (the shipped default) or not: their ratio is what estimating κ costs.
void camera_estimate(benchmark::State& state, bool estimate_distortion) {
  const rotkit_synthetic::Scene& scene = lens_scene();
  CameraPrior prior;
  prior.principal_point = scene.io.principal_point;
  prior.principal_distance = scene.io.principal_distance;
  prior.estimate_distortion = estimate_distortion;
  const ImageSize size{640, 480};
  for (auto _ : state) benchmark::DoNotOptimize(estimate_camera(scene.segments, size, prior));
  const CameraEstimate e = estimate_camera(scene.segments, size, prior);
  state.counters["kappa"] = e.io.distortion;
  state.counters["err_deg"] = e.estimate.has_rotation()
                                  ? rotkit::FiniteGroup<double>::octahedral().distance(e.estimate.rotation, scene.rotation) / kDegree
                                  : 180.0;
  state.counters["segments"] = double(scene.segments.size());
}

void BM_estimate_distortion(benchmark::State& state) { camera_estimate(state, true); }
void BM_estimate_no_distortion(benchmark::State& state) { camera_estimate(state, false); }

}  // namespace

BENCHMARK(BM_undistort_segments)->Arg(1000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_estimate_distortion)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_estimate_no_distortion)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_grouping)->Arg(100)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_grouping_unweighed)->Arg(100)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_accumulator_fill_bresenham)
    ->ArgsProduct({{32, 48, 64, 96, 128}, {50, 200, 1000}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_accumulator_fill_conservative)
    ->ArgsProduct({{32, 48, 64, 96, 128}, {50, 200, 1000}})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_accumulator_smooth)->DenseRange(32, 128, 16)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_accumulator_peaks)->DenseRange(32, 128, 16)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_sphere_estimate)
    ->ArgsProduct({{32, 48, 64, 96, 128}, {50, 100, 200, 1000}})
    ->Unit(benchmark::kMillisecond);

BENCHMARK(BM_sphere_estimate_unweighed)->ArgsProduct({{64}, {100, 1000}})->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
