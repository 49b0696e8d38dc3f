// The segments-file parser of rotkit-legoland on arbitrary text: a result
// or a ParseError naming a line, never a crash; what it returns is finite,
// within ±1e9, capped, and in file order.

#include "fuzz_common.hpp"
#include <rotkit/legoland/segments_file.hpp>

#include <sstream>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::size_t cap = 16;  // small, so that keeping the longest is exercised
  std::istringstream in(text);
  try {
    const rotkit::legoland::segments_file::Contents c = rotkit::legoland::segments_file::parse(in, cap);
    if (c.segments.size() > cap || c.segments.size() > c.read) rotkit_fuzz::finding("more segments than read or cap");
    if (c.capped() != (c.read > cap)) rotkit_fuzz::finding("capped() disagrees with the counts");
    for (const auto& s : c.segments) {
      rotkit_fuzz::require_finite(s.start, "non-finite start");
      rotkit_fuzz::require_finite(s.end, "non-finite end");
      if (s.start.cwiseAbs().maxCoeff() > rotkit::legoland::segments_file::kMaxCoordinate ||
          s.end.cwiseAbs().maxCoeff() > rotkit::legoland::segments_file::kMaxCoordinate) {
        rotkit_fuzz::finding("a coordinate beyond the documented bound");
      }
    }
  } catch (const rotkit::legoland::segments_file::ParseError& e) {
    if (e.line == 0) rotkit_fuzz::finding("a parse error without a line");
    const std::string what = e.what();
    if (what.empty()) rotkit_fuzz::finding("a parse error without a reason");
  }
  return 0;
}
