// rotkit-protocols: the legoland estimators on seeded synthetic protocols,
// for the figures in the README and the issue notes (the tests run smaller
// versions of the same protocols).
//
//   rotkit-protocols paper|competing|structureless [--scenes N] [--seed S]
//                    [--method grouping|sphere|both] [--exact] [--count N]
//
// paper:         5 segments per direction, 30 background, 0.7 px (Förstner 4.3)
// competing:     12 per direction, 30 background, 0.7 px, plus 16 segments along
//                a scene axis turned by 10–45° about another scene axis
// structureless: --count random segments (20–120 px, 640×480, c = 600)
// --exact: the noise model of exactly Manhattan scenes (no direction-level
// model error); default: the shipped defaults.

#include <CLI/CLI.hpp>
#include <rotkit/constants.hpp>
#include <rotkit/legoland.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>


#include "synthetic/scene.hpp"

namespace {

using namespace rotkit::legoland;
using rotkit::kDegree;

struct Tally {
  std::vector<double> errors, nees, log10_nfa;
  int no_estimate = 0, ambiguous = 0, ok_beyond_2 = 0, n = 0;
  double ms = 0;
};

double nees(const ManhattanEstimate& e, const rotkit::Rotationd& truth) {
  const auto& o = rotkit::FiniteGroup<double>::octahedral();
  const rotkit::Rotationd t = truth * o.elements()[o.reduce(e.rotation.inverse() * truth).element];  // ≈ e
  const Eigen::Vector3d d = (e.rotation * t.inverse()).as_rotation_vector();
  return d.dot(e.covariance.ldlt().solve(d));
}

void report(const char* method, Tally& t, bool structureless) {
  std::sort(t.errors.begin(), t.errors.end());
  std::sort(t.nees.begin(), t.nees.end());
  std::sort(t.log10_nfa.begin(), t.log10_nfa.end());
  auto pct = [&](double x) { return 100.0 * x / t.n; };
  if (structureless) {
    std::printf("%-9s %d sets: no estimate %.2f %% (ambiguous %.2f %%); log10 NFA: median %.1f, min %.1f\n", method,
                t.n, pct(t.no_estimate), pct(t.ambiguous), t.log10_nfa.empty() ? 0.0 : t.log10_nfa[t.log10_nfa.size() / 2],
                t.log10_nfa.empty() ? 0.0 : t.log10_nfa.front());
  } else {
    const double within = double(std::count_if(t.errors.begin(), t.errors.end(), [](double e) { return e < 2; }));
    double mean_nees = 0;
    for (double x : t.nees) mean_nees += x / double(std::max<std::size_t>(1, t.nees.size()));
    std::printf("%-9s %d scenes: within 2° %.2f %%, median %.3f°, no estimate %.2f %%, ambiguous %.2f %%, ok beyond "
                "2° %.2f %%, NEES median %.2f mean %.2f\n",
                method, t.n, pct(within), t.errors[t.errors.size() / 2], pct(t.no_estimate), pct(t.ambiguous),
                pct(t.ok_beyond_2),
                t.nees.empty() ? 0.0 : t.nees[t.nees.size() / 2], mean_nees);
  }
  std::printf("          %.3f ms per estimate\n", t.ms / t.n);
}

/// Runs one estimate of a scene into its tally; prints a failure when asked.
void run_one(Tally& t, bool grouping_method, const rotkit_synthetic::Scene& scene, const GroupingOptions& grouping,
             const SphereOptions& sphere, bool structureless, bool verbose, std::uint64_t seed) {
  const auto t0 = std::chrono::steady_clock::now();
  const ManhattanEstimate e = grouping_method ? estimate_by_grouping(scene.segments, scene.io, grouping)
                                              : estimate_by_sphere_clustering(scene.segments, scene.io, sphere);
  t.ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ++t.n;
  if (std::isfinite(e.log10_nfa)) t.log10_nfa.push_back(e.log10_nfa);
  if (!e.has_rotation()) {
    ++t.no_estimate;
    t.errors.push_back(180);
  } else {
    // an ambiguous estimate is scored by its best frame
    t.errors.push_back(rotkit::FiniteGroup<double>::octahedral().distance(e.rotation, scene.rotation) / kDegree);
    t.nees.push_back(nees(e, scene.rotation));
  }
  if (e.status == Status::ambiguous) ++t.ambiguous;
  if (e.ok() && t.errors.back() >= 2) ++t.ok_beyond_2;
  if (verbose && (structureless ? e.has_rotation() : t.errors.back() >= 2)) {
    std::printf("seed %llu %s: %s, error %.2f°, log10 NFA %.2f, support %d %d %d\n",
                static_cast<unsigned long long>(seed), grouping_method ? "grouping" : "sphere", to_string(e.status),
                t.errors.back(), e.log10_nfa, e.support[0], e.support[1], e.support[2]);
  }
}

}  // namespace

