// legoland/segments_file.hpp: the segments-file parser of rotkit-legoland --segments.

#include "support/catch.hpp"

#include <sstream>

#include <rotkit/legoland/segments_file.hpp>

namespace {

rotkit::legoland::segments_file::Contents parse(const std::string& text, std::size_t cap = 1000) {
  std::istringstream in(text);
  return rotkit::legoland::segments_file::parse(in, cap);
}

std::size_t failing_line(const std::string& text) {
  try {
    parse(text);
  } catch (const rotkit::legoland::segments_file::ParseError& e) {
    return e.line;
  }
  return 0;
}

}  // namespace

TEST_CASE("segments files: comments, blank lines, CRLF, spaces and one header line", "[cli][segments_file]") {
  const auto c = parse("x1, y1, x2, y2\r\n# comment\r\n\r\n 1, 2 ,3,4 # trailing comment\r\n5e1,-6,7.5,+8\n\t\n");
  REQUIRE(c.segments.size() == 2);
  CHECK(c.read == 2);
  CHECK_FALSE(c.capped());
  CHECK(c.segments[0].start == Eigen::Vector2d(1, 2));
  CHECK(c.segments[0].end == Eigen::Vector2d(3, 4));
  CHECK(c.segments[1].start == Eigen::Vector2d(50, -6));
  CHECK(c.segments[1].end == Eigen::Vector2d(7.5, 8));
  CHECK(parse("").read == 0);
  CHECK(parse("# only\n\n").read == 0);
}

TEST_CASE("segments files: each malformed line is named", "[cli][segments_file]") {
  CHECK(failing_line("1,2,3,4\n1,2,3\n") == 2);
  CHECK(failing_line("1,2,3,4\n1,2,3,4,5\n") == 2);
  CHECK(failing_line("1,2,3,4x\n") == 1);
  CHECK(failing_line("# c\n1,2,,4\n") == 2);
  CHECK(failing_line("1,2,3,nan\n") == 1);
  CHECK(failing_line("1,2,3,inf\n") == 1);
  CHECK(failing_line("1,2,3,1e999\n") == 1);  // overflows to inf
  CHECK(parse("1e-320,2,3,4\n").segments.at(0).start.x() > 0);  // a subnormal is a number
  CHECK(failing_line("1,2,3,-2e9\n") == 1);   // beyond ±1e9 pixels
  CHECK(failing_line("a,b,c,d\n1,2,3,4\nx1,y1,x2,y2\n") == 3);  // a header only first
  CHECK(failing_line("0x10,2,3,4\n") == 1);   // no hexadecimal
  CHECK(failing_line(std::string("1,2,3,4\0", 8)) == 1);
  CHECK_THROWS_WITH(parse("1,2,3,4\n5,6,seven,8\n"), "line 2: field 3 'seven' is not a number");
}

TEST_CASE("segments files: beyond the cap the longest are kept, in file order", "[cli][segments_file]") {
  std::string text;
  for (int i = 0; i < 100; ++i) text += "0,0," + std::to_string(i % 10 + 1) + ",0\n";  // lengths 1..10
  const auto c = parse(text, 25);
  CHECK(c.read == 100);
  CHECK(c.capped());
  REQUIRE(c.segments.size() == 25);
  for (const auto& s : c.segments) CHECK(s.length() >= 8);  // 10 × length 10 and 10 × 9, then 5 of the 8s
  // File order: lengths follow the pattern 8, 9, 10, 8, 9, 10, ...
  int tens = 0;
  for (const auto& s : c.segments) tens += s.length() == 10 ? 1 : 0;
  CHECK(tens == 10);
  CHECK(c.segments.front().length() == 8);  // the first line of length 8 is line 8
}
