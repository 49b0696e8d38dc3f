// Segment detection on the demo render (legoland/demo_scene.hpp) at widths
// 640 and 1280: LSD and EDLines alone (no refit), and the refit of LSD's
// segments on the image gradient alone (gradient included), so that their
// ratios come from one run. Counters: segments per image, and for the refit
// the fraction it supports.

#include <benchmark/benchmark.h>

#include <rotkit/legoland/opencv.hpp>

#include <map>

#include <rotkit/legoland/demo_scene.hpp>

namespace {

using namespace rotkit::legoland;

const cv::Mat& demo_image(int width) {
  static std::map<int, cv::Mat> images;
  auto it = images.find(width);
  if (it == images.end()) it = images.emplace(width, rotkit::legoland::demo::render_demo_scene(width, width * 3 / 4).image).first;
  return it->second;
}

void detect_benchmark(benchmark::State& state, Detector detector) {
  const cv::Mat& image = demo_image(int(state.range(0)));
  DetectorOptions options;
  options.detector = detector;
  options.refine = false;
  options.max_working_pixels = 1e9;  // the render's own size
  std::size_t segments = 0;
  for (auto _ : state) {
    const std::vector<Segment> found = detect_segments(image, options);
    segments = found.size();
    benchmark::DoNotOptimize(found.data());
  }
  state.counters["segments"] = double(segments);
}

void BM_detect_lsd(benchmark::State& state) { detect_benchmark(state, Detector::lsd); }
void BM_detect_edlines(benchmark::State& state) { detect_benchmark(state, Detector::edlines); }

void BM_refine_segments(benchmark::State& state) {
  const cv::Mat& image = demo_image(int(state.range(0)));
  DetectorOptions options;
  options.refine = false;
  options.max_working_pixels = 1e9;
  const std::vector<Segment> lsd = detect_segments(image, options);
  std::size_t supported = 0;
  for (auto _ : state) {
    const std::vector<Segment> refit = refine_segments(image, lsd);
    supported = 0;
    for (const Segment& s : refit) supported += s.covariance ? 1 : 0;
    benchmark::DoNotOptimize(refit.data());
  }
  state.counters["segments"] = double(lsd.size());
  state.counters["supported"] = lsd.empty() ? 0.0 : double(supported) / double(lsd.size());
}

}  // namespace

BENCHMARK(BM_detect_lsd)->Arg(640)->Arg(1280)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_detect_edlines)->Arg(640)->Arg(1280)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_refine_segments)->Arg(640)->Arg(1280)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
