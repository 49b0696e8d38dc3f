#pragma once
// rotkit::legoland — the estimate for one image whose interior orientation is
// partly or wholly unknown: the principal point defaults to the image centre,
// and without a given principal distance c it is estimated from the
// vanishing points (self_calibration.hpp), starting from the larger image
// side. The command line and the Python package both call this, so that a
// photograph gives the same answer through either.

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rotkit/errors.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/legoland/grouping.hpp"
#include "rotkit/legoland/self_calibration.hpp"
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

/// The estimate of `method` with the interior orientation io.
inline ManhattanEstimate estimate_by(Method method, const std::vector<Segment>& segments,
                                     const InteriorOrientation& io) {
  return method == Method::sphere ? estimate_by_sphere_clustering(segments, io) : estimate_by_grouping(segments, io);
}

/// Where the principal distance of a CameraEstimate came from (DESIGN.md
/// names): given by the caller, estimated from the vanishing points, or the
/// first guess kept because the vanishing points could not tell it.
enum class DistanceSource { given, vanishing_points, assumed };

inline const char* to_string(DistanceSource s) {
  switch (s) {
    case DistanceSource::given:
      return "given";
    case DistanceSource::vanishing_points:
      return "vanishing_points";
    case DistanceSource::assumed:
      return "assumed";
  }
  return "unknown";
}

/// An image's size in pixels.
struct ImageSize {
  int width = 0, height = 0;
};

/// What the caller knows of the camera; what is missing is defaulted or
/// estimated by estimate_camera.
struct CameraPrior {
  std::optional<Eigen::Vector2d> principal_point;
  std::optional<double> principal_distance;
};

/// The first guess of c, as a multiple of the larger image side (a normal
/// lens: about 53° across the larger side). The iteration of
/// estimate_with_principal_distance also starts from 0.7 and 1.4 times it.
constexpr double kInitialDistanceRatio = 1.0;

/// The estimate and the interior orientation it was computed with.
struct CameraEstimate {
  ManhattanEstimate estimate;
  InteriorOrientation io;
  bool principal_point_given = false;  ///< false: the image centre
  DistanceSource principal_distance_source = DistanceSource::given;
  /// Standard deviation of c (pixels); NaN unless estimated.
  double principal_distance_sigma = std::numeric_limits<double>::quiet_NaN();
  std::string principal_distance_note;  ///< how c was found, or why it was not
};

namespace detail {

/// The scale of the first guess of c: the larger image side, or without a
/// size the larger side of the box the segments span.
inline double image_scale(const std::optional<ImageSize>& size, const std::vector<Segment>& segments) {
  if (size) return std::max(size->width, size->height);
  Eigen::AlignedBox2d box;
  for (const Segment& s : segments) {
    box.extend(s.start);
    box.extend(s.end);
  }
  return box.isEmpty() ? 1.0 : std::max(1.0, box.sizes().maxCoeff());
}

}  // namespace detail

/// The Manhattan estimate of one image's segments by `method`. The principal
/// point is prior.principal_point, else the centre ((w − 1)/2, (h − 1)/2) of
/// an image of `size` (pixel centres from 0). The principal distance is
/// prior.principal_distance, else estimated from the vanishing points from
/// kInitialDistanceRatio × the larger image side. Throws invalid_input when
/// neither a principal point nor a size is given, for a size that is not
/// positive, and for a bad principal point or distance.
inline CameraEstimate estimate_camera(const std::vector<Segment>& segments, const std::optional<ImageSize>& size,
                                      const CameraPrior& prior = CameraPrior(), Method method = Method::grouping) {
  const char* where = "legoland::estimate_camera";
  if (size && (size->width < 1 || size->height < 1)) {
    throw invalid_input(std::string(where) + ": the image size " + std::to_string(size->width) + "×" +
                        std::to_string(size->height) + " is not positive");
  }
  CameraEstimate result;
  if (prior.principal_point) {
    result.io.principal_point = *prior.principal_point;
    result.principal_point_given = true;
  } else if (size) {
    result.io.principal_point = Eigen::Vector2d((size->width - 1) / 2.0, (size->height - 1) / 2.0);
  } else {
    throw invalid_input(std::string(where) + ": without the image size the principal point must be given");
  }
  auto estimator = [&](const std::vector<Segment>& s, const InteriorOrientation& io) {
    return estimate_by(method, s, io);
  };
  if (prior.principal_distance) {
    result.io.principal_distance = *prior.principal_distance;
    detail::check_interior_orientation(result.io, where);
    result.estimate = estimator(segments, result.io);
    return result;
  }
  result.io.principal_distance = kInitialDistanceRatio * detail::image_scale(size, segments);
  PrincipalDistanceEstimate info;
  result.estimate = estimate_with_principal_distance(segments, result.io, estimator, info);
  result.principal_distance_source = info.estimated ? DistanceSource::vanishing_points : DistanceSource::assumed;
  if (info.estimated) result.principal_distance_sigma = info.sigma;
  result.principal_distance_note = info.message;
  return result;
}

}  // namespace legoland
}  // namespace rotkit
