#pragma once
// The names of the accumulator's rasterizers on the command line of the
// evaluation tools (`--rasterizer bresenham|conservative`).

#include <rotkit/legoland/accumulator.hpp>

#include <map>
#include <string>

inline std::map<std::string, rotkit::legoland::Rasterizer> rasterizers() {
  return {{"bresenham", rotkit::legoland::Rasterizer::bresenham},
          {"conservative", rotkit::legoland::Rasterizer::conservative}};
}
