// How both searches end (search.hpp): competing frames weighed by their
// evidence, Status::ambiguous with its alternatives when the image cannot
// decide, and (almost) never for an image that holds one frame.

#include <rotkit/constants.hpp>
#include <rotkit/legoland/grouping.hpp>
#include <rotkit/legoland/sphere_clustering.hpp>

#include <algorithm>
#include <random>
#include <string>

#include "support/catch.hpp"
#include "synthetic/scene.hpp"

using namespace rotkit::legoland;
using namespace rotkit_synthetic;

namespace {

using rotkit::kDegree;

/// Exactly Manhattan scenes: the noise model of the synthetic tests (no
/// deviation of the directions, the floor of the linearisation only).
template <class Options>
Options exact_options(Options o) {
  o.refinement.endpoint_sigma = 0.7;
  o.refinement.model_sigma_deg = 0.05;
  o.refinement.direction_sigma_deg = 0;
  o.refinement.ambiguity_z = 2.326;  // the one-sided 1 % level (off by default)
  return o;
}

ManhattanEstimate run(const Scene& s, const std::string& method) {
  if (method == "grouping") return estimate_by_grouping(s.segments, s.io, exact_options(GroupingOptions()));
  return estimate_by_sphere_clustering(s.segments, s.io, exact_options(SphereOptions()));
}

/// What became of a set of scenes with a building and a second frame.
struct Outcomes {
  int scenes = 0;
  int ok_building = 0;     ///< ok, within 1° of the building's frame
  int ok_other = 0;        ///< ok, but the second frame's (or neither)
  int ambiguous_both = 0;  ///< ambiguous, both frames among its rotation and alternatives
  int ambiguous_other = 0; ///< ambiguous without both
  int refused = 0;
};

/// Whether r or one of the alternatives is within 1° of `frame`.
bool holds(const ManhattanEstimate& e, const rotkit::Rotationd& frame) {
  if (frame_error_deg(e.rotation, frame) < 1) return true;
  return std::any_of(e.alternatives.begin(), e.alternatives.end(),
                     [&](const Alternative& a) { return frame_error_deg(a.rotation, frame) < 1; });
}

Outcomes outcomes(const SceneOptions& so, const std::string& method, int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Outcomes out;
  for (int n = 0; n < count; ++n) {
    const Scene s = make_scene(rng, so);
    const ManhattanEstimate e = run(s, method);
    ++out.scenes;
    if (!e.has_rotation()) {
      ++out.refused;
      continue;
    }
    // the alternatives are distinct frames, ranked, each rejected by less
    // than the test's level, and an ok estimate has none
    CHECK((e.status == Status::ambiguous) == !e.alternatives.empty());
    for (std::size_t k = 0; k < e.alternatives.size(); ++k) {
      const Alternative& a = e.alternatives[k];
      CHECK(a.log10_ratio <= 0);
      CHECK(a.z < 2.326);
      CHECK(a.log10_nfa == Approx(e.log10_nfa - a.log10_ratio).margin(1e-9));
      CHECK(frame_error_deg(a.rotation, e.rotation) > 1);
      CHECK(a.covariance.allFinite());
      if (k > 0) CHECK(a.log10_ratio <= e.alternatives[k - 1].log10_ratio);
    }
    const bool building = frame_error_deg(e.rotation, s.rotation) < 1;
    if (e.ok()) {
      ++(building ? out.ok_building : out.ok_other);
    } else if (s.competing_rotation && holds(e, s.rotation) && holds(e, *s.competing_rotation)) {
      ++out.ambiguous_both;
    } else {
      ++out.ambiguous_other;
    }
  }
  return out;
}

std::string describe(const Outcomes& o) {
  return std::to_string(o.scenes) + " scenes: ok and the building " + std::to_string(o.ok_building) +
         ", ok and another frame " + std::to_string(o.ok_other) + ", ambiguous with both frames " +
         std::to_string(o.ambiguous_both) + ", ambiguous otherwise " + std::to_string(o.ambiguous_other) +
         ", refused " + std::to_string(o.refused);
}

}  // namespace

TEST_CASE("one frame: ambiguous in at most 1 % of the scenes", "[legoland][search]") {
  // Measured: 0 of 200 (grouping), 0 of 60 (sphere); before the Occam
  // factor's cap (false_alarms.hpp) and the two own directions a competing
  // frame needs (search.hpp, holds_own_frame), 3 of 200 and 1 of 60.
  SceneOptions so;  // the paper's protocol: a building and random background
  so.segments_per_direction = 10;
  for (const std::string method : {"grouping", "sphere"}) {
    const Outcomes o = outcomes(so, method, method == "grouping" ? 200 : 60, 4101);
    INFO(method << ": " << describe(o));
    CHECK(o.ambiguous_both + o.ambiguous_other <= o.scenes / 100);
    CHECK(o.ok_building >= o.scenes * 97 / 100);
  }
}

TEST_CASE("a second building of a third of the support: ok, and the right frame", "[legoland][search]") {
  for (const std::string method : {"grouping", "sphere"}) {
    const Outcomes o = outcomes(two_buildings(18, 6), method, method == "grouping" ? 150 : 50, 4102);
    INFO(method << ": " << describe(o));
    CHECK(o.ok_other == 0);
    CHECK(o.ok_building >= o.scenes * 90 / 100);
  }
}

TEST_CASE("two buildings of the same support: ambiguous, with both frames", "[legoland][search]") {
  for (const std::string method : {"grouping", "sphere"}) {
    // the shared axis has the building's 12 segments; each frame's own two
    // directions 12 each
    const Outcomes o = outcomes(two_buildings(12, 12), method, method == "grouping" ? 150 : 50, 4103);
    INFO(method << ": " << describe(o));
    CHECK(o.ambiguous_both >= o.scenes * 80 / 100);
    CHECK(o.ok_building + o.ok_other <= o.scenes * 15 / 100);
  }
}

TEST_CASE("ambiguity_z 0 turns the test off, +inf lists every frame found", "[legoland][search]") {
  std::mt19937_64 rng(4105);
  const Scene s = make_scene(rng, two_buildings(12, 12));
  GroupingOptions o = exact_options(GroupingOptions());
  o.refinement.ambiguity_z = 0;
  const ManhattanEstimate off = estimate_by_grouping(s.segments, s.io, o);
  CHECK(off.ok());
  CHECK(off.alternatives.empty());
  o.refinement.ambiguity_z = std::numeric_limits<double>::infinity();
  const ManhattanEstimate all = estimate_by_grouping(s.segments, s.io, o);
  CHECK(all.status == Status::ambiguous);
  CHECK(!all.alternatives.empty());
  CHECK(int(all.alternatives.size()) <= o.refinement.max_alternatives);
  o.refinement.ambiguity_z = -1;
  CHECK_THROWS_AS(estimate_by_grouping(s.segments, s.io, o), rotkit::invalid_input);
  o.refinement.ambiguity_z = 2;
  o.refinement.max_alternatives = -1;
  CHECK_THROWS_AS(estimate_by_grouping(s.segments, s.io, o), rotkit::invalid_input);
  CHECK(std::string(to_string(Status::ambiguous)) == "ambiguous");
}
