// Segment detection on the demo render (legoland/demo_scene.hpp) at widths
// 640 and 1280: LSD and EDLines alone (no refit), and the refit of LSD's
// segments on the image gradient alone (gradient included), so that their
// ratios come from one run. Counters: segments per image, and for the refit
// the fraction it supports. And the decoding of a 4032 × 3024 JPEG of it,
// reduced for detection against whole (counter: the reduction), and the
// warp of its upright picture.

#include <benchmark/benchmark.h>

#include <rotkit/legoland/opencv.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <string>

#include <rotkit/legoland/demo_scene.hpp>
#include <rotkit/legoland/tracker.hpp>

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

/// A rendered sequence: the demo scene seen by a camera turning 6° over 30
/// frames about a fixed axis, eased in and out.
struct RenderedSequence {
  std::vector<cv::Mat> images;
  InteriorOrientation io;
};

const RenderedSequence& rendered_sequence(int width) {
  static std::map<int, RenderedSequence> sequences;
  auto it = sequences.find(width);
  if (it != sequences.end()) return it->second;
  RenderedSequence seq;
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1, 0.2).normalized();
  constexpr int frames = 30;
  for (int t = 0; t < frames; ++t) {
    const double angle = 6 * rotkit::kDegree * 0.5 * (1 - std::cos(rotkit::kPi * t / (frames - 1)));
    demo::DemoScene scene =
        demo::render_demo_scene(width, width * 3 / 4, 7, rotkit::Rotationd::from_axis_angle(axis, angle));
    seq.io = scene.io;
    seq.images.push_back(std::move(scene.image));
  }
  return sequences.emplace(width, std::move(seq)).first->second;
}

DetectorOptions edlines_options() {
  DetectorOptions options;
  options.detector = Detector::edlines;
  options.max_working_pixels = 1e9;
  return options;
}

/// The tracker alone, per frame, on the EDLines segments (refitted) of the
/// rendered sequence, played forwards again and again (the track reset at
/// each start). Counter: the fraction of frames tracked.
void BM_track_frame(benchmark::State& state) {
  const RenderedSequence& seq = rendered_sequence(int(state.range(0)));
  std::vector<std::vector<Segment>> frames;
  for (const cv::Mat& image : seq.images) frames.push_back(detect_segments(image, edlines_options()));
  Tracker tracker;
  std::size_t t = 0, tracked = 0, count = 0;
  for (auto _ : state) {
    if (t == frames.size()) {
      t = 0;
      tracker.reset();
    }
    const TrackedEstimate e = tracker.track(frames[t++], seq.io);
    tracked += e.status == TrackStatus::tracked ? 1 : 0;
    ++count;
    benchmark::DoNotOptimize(e.rotation);
  }
  state.counters["tracked"] = double(tracked) / double(std::max<std::size_t>(count, 1));
}

/// A frame end to end: EDLines with the refit, then the tracker.
void BM_track_frame_end_to_end(benchmark::State& state) {
  const RenderedSequence& seq = rendered_sequence(int(state.range(0)));
  Tracker tracker;
  std::size_t t = 0;
  for (auto _ : state) {
    if (t == seq.images.size()) {
      t = 0;
      tracker.reset();
    }
    const TrackedEstimate e = tracker.track(detect_segments(seq.images[t++], edlines_options()), seq.io);
    benchmark::DoNotOptimize(e.rotation);
  }
}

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

/// The demo rendered at width × 3/4 width as a JPEG (quality 92) in the
/// temporary folder, written once and removed at exit.
const std::string& demo_jpeg(int width) {
  struct File {
    std::string path;
    ~File() {
      std::error_code ec;
      std::filesystem::remove(path, ec);
    }
  };
  static std::map<int, File> files;
  auto it = files.find(width);
  if (it == files.end()) {
    const std::string path = (std::filesystem::temp_directory_path() /
                              ("rotkit-bench-" + std::to_string(::getpid()) + "-" + std::to_string(width) + ".jpg"))
                                 .string();
    it = files.emplace(width, File{}).first;  // (the temporary File holds no path to remove)
    it->second.path = path;
    cv::imwrite(path, demo_image(width), {cv::IMWRITE_JPEG_QUALITY, 92});
  }
  return it->second.path;
}

/// A phone photograph's decoding: reduced to what the 1 MP working image
/// needs (read_image_for_detection: 2016 × 1512 for 4032 × 3024) against
/// the whole picture (read_image), each followed by the reduction to the
/// working image that detection makes first.
void read_benchmark(benchmark::State& state, bool whole) {
  const std::string& path = demo_jpeg(int(state.range(0)));
  const double working = DetectorOptions().max_working_pixels;
  int reduction = 1;
  for (auto _ : state) {
    DecodedImage d;
    if (whole) {
      d.image = read_image(path);
    } else {
      d = read_image_for_detection(path, working);
    }
    reduction = d.reduction;
    const double scale = std::sqrt(working / (double(d.image.cols) * double(d.image.rows)));
    cv::Mat reduced;
    cv::resize(d.image, reduced, cv::Size(), scale, scale, cv::INTER_AREA);
    benchmark::DoNotOptimize(reduced.data);
  }
  state.counters["reduction"] = reduction;
}

/// The upright picture of the demo render at a width (the demo camera's
/// own frame: its rotation and interior orientation, no estimate), whole.
void BM_upright_image(benchmark::State& state) {
  const int width = int(state.range(0));
  const rotkit::legoland::demo::DemoScene scene = rotkit::legoland::demo::render_demo_scene(width, width * 3 / 4);
  const Upright geometry = upright_homography(scene.rotation, scene.io, ImageSize{scene.image.cols, scene.image.rows},
                                              UprightMode::vertical);
  for (auto _ : state) {
    const cv::Mat out = upright_image(scene.image, geometry);
    benchmark::DoNotOptimize(out.data);
  }
  state.counters["output_megapixels"] = double(geometry.size.width) * geometry.size.height / 1e6;
}

void BM_read_image(benchmark::State& state) { read_benchmark(state, false); }
void BM_read_image_whole(benchmark::State& state) { read_benchmark(state, true); }

}  // namespace

BENCHMARK(BM_detect_lsd)->Arg(640)->Arg(1280)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_detect_edlines)->Arg(640)->Arg(1280)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_refine_segments)->Arg(640)->Arg(1280)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_track_frame)->Arg(640)->Arg(1280)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_track_frame_end_to_end)->Arg(640)->Arg(1280)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_read_image)->Arg(4032)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_upright_image)->Arg(640)->Arg(4032)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_read_image_whole)->Arg(4032)->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
