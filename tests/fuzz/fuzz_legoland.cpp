// Both legoland estimators, and self-calibration, on arbitrary segment sets:
// duplicate, zero-length, collinear, all parallel, huge and tiny
// coordinates, and arbitrary interior orientations. Each call returns an
// estimate (ok: a valid rotation, finite covariance, one label in 0..3 per
// segment; otherwise a status with a message) or throws invalid_input.

#include "fuzz_common.hpp"

#include <rotkit/errors.hpp>
#include <rotkit/legoland.hpp>

#include <string>
#include <vector>

namespace {

using namespace rotkit::legoland;
using rotkit_fuzz::Bytes;

void check(const ManhattanEstimate& e, std::size_t n, const char* what) {
  if (e.labels.size() != n) rotkit_fuzz::finding("one label per segment");
  for (int l : e.labels) {
    if (l < 0 || l > 3) rotkit_fuzz::finding("a label outside 0..3");
  }
  if (!e.ok()) {
    if (e.message.empty()) rotkit_fuzz::finding("a status without a message");
    return;
  }
  rotkit_fuzz::require_valid(e.rotation, what);
  rotkit_fuzz::require_finite(e.covariance, "estimate covariance");
  for (const auto& v : e.vanishing_points) rotkit_fuzz::require_finite(v, "vanishing point");
  // an estimate beats chance, and its other directions are real ones
  if (!(e.log10_nfa <= 0)) rotkit_fuzz::finding("an ok estimate whose NFA is not at most 1");
  for (const OtherDirection& d : e.other_directions) {
    if (!(d.log10_nfa <= 0) || d.segments.size() < 3) rotkit_fuzz::finding("an other direction without support");
    rotkit_fuzz::require_finite(d.direction, "other direction");
    for (int i : d.segments) {
      if (i < 0 || std::size_t(i) >= n || e.labels[std::size_t(i)] != 0) {
        rotkit_fuzz::finding("an other direction's segment outside the background");
      }
    }
  }
}

/// Segments in a 640×480-ish frame (scaled by a fuzzed factor), with the
/// degenerate kinds mixed in.
std::vector<Segment> segments(Bytes& in) {
  const double scale = in.byte() % 4 == 0 ? in.number() : 1.0;
  const std::size_t n = in.byte();
  std::vector<Segment> out;
  for (std::size_t i = 0; i < n && in.left() > 0; ++i) {
    const std::uint8_t how = in.byte();
    const auto coordinate = [&](double range) {
      if (how & 0x80) return in.number();
      const int low = in.byte();
      const int high = in.byte();
      return range * double(low | (high << 8)) / 65535.0;
    };
    Segment s{{coordinate(640), coordinate(480)}, {coordinate(640), coordinate(480)}};
    if (!out.empty() && how % 8 == 0) s = out[how % out.size()];          // duplicate
    if (how % 8 == 1) s.end = s.start;                                      // zero length
    if (!out.empty() && how % 8 == 2) s.end = s.start + (out.back().end - out.back().start);  // parallel
    if (!out.empty() && how % 8 == 3) s.start = out.back().end + (out.back().end - out.back().start);  // collinear
    s.start *= scale;
    s.end *= scale;
    out.push_back(s);
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in(data, size);
  const std::uint8_t mode = in.byte();
  InteriorOrientation io{{319.5, 239.5}, 600.0};
  if (mode & 1) io = InteriorOrientation{{in.number(), in.number()}, in.number()};
  const std::vector<Segment> s = segments(in);
  try {
    switch ((mode >> 1) % 3) {
      case 0:
        check(estimate_by_grouping(s, io), s.size(), "grouping");
        break;
      case 1: {
        SphereOptions options;
        options.grid = 24;  // small: the property does not depend on it, the fuzzer's speed does
        options.max_scoring_segments = 60;
        check(estimate_by_sphere_clustering(s, io, options), s.size(), "sphere clustering");
        break;
      }
      case 2: {
        PrincipalDistanceEstimate info;
        InteriorOrientation calibrated = io;
        const ManhattanEstimate e = estimate_with_principal_distance(s, calibrated, ManhattanEstimator{}, info);
        check(e, s.size(), "self-calibration");
        if (!std::isfinite(calibrated.principal_distance) || !(calibrated.principal_distance > 0)) {
          rotkit_fuzz::finding("self-calibration gave a bad principal distance");
        }
        if (info.message.empty()) rotkit_fuzz::finding("self-calibration without a message");
        break;
      }
    }
  } catch (const rotkit::invalid_input& e) {
    if (std::string(e.what()).empty()) rotkit_fuzz::finding("invalid_input without a message");
  }
  return 0;
}
