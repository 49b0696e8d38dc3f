#include <rotkit/legoland/atlanta.hpp>
#include <rotkit/legoland/atlanta.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/atlanta.hpp") {
  using namespace rotkit::legoland;
  // No segments: no estimate, and the model names itself.
  const AtlantaEstimate e = estimate_atlanta(std::vector<Segment>{}, InteriorOrientation{Eigen::Vector2d(320, 240), 500});
  return !e.ok() && e.status == Status::too_few_segments && e.labels.empty() &&
         std::string(to_string(Model::atlanta)) == "atlanta";
}
