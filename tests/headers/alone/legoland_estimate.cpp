#include <rotkit/legoland/estimate.hpp>
#include <rotkit/legoland/estimate.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/estimate.hpp") {
  const rotkit::legoland::ManhattanEstimate e;
  const rotkit::legoland::RefinementOptions o;
  return !e.ok() && std::string(rotkit::legoland::to_string(rotkit::legoland::Status::no_structure)) == "no_structure" &&
         o.max_log10_nfa == 0;
}
