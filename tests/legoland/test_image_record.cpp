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

#include "synthetic/scene.hpp"

using namespace rotkit::legoland;

namespace {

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
      "principal_distance_estimated", "principal_distance_note", "principal_distance_sigma", "exif", "model",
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
      CameraPrior{Eigen::Vector2d(scene.io.principal_point), scene.io.principal_distance, std::nullopt}, estimator);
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
      CameraPrior{Eigen::Vector2d(scene.io.principal_point), scene.io.principal_distance, std::nullopt}, estimator);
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
  const CameraEstimate none = estimate_camera({}, ImageSize{640, 480}, CameraPrior{std::nullopt, 600.0, std::nullopt});
  const std::vector<std::string> no_lines = overlay_caption(none, 640);
  REQUIRE(no_lines.size() == 2);
  CHECK(no_lines[0] == "no estimate: too_few_segments");
  CHECK(no_lines[1] == "c = 600.0 px (given)");
}
