// legoland/image_record.hpp: the record the command line prints and Python
// returns (one function for both), the shared image decoding, the segment
// cap with its note, and the overlay's caption.

#include "support/catch.hpp"

#include <rotkit/errors.hpp>
#include <rotkit/legoland/demo_scene.hpp>
#include <rotkit/legoland/image_record.hpp>

#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <string>

#include "legoland/exif_writer.hpp"
#include "synthetic/scene.hpp"

using namespace rotkit::legoland;

namespace {

/// A camera whose principal point (optionally) and distance are known.
CameraPrior known_camera(const std::optional<Eigen::Vector2d>& principal_point, double principal_distance) {
  CameraPrior prior;
  prior.principal_point = principal_point;
  prior.principal_distance = principal_distance;
  return prior;
}

std::string record_scratch(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("rotkit-record-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

const std::set<std::string>& record_keys() {
  static const std::set<std::string> keys = {
      "input", "status", "message", "method", "rotation", "rotation_covariance", "vanishing_points",
      "directions_found", "support", "sigma0", "log10_nfa", "direction_log10_nfa", "other_directions", "alternatives", "image_size",
      "principal_point", "principal_point_source", "principal_distance", "principal_distance_source",
      "principal_distance_estimated", "principal_distance_note", "principal_distance_sigma", "distortion",
      "distortion_sigma", "distortion_source", "gravity", "exif", "model",
      "vertical", "horizontal", "atlanta_labels", "horizon",
      "horizon_sigma", "labels", "segments", "segment_covariances", "segment_counts", "segments_source",
      "timings_ms", "notes"};
  return keys;
}

}  // namespace

TEST_CASE("an image file's record has every key, the estimate and its segments", "[legoland][record]") {
  const demo::DemoScene scene = demo::render_demo_scene();
  const std::string path = record_scratch("demo.png");
  REQUIRE(cv::imwrite(path, scene.image));
  const nlohmann::json r = image_record(path, CameraPrior(), Method::grouping, DetectorOptions(), true);
  std::set<std::string> keys;
  for (const auto& item : r.items()) keys.insert(item.key());
  CHECK(keys == record_keys());
  CHECK(r["input"] == path);
  CHECK(r["status"] == "ok");
  CHECK(r["image_size"] == nlohmann::json({640, 480}));
  CHECK(r["exif"].is_null());  // a PNG written by OpenCV has none
  CHECK(r["segments"].size() == r["labels"].size());
  CHECK(r["segments"].size() == r["segment_covariances"].size());
  CHECK(r["segment_counts"]["used"] == r["segments"].size());
  CHECK(r["notes"].empty());  // far below the cap: no note of it
  CHECK(r["principal_distance_source"] == "vanishing_points");
  const double c = r["principal_distance"];
  CHECK(std::abs(c / scene.io.principal_distance - 1) < 0.05);
}

TEST_CASE("an ambiguous estimate's record has its rotation and alternatives, its caption both frames",
          "[legoland][record]") {
  // two buildings of equal support sharing an axis (tests/legoland/test_search.cpp)
  std::mt19937_64 rng(4103);
  const rotkit_synthetic::Scene scene = rotkit_synthetic::make_scene(rng, rotkit_synthetic::two_buildings(12, 12));
  ManhattanEstimator estimator{Method::grouping};
  ImageInput input;
  input.name = "two buildings";
  input.width = 640;
  input.height = 480;
  input.segments = scene.segments;
  input.segments_read = scene.segments.size();
  const CameraEstimate camera = estimate_camera_with(
      scene.segments, ImageSize{640, 480},
      known_camera(scene.io.principal_point, scene.io.principal_distance), estimator);
  REQUIRE(camera.estimate.status == Status::ambiguous);
  const nlohmann::json r = estimate_record(input, camera, Method::grouping, 0);
  CHECK(r["status"] == "ambiguous");
  CHECK(r["rotation"].size() == 3);
  REQUIRE(r["alternatives"].size() == camera.estimate.alternatives.size());
  for (const nlohmann::json& a : r["alternatives"]) {
    CHECK(a["rotation"].size() == 3);
    CHECK(a["rotation_covariance"].size() == 3);
    CHECK(a["log10_ratio"].get<double>() <= 0);
    CHECK(a["log10_nfa"].get<double>() <= 0);
    CHECK(a["support"].size() == 3);
  }
  CHECK(!r["horizon"].is_null());  // the best frame's
  const std::vector<std::string> lines = overlay_caption(camera, 640);
  CHECK_THAT(lines[0], Catch::StartsWith("ambiguous: best rotation (Euler xyz): "));
  CHECK_THAT(lines[1], Catch::StartsWith("  or "));
  // without the weighing the same segments are ok, with an empty list
  estimator.grouping.refinement.ambiguity_z = 0;
  const CameraEstimate plain = estimate_camera_with(
      scene.segments, ImageSize{640, 480},
      known_camera(scene.io.principal_point, scene.io.principal_distance), estimator);
  REQUIRE(plain.estimate.ok());
  CHECK(plain.estimate.alternatives.empty());
  CHECK(estimate_record(input, plain, Method::grouping, 0)["alternatives"].empty());
}

TEST_CASE("the cap keeps the longest segments and says so only when it drops some", "[legoland][record]") {
  ImageInput input;
  for (std::size_t i = 0; i < kMaxSegments; ++i) input.segments.push_back({{0, 0}, {double(i % 97) + 1, 0}});
  input.segments_read = input.segments.size();
  cap_segments(input);
  CHECK(input.segments.size() == kMaxSegments);
  CHECK(input.notes.empty());
  input.segments.push_back({{0, 0}, {0.5, 0}});  // the shortest, one over the cap
  input.segments_read = input.segments.size();
  cap_segments(input);
  CHECK(input.segments.size() == kMaxSegments);
  REQUIRE(input.notes.size() == 1);
  CHECK(input.notes[0] == "kept the 20000 longest of 20001 segments");
  for (const Segment& s : input.segments) CHECK(s.length() >= 1);
}

TEST_CASE("an unreadable image is invalid input with the reason", "[legoland][record]") {
  CHECK_THROWS_WITH(read_image(record_scratch("missing.png")), Catch::Contains("is not a file"));
  CHECK_THROWS_WITH(read_image(std::filesystem::temp_directory_path().string()), Catch::Contains("is not a file"));
  const std::string text = record_scratch("text.png");
  std::ofstream(text) << "not an image";
  CHECK_THROWS_AS(read_image(text), rotkit::invalid_input);
  CHECK_THROWS_WITH(read_image(text), Catch::Contains("not an image OpenCV can read"));
}

TEST_CASE("the overlay's caption gives the rotation, c with its source, and the horizon", "[legoland][record]") {
  const demo::DemoScene scene = demo::render_demo_scene();
  const std::vector<Segment> segments = detect_segments(scene.image);
  const CameraEstimate camera = estimate_camera(segments, ImageSize{640, 480});
  REQUIRE(camera.estimate.ok());
  const std::vector<std::string> lines = overlay_caption(camera, 640);
  REQUIRE(lines.size() == 3);
  CHECK_THAT(lines[0], Catch::StartsWith("rotation (Euler xyz): "));
  CHECK_THAT(lines[1], Catch::StartsWith("c = ") && Catch::Contains("vanishing_points") && Catch::Contains("sigma"));
  CHECK_THAT(lines[2], Catch::StartsWith("horizon: y = "));
  const CameraEstimate none = estimate_camera({}, ImageSize{640, 480}, known_camera(std::nullopt, 600.0));
  const std::vector<std::string> no_lines = overlay_caption(none, 640);
  REQUIRE(no_lines.size() == 2);
  CHECK(no_lines[0] == "no estimate: too_few_segments");
  CHECK(no_lines[1] == "c = 600.0 px (given)");
}

namespace {

/// The frame error (degrees) of an estimate of `image` with the scene's
/// interior orientation given, segments detected at a reduction.
struct Detected {
  Detection detection;
  ManhattanEstimate estimate;
};

Detected detect_and_estimate(const cv::Mat& image, int reduction, const InteriorOrientation& io) {
  Detected d;
  d.detection = detect_segments_counted(image, DetectorOptions(), reduction);
  d.estimate = estimate_by_grouping(d.detection.segments, io);
  return d;
}

}  // namespace

TEST_CASE("a large JPEG is decoded at the size detection needs, with the segments and rotation of the whole",
          "[legoland][record]") {
  // The demo at 2560 × 1920 (4.9 MP): decoded at 1280 × 960, the smallest
  // power-of-two reduction that still holds the 1 MP working image.
  const demo::DemoScene scene = demo::render_demo_scene(2560, 1920);
  const std::string path = record_scratch("large.jpg");
  REQUIRE(cv::imwrite(path, scene.image, {cv::IMWRITE_JPEG_QUALITY, 95}));
  REQUIRE(detail::jpeg_size(path) == std::make_pair(2560, 1920));
  const DecodedImage decoded = read_image_for_detection(path, 1e6);
  CHECK(decoded.reduction == 2);
  CHECK(decoded.width == 2560);
  CHECK(decoded.height == 1920);
  CHECK(decoded.image.cols == 1280);
  CHECK(decoded.image.rows == 960);
  const Detected reduced = detect_and_estimate(decoded.image, decoded.reduction, scene.io);
  const Detected whole = detect_and_estimate(read_image(path), 1, scene.io);
  CHECK_THAT(reduced.detection.scale, Catch::Matchers::WithinRel(whole.detection.scale, 1e-9));
  REQUIRE(reduced.estimate.ok());
  REQUIRE(whole.estimate.ok());
  const double error = rotkit_synthetic::frame_error_deg(reduced.estimate.rotation, scene.rotation);
  const double whole_error = rotkit_synthetic::frame_error_deg(whole.estimate.rotation, scene.rotation);
  CAPTURE(error, whole_error, reduced.detection.segments.size(), whole.detection.segments.size());
  CHECK(error < 0.2);
  CHECK(rotkit_synthetic::frame_error_deg(reduced.estimate.rotation, whole.estimate.rotation) < 0.1);
  // the segments in the input's pixels: each midpoint on a segment of the
  // whole picture's, to a fraction of a working pixel (2.2 input pixels)
  std::vector<double> across;
  for (const Segment& a : reduced.detection.segments) {
    const Eigen::Vector2d mid = (a.start + a.end) / 2;
    double nearest = 1e9;
    for (const Segment& b : whole.detection.segments) {
      const Eigen::Vector2d t = (b.end - b.start).normalized();
      const Eigen::Vector2d rel = mid - b.start;
      const double along = rel.dot(t);
      if (along < 0 || along > b.length() || std::abs(t.x() * (a.end - a.start).normalized().y() -
                                                      t.y() * (a.end - a.start).normalized().x()) > 0.05) {
        continue;
      }
      nearest = std::min(nearest, std::abs(t.x() * rel.y() - t.y() * rel.x()));
    }
    across.push_back(nearest);
  }
  REQUIRE(across.size() > 50);
  std::nth_element(across.begin(), across.begin() + long(across.size() / 2), across.end());
  CHECK(across[across.size() / 2] < 0.1);
  // the record: the input's size, and the decoding's time
  const nlohmann::json r = image_record(path, CameraPrior(), Method::grouping, DetectorOptions(), false);
  CHECK(r["image_size"] == nlohmann::json({2560, 1920}));
  CHECK(r["timings_ms"]["decode"].get<double>() > 0);
  // a picture no larger than the working image is decoded whole
  const std::string small = record_scratch("small.jpg");
  REQUIRE(cv::imwrite(small, demo::render_demo_scene().image));
  CHECK(read_image_for_detection(small, 1e6).reduction == 1);
}

TEST_CASE("a JPEG turned by its EXIF orientation is decoded reduced as the turned picture", "[legoland][record]") {
  // Stored sideways with orientation 6 (shown turned 90° clockwise): what
  // is shown is the 2560 × 1920 demo.
  const demo::DemoScene scene = demo::render_demo_scene(2560, 1920);
  cv::Mat stored;
  cv::rotate(scene.image, stored, cv::ROTATE_90_COUNTERCLOCKWISE);
  exif_writer::Tags tags;
  tags.orientation = 6;
  const std::string turned = record_scratch("turned.jpg"), upright = record_scratch("upright.jpg");
  exif_writer::write_jpeg(turned, stored, exif_writer::block(tags));
  exif_writer::write_jpeg(upright, scene.image, {});
  REQUIRE(detail::jpeg_size(turned) == std::make_pair(1920, 2560));  // as stored
  const DecodedImage a = read_image_for_detection(turned, 1e6), b = read_image_for_detection(upright, 1e6);
  CHECK(a.reduction == 2);
  CHECK(a.width == 2560);
  CHECK(a.height == 1920);
  CHECK(a.image.size() == b.image.size());
  const Detected from_turned = detect_and_estimate(a.image, a.reduction, scene.io);
  const Detected from_upright = detect_and_estimate(b.image, b.reduction, scene.io);
  REQUIRE(from_turned.estimate.ok());
  REQUIRE(from_upright.estimate.ok());
  CHECK(rotkit_synthetic::frame_error_deg(from_turned.estimate.rotation, from_upright.estimate.rotation) < 0.1);
  CHECK(rotkit_synthetic::frame_error_deg(from_turned.estimate.rotation, scene.rotation) < 0.2);
}

TEST_CASE("a JPEG's stored size is read from its frame header, and nothing else passes for one",
          "[legoland][record]") {
  CHECK(detail::decoding_reduction(4032, 3024, 1e6) == 2);
  CHECK(detail::decoding_reduction(8000, 6000, 1e6) == 4);
  CHECK(detail::decoding_reduction(16000, 12000, 1e6) == 8);
  CHECK(detail::decoding_reduction(1400, 1000, 1e6) == 1);
  CHECK(detail::decoding_reduction(640, 480, 1e6) == 1);
  const std::string png = record_scratch("picture.png");
  REQUIRE(cv::imwrite(png, demo::render_demo_scene().image));
  CHECK_FALSE(detail::jpeg_size(png).has_value());
  CHECK(read_image_for_detection(png, 1e3).reduction == 1);  // a PNG is decoded whole
  CHECK_FALSE(detail::jpeg_size(record_scratch("missing.jpg")).has_value());
  // a JPEG cut inside its header, and one whose marker length runs past the end
  std::vector<unsigned char> jpeg;
  cv::imencode(".jpg", demo::render_demo_scene().image, jpeg);
  const std::string cut = record_scratch("cut.jpg");
  std::ofstream(cut, std::ios::binary).write(reinterpret_cast<const char*>(jpeg.data()), 5);
  CHECK_FALSE(detail::jpeg_size(cut).has_value());
  const std::string runaway = record_scratch("runaway.jpg");
  const unsigned char bytes[] = {0xFF, 0xD8, 0xFF, 0xE0, 0xFF, 0xF0, 0x00};
  std::ofstream(runaway, std::ios::binary).write(reinterpret_cast<const char*>(bytes), sizeof bytes);
  CHECK_FALSE(detail::jpeg_size(runaway).has_value());
}
