#pragma once
// rotkit::legoland — a Manhattan estimator with its options, as one value:
// the method (line grouping, paper 4.2, or clustering on the 3-sphere, 4.3)
// and the options of both. It is the one owner of the noise model that the
// estimate, the self-calibration of c (self_calibration.hpp) and c's effect
// on the covariance (camera_estimate.hpp) all use.

#include <string>
#include <string_view>
#include <vector>

#include "rotkit/errors.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/legoland/grouping.hpp"
#include "rotkit/legoland/sphere_clustering.hpp"

namespace rotkit {
namespace legoland {

/// The two estimators: line grouping (paper 4.2) or clustering on the
/// 3-sphere (paper 4.3).
enum class Method { grouping, sphere };

inline const char* to_string(Method m) { return m == Method::sphere ? "sphere" : "grouping"; }

/// "grouping" or "sphere"; throws invalid_input otherwise.
inline Method method_from_string(std::string_view name) {
  if (name == "grouping") return Method::grouping;
  if (name == "sphere") return Method::sphere;
  throw invalid_input("legoland method '" + std::string(name) + "' is neither 'grouping' nor 'sphere'");
}

/// `method` with its options (those of the other method are not used).
/// Calling it estimates; refinement() and min_length() are the options the
/// stages around the estimate (self-calibration, c's uncertainty) share
/// with it. Any type with these three members serves where an estimator is
/// taken (estimate_with_principal_distance, estimate_camera_with).
struct ManhattanEstimator {
  Method method = Method::grouping;
  GroupingOptions grouping{};
  SphereOptions sphere{};

  /// The estimate of the method's estimator with these options.
  template <typename S = double>
  BasicManhattanEstimate<S> operator()(const std::vector<BasicSegment<S>>& segments,
                                       const BasicInteriorOrientation<S>& io) const {
    return method == Method::sphere ? estimate_by_sphere_clustering(segments, io, sphere)
                                    : estimate_by_grouping(segments, io, grouping);
  }
  /// The noise model and the refinement of the method.
  const RefinementOptions& refinement() const {
    return method == Method::sphere ? sphere.refinement : grouping.refinement;
  }
  /// Segments shorter than this (pixels) are not used by the method.
  double min_length() const { return method == Method::sphere ? sphere.min_length : grouping.min_length; }
  /// The longest segments that rank a search's candidates and judge its
  /// estimate against chance (the false-alarm control).
  int scoring_count() const {
    return method == Method::sphere ? sphere.max_scoring_segments : grouping.max_scoring_segments;
  }
  /// Throws invalid_input when the method's options are out of range.
  void validate(const char* where) const {
    if (method == Method::sphere) {
      sphere.validate(where);
    } else {
      grouping.validate(where);
    }
  }
};

}  // namespace legoland
}  // namespace rotkit
