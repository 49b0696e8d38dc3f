#include <rotkit/legoland/tracker.hpp>
#include <rotkit/legoland/tracker.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/tracker.hpp") {
  using namespace rotkit::legoland;
  // no segments, no track yet: lost, no rotation
  Tracker tracker;
  const InteriorOrientation io{Eigen::Vector2d(320, 240), 500};
  const TrackedEstimate e = tracker.track({}, io);
  return e.status == TrackStatus::lost && !e.has_rotation() && e.frame_index == 0;
}
