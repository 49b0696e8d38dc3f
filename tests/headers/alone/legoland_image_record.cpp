#include <rotkit/legoland/image_record.hpp>
#include <rotkit/legoland/image_record.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/image_record.hpp") {
  rotkit::legoland::ImageInput input;
  input.name = "none";
  const rotkit::legoland::CameraEstimate camera = rotkit::legoland::estimate_camera(input.segments, rotkit::legoland::ImageSize{64, 48});
  const nlohmann::json record = rotkit::legoland::estimate_record(input, camera, rotkit::legoland::Method::grouping, 0);
  return record["status"] == "too_few_segments" && record["rotation"].is_null() && record["segments"].empty();
}
