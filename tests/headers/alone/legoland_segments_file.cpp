#include <rotkit/legoland/segments_file.hpp>
#include <rotkit/legoland/segments_file.hpp>  // and idempotent

#include <sstream>

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/segments_file.hpp") {
  std::istringstream in("x1,y1,x2,y2\n0,0,10,0\n1, 2, 3, 40 # a comment\n");
  const auto contents = rotkit::legoland::segments_file::parse(in, 1);
  return contents.read == 2 && contents.segments.size() == 1 && contents.segments[0].end.y() == 40;
}