int main(int argc, char** argv) {
  Rasterizer sphere_rasterizer = Rasterizer::bresenham;
  CLI::App app{"rotkit-protocols: legoland on seeded synthetic protocols"};
  std::string protocol, method = "both";
  int scenes = 1000, count = 200;
  std::uint64_t seed = 40000;
  bool exact = false, verbose = false;
  double direction_sigma = -1;
  GroupingOptions grouping;
  SphereOptions sphere;
  app.add_option("protocol", protocol, "paper, competing or structureless")->required();
  app.add_option("--scenes", scenes, "number of scenes (default 1000)");
  app.add_option("--seed", seed, "first seed; scene i uses seed + i (default 40000)");
  app.add_option("--method", method, "grouping, sphere or both (default)");
  app.add_option("--count", count, "segments per structureless set (default 200)");
  app.add_flag("--exact", exact, "the noise model of exactly Manhattan scenes");
  app.add_flag("--verbose", verbose, "print each failure");
  app.add_option("--direction-sigma-deg", direction_sigma, "the direction-level sigma (or its floor), degrees");
  app.add_option("--rasterizer", sphere_rasterizer, "the sphere method's filling: bresenham (default) or conservative")
      ->transform(CLI::CheckedTransformer(rotkit::legoland::rasterizers_by_name()));
  app.add_option("--sampling-step", sphere.sampling_step, "the sphere method's sampling step, cells");
  app.add_option("--smoothing-sigma", sphere.smoothing_sigma, "the sphere method's smoothing, cells");
  app.add_option("--grid", sphere.grid, "the sphere method's accumulator cells per axis");
  app.add_option("--multistart-peaks", sphere.multistart_peaks, "the sphere method's peaks refined from 13 starts");
  app.add_option("--peaks", sphere.peaks, "the sphere method's peaks refined");
  app.add_option("--placement-radius", sphere.placement_radius, "the sphere method's placement by the raw votes, cells");
  CLI11_PARSE(app, argc, argv);

  rotkit_synthetic::SceneOptions so;
  if (protocol == "competing") {
    so.segments_per_direction = 12;
    so.competing_segments = 16;
  } else if (protocol != "paper" && protocol != "structureless") {
    std::fprintf(stderr, "unknown protocol '%s'\n", protocol.c_str());
    return 2;
  }
  sphere.rasterizer = sphere_rasterizer;
  for (RefinementOptions* r : {&grouping.refinement, &sphere.refinement}) {
    if (exact) {
      r->endpoint_sigma = so.endpoint_sigma;
      r->model_sigma_deg = 0.05;
      r->direction_sigma_deg = 0;
    }
    if (direction_sigma >= 0) r->direction_sigma_deg = direction_sigma;
  }
  const bool structureless = protocol == "structureless";
  Tally g, s;
  for (int i = 0; i < scenes; ++i) {
    std::mt19937_64 rng(seed + std::uint64_t(i));
    const rotkit_synthetic::Scene scene =
        structureless ? rotkit_synthetic::make_structureless(rng, count) : rotkit_synthetic::make_scene(rng, so);
    if (method == "both" || method == "grouping") {
      run_one(g, true, scene, grouping, sphere, structureless, verbose, seed + std::uint64_t(i));
    }
    if (method == "both" || method == "sphere") {
      run_one(s, false, scene, grouping, sphere, structureless, verbose, seed + std::uint64_t(i));
    }
  }
  if (g.n) report("grouping", g, structureless);
  if (s.n) report("sphere", s, structureless);
  return 0;
}
