#pragma once
// The segments file of `rotkit-legoland --segments FILE`: one segment per line
// as `x1,y1,x2,y2` (pixels; spaces around the commas allowed), `#` starts a
// comment, blank lines and Windows line endings are fine, and the first
// line may be a header of names (e.g. `x1,y1,x2,y2`). Anything else — a
// missing or extra field, trailing characters, NaN or ±inf, a coordinate
// beyond ±1e9 px — is an error naming the line. At most `cap` segments are
// kept, the longest, in file order, so a huge file costs bounded memory.

#include <rotkit/legoland/camera.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <istream>
#include <stdexcept>
#include <string>
#include <vector>

namespace rotkit::legoland::segments_file {

/// A malformed line: `line` is 1-based.
struct ParseError : std::runtime_error {
  std::size_t line;
  ParseError(std::size_t l, const std::string& what) : std::runtime_error(what), line(l) {}
};

struct Contents {
  std::vector<rotkit::legoland::Segment> segments;  ///< the kept segments, in file order
  std::size_t read = 0;                             ///< segments in the file
  bool capped() const { return read > segments.size(); }
};

constexpr double kMaxCoordinate = 1e9;

/// `s` without the white space at its ends.
inline std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

/// The number a whole field (no white space) spells, or false when it spells
/// none: the numbers of the file and of the command line's options.
/// Decimal only (strtod would also take hexadecimal); an underflow to a
/// subnormal or zero is a number, an overflow comes back as ±inf.
inline bool number(const std::string& field, double& value) {
  if (field.empty() || field.find_first_of("xX") != std::string::npos) return false;
  char* end = nullptr;
  value = std::strtod(field.c_str(), &end);
  return end == field.c_str() + field.size();
}

namespace detail {

inline std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = s.find(',', start);
    fields.push_back(trim(s.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return fields;
}


inline bool is_name(const std::string& field) {
  if (field.empty() || !std::isalpha(static_cast<unsigned char>(field[0]))) return false;
  return std::all_of(field.begin(), field.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

/// Keeps the `cap` longest of `segments` (stable: file order among them).
inline void keep_longest(std::vector<rotkit::legoland::Segment>& segments, std::vector<std::size_t>& order,
                         std::size_t cap) {
  if (segments.size() <= cap) return;
  std::vector<std::size_t> idx(segments.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::nth_element(idx.begin(), idx.begin() + std::ptrdiff_t(cap), idx.end(), [&](std::size_t a, std::size_t b) {
    const double la = segments[a].length(), lb = segments[b].length();
    return la != lb ? la > lb : order[a] < order[b];
  });
  idx.resize(cap);
  std::sort(idx.begin(), idx.end());
  std::vector<rotkit::legoland::Segment> kept;
  std::vector<std::size_t> kept_order;
  kept.reserve(cap);
  kept_order.reserve(cap);
  for (std::size_t i : idx) {
    kept.push_back(segments[i]);
    kept_order.push_back(order[i]);
  }
  segments.swap(kept);
  order.swap(kept_order);
}

}  // namespace detail

/// Reads a segments file; throws ParseError for a malformed line.
inline Contents parse(std::istream& in, std::size_t cap) {
  Contents out;
  std::vector<std::size_t> order;  // position of each kept segment in the file
  std::string raw;
  std::size_t line = 0;
  bool first_data_line = true;
  while (std::getline(in, raw)) {
    ++line;
    const std::size_t hash = raw.find('#');
    const std::string text = trim(hash == std::string::npos ? raw : raw.substr(0, hash));
    if (text.empty()) continue;
    const std::vector<std::string> fields = detail::split(text);
    const bool header = first_data_line && std::all_of(fields.begin(), fields.end(), detail::is_name);
    first_data_line = false;
    if (header) continue;
    if (fields.size() != 4) {
      throw ParseError(line, "line " + std::to_string(line) + ": expected 4 comma-separated numbers x1,y1,x2,y2, got " +
                                 std::to_string(fields.size()) + " fields");
    }
    double v[4];
    for (std::size_t k = 0; k < 4; ++k) {
      std::string shown = fields[k].substr(0, 40);
      if (!number(fields[k], v[k])) {
        throw ParseError(line, "line " + std::to_string(line) + ": field " + std::to_string(k + 1) + " '" + shown +
                                   "' is not a number");
      }
      if (!std::isfinite(v[k])) {
        throw ParseError(line, "line " + std::to_string(line) + ": field " + std::to_string(k + 1) + " '" + shown +
                                   "' is not finite");
      }
      if (std::abs(v[k]) > kMaxCoordinate) {
        throw ParseError(line, "line " + std::to_string(line) + ": field " + std::to_string(k + 1) + " '" + shown +
                                   "' is beyond ±1e9 pixels");
      }
    }
    out.segments.push_back({Eigen::Vector2d(v[0], v[1]), Eigen::Vector2d(v[2], v[3])});
    order.push_back(out.read++);
    if (out.segments.size() >= 2 * cap + 1024) detail::keep_longest(out.segments, order, cap);
  }
  if (in.bad()) throw ParseError(line, "read error after line " + std::to_string(line));
  detail::keep_longest(out.segments, order, cap);
  return out;
}

}  // namespace rotkit::legoland::segments_file
