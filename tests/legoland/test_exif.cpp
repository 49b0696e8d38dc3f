// legoland/exif.hpp: the focal length of photographs as a prior of the
// principal distance, on JPEG files written here with libexif: with and
// without the tags, turned by the orientation tag, corrupt, absurd.

#include "support/catch.hpp"
#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "legoland/exif_writer.hpp"
#include <rotkit/legoland/exif.hpp>

namespace {

std::string scratch_file(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("rotkit-exif-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

/// A 640 × 480 JPEG (stored size) with the tags; what OpenCV reads from it.
cv::Mat write_and_read(const std::string& path, const exif_writer::Tags& tags) {
  const cv::Mat stored(480, 640, CV_8UC3, cv::Scalar(90, 120, 150));
  exif_writer::write_jpeg(path, stored, exif_writer::block(tags));
  return cv::imread(path, cv::IMREAD_COLOR);
}

}  // namespace

TEST_CASE("a JPEG without EXIF gives no prior", "[exif]") {
  const std::string path = scratch_file("plain.jpg");
  exif_writer::write_jpeg(path, cv::Mat(48, 64, CV_8UC3, cv::Scalar(1, 2, 3)), {});
  rotkit::legoland::exif::Camera camera = rotkit::legoland::exif::read(path);
  CHECK_FALSE(camera.has_exif);
  CHECK_FALSE(rotkit::legoland::exif::principal_distance_prior(camera, 64, 48).has_value());
  CHECK(camera.key().empty());
}

TEST_CASE("FocalLengthIn35mmFilm refers to the 43.27 mm diagonal", "[exif]") {
  exif_writer::Tags tags;
  tags.focal_35mm = 35;
  tags.make = "Canon";
  tags.model = "PowerShot";
  const std::string path = scratch_file("f35.jpg");
  const cv::Mat image = write_and_read(path, tags);
  rotkit::legoland::exif::Camera camera = rotkit::legoland::exif::read(path);
  REQUIRE(camera.has_exif);
  CHECK(camera.make == "Canon");
  CHECK(camera.model == "PowerShot");
  const auto prior = rotkit::legoland::exif::principal_distance_prior(camera, image.cols, image.rows);
  REQUIRE(prior.has_value());
  // the YUD camera's EXIF: 35 mm on a 640 × 480 image, 800 px diagonal
  CHECK(std::abs(prior->principal_distance - 35 / 43.266615305567875 * 800) < 1e-9);
  CHECK(std::abs(prior->principal_distance - 647.1) < 0.1);
  CHECK(prior->tag == "FocalLengthIn35mmFilm");
  CHECK(camera.key().find("Canon PowerShot") == 0);
}

TEST_CASE("FocalLength with the focal-plane resolution, and the orientation tag", "[exif]") {
  // A 4.8 mm lens on a sensor of 250 px per mm (6350 per inch), stored at
  // 1/4 of its 2560 columns: c = 4.8 · 250 / 4 = 300 px.
  exif_writer::Tags tags;
  tags.focal_mm = {{48, 10}};
  tags.focal_plane_x_resolution = {{6350, 1}};
  tags.focal_plane_unit = 2;
  tags.pixel_x_dimension = 2560;
  for (const unsigned orientation : {1u, 6u}) {
    tags.orientation = orientation;
    const std::string path = scratch_file("focal-plane-" + std::to_string(orientation) + ".jpg");
    const cv::Mat image = write_and_read(path, tags);
    rotkit::legoland::exif::Camera camera = rotkit::legoland::exif::read(path);
    CHECK(camera.orientation == int(orientation));
    // OpenCV turns an orientation-6 image upright: 480 × 640 as read
    CHECK(image.cols == (orientation == 6 ? 480 : 640));
    const auto prior = rotkit::legoland::exif::principal_distance_prior(camera, image.cols, image.rows);
    REQUIRE(prior.has_value());
    // c is a property of the sensor's columns, whichever way the image is read
    CHECK(std::abs(prior->principal_distance - 300) < 1e-9);
  }
  // The 35 mm equivalent, when there, wins, and is the same turned or not
  tags.focal_35mm = 28;
  const cv::Mat image = write_and_read(scratch_file("both.jpg"), tags);
  rotkit::legoland::exif::Camera camera = rotkit::legoland::exif::read(scratch_file("both.jpg"));
  CHECK(std::abs(rotkit::legoland::exif::principal_distance_prior(camera, image.cols, image.rows)->principal_distance -
                 28 / 43.266615305567875 * 800) < 1e-9);
}

TEST_CASE("absurd focal lengths are ignored with a note, never trusted", "[exif]") {
  for (const unsigned mm : {0u, 10000u}) {
    exif_writer::Tags tags;
    tags.focal_35mm = mm;
    const std::string path = scratch_file("absurd-" + std::to_string(mm) + ".jpg");
    const cv::Mat image = write_and_read(path, tags);
    rotkit::legoland::exif::Camera camera = rotkit::legoland::exif::read(path);
    CHECK_FALSE(rotkit::legoland::exif::principal_distance_prior(camera, image.cols, image.rows).has_value());
    REQUIRE(camera.notes.size() == 1);
    CHECK(camera.notes[0].find("absurd") != std::string::npos);
  }
  // A plausible 35 mm value on an image far smaller than its sensor is fine;
  // a principal distance of 100 000 px on 64 × 48 pixels is not.
  exif_writer::Tags tags;
  tags.focal_mm = {{50, 1}};
  tags.focal_plane_x_resolution = {{100000, 1}};
  tags.focal_plane_unit = 4;  // mm
  const std::string path = scratch_file("absurd-c.jpg");
  write_and_read(path, tags);
  rotkit::legoland::exif::Camera camera = rotkit::legoland::exif::read(path);
  CHECK_FALSE(rotkit::legoland::exif::principal_distance_prior(camera, 64, 48).has_value());
  CHECK(camera.notes.back().find("absurd") != std::string::npos);
}

TEST_CASE("a corrupt EXIF block is no prior and no crash", "[exif]") {
  const cv::Mat image(48, 64, CV_8UC3, cv::Scalar(9, 9, 9));
  std::vector<unsigned char> garbage = {'E', 'x', 'i', 'f', 0, 0, 'I', 'I', 42, 0, 0xFF, 0xFF, 0xFF, 0x7F};
  for (int i = 0; i < 200; ++i) garbage.push_back(static_cast<unsigned char>(i * 37 + 11));
  for (std::size_t cut : {std::size_t(8), std::size_t(14), garbage.size()}) {
    const std::string path = scratch_file("corrupt-" + std::to_string(cut) + ".jpg");
    exif_writer::write_jpeg(path, image, std::vector<unsigned char>(garbage.begin(), garbage.begin() + long(cut)));
    rotkit::legoland::exif::Camera camera = rotkit::legoland::exif::read(path);
    CHECK_FALSE(rotkit::legoland::exif::principal_distance_prior(camera, 64, 48).has_value());
  }
  // a file that is not a JPEG at all
  const std::string text = scratch_file("text.jpg");
  std::ofstream(text) << "not an image";
  rotkit::legoland::exif::Camera camera = rotkit::legoland::exif::read(text);
  CHECK_FALSE(rotkit::legoland::exif::principal_distance_prior(camera, 64, 48).has_value());
}
