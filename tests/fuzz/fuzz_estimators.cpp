// The estimators on arbitrary data: align_directions (all three methods)
// and align_points on direction sets that may be duplicate, parallel, zero,
// huge or tiny, and the four means on arbitrary rotations and weights.
// Each returns a valid rotation with finite covariance, or throws
// rotkit::invalid_input.

#include "fuzz_common.hpp"

#include <rotkit/errors.hpp>
#include <rotkit/estimators.hpp>

#include <iostream>
#include <string>
#include <utility>
#include <vector>

namespace {

using rotkit_fuzz::Bytes;

void expect_message(const rotkit::invalid_input& e) {
  if (std::string(e.what()).empty()) rotkit_fuzz::finding("invalid_input without a message");
}

/// Directions, some repeated or rotated copies of others, so that the
/// fuzzer reaches the consistent (noise-free) and degenerate cases easily.
rotkit::Matrix3X<double> directions(Bytes& in, Eigen::Index n) {
  rotkit::Matrix3X<double> x(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::uint8_t how = in.byte();
    if (i > 0 && how % 4 == 0) {
      x.col(i) = x.col(how % i);  // duplicate
    } else if (i > 0 && how % 4 == 1) {
      x.col(i) = in.number() * x.col(i - 1);  // parallel or antiparallel, any length
    } else {
      x.col(i) = in.numbers<3>();
    }
  }
  return x;
}

void alignments(Bytes& in) {
  const Eigen::Index n = 1 + in.byte() % 12;
  const rotkit::Matrix3X<double> x = directions(in, n);
  rotkit::Matrix3X<double> y(3, n);
  const std::uint8_t mode = in.byte();
  if (mode & 1) {
    // y = R x: the noise-free case
    const rotkit::Vector3<double> v = in.numbers<3>();
    const rotkit::Rotationd r =
        v.allFinite() ? rotkit::Rotationd::from_rotation_vector(v.cwiseMin(1e3).cwiseMax(-1e3)) : rotkit::Rotationd();
    y = r.as_matrix() * x;
  } else {
    y = directions(in, n);
  }
  rotkit::VectorX<double> w;
  if (mode & 2) {
    w.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) w(i) = in.number();
  }
  for (auto method : {rotkit::AlignMethod::svd, rotkit::AlignMethod::quaternion, rotkit::AlignMethod::cayley}) {
    try {
      const rotkit::Alignment<double> a = rotkit::align_directions(x, y, w, method);
      rotkit_fuzz::require_valid(a.rotation, "align_directions rotation");
      rotkit_fuzz::require_finite(a.covariance, "align_directions covariance");
      if (!std::isfinite(a.rms)) rotkit_fuzz::finding("align_directions rms");
    } catch (const rotkit::invalid_input& e) {
      expect_message(e);
    }
  }
  try {
    const auto p = rotkit::align_points(x, y, w, (mode & 4) != 0 ? rotkit::PointTransform::similarity : rotkit::PointTransform::rigid);
    rotkit_fuzz::require_valid(p.rotation, "align_points rotation");
    rotkit_fuzz::require_finite(p.translation, "align_points translation");
    if (!p.covariance.allFinite()) {
      std::cerr << "x =\n" << x << "\ny =\n" << y << "\nw = " << w.transpose() << "\nscale " << p.scale << " rms "
                << p.rms << "\ncovariance =\n" << p.covariance << "\n";
      rotkit_fuzz::finding("align_points covariance");
    }
    if (!std::isfinite(p.scale) || !(p.scale > 0)) rotkit_fuzz::finding("align_points scale");
  } catch (const rotkit::invalid_input& e) {
    expect_message(e);
  }
  try {
    const rotkit::Vector3<double> a = x.col(0), b = y.col(0);
    const rotkit::Rotationd r = rotkit::rotation_between(a, b);
    rotkit_fuzz::require_valid(r, "rotation_between");
  } catch (const rotkit::invalid_input& e) {
    expect_message(e);
  }
}

void means(Bytes& in) {
  const std::size_t n = 1 + in.byte() % 10;
  std::vector<rotkit::Rotationd> rotations;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t how = in.byte();
    if (!rotations.empty() && how % 3 == 0) {
      rotations.push_back(rotations[how % rotations.size()]);  // duplicate
      continue;
    }
    try {
      const Eigen::Vector4d wxyz = in.numbers<4>();
      rotations.push_back(rotkit::Rotationd::from_wxyz(wxyz));
    } catch (const rotkit::invalid_input&) {
      rotations.push_back(rotkit::Rotationd());
    }
  }
  rotkit::VectorX<double> w;
  if (in.byte() & 1) {
    w.resize(Eigen::Index(n));
    for (std::size_t i = 0; i < n; ++i) w(Eigen::Index(i)) = in.number();
  }
  // sigma_angle is NaN, as documented, when fewer than two rotations have
  // positive weight; otherwise finite and non-negative.
  const bool dispersion = w.size() == 0 ? n >= 2 : (w.array() > 0).count() >= 2;
  const auto check = [&](const rotkit::RotationMean<double>& m, const char* what) {
    const bool ok = dispersion ? std::isfinite(m.sigma_angle) && m.sigma_angle >= 0 : std::isnan(m.sigma_angle);
    if (!ok) {
      for (const auto& r : rotations) std::cerr << "q = " << r.as_wxyz().transpose() << "\n";
      std::cerr << "w = " << w.transpose() << "\nsigma_angle = " << m.sigma_angle << "\n";
      rotkit_fuzz::finding(what);
    }
    rotkit_fuzz::require_valid(m.mean, what);
  };
  using Mean = rotkit::RotationMean<double> (*)(const std::vector<rotkit::Rotationd>&, const rotkit::VectorX<double>&);
  const std::pair<Mean, const char*> all_means[] = {
      {[](const auto& r, const auto& v) { return rotkit::mean_chordal(r, v); }, "mean_chordal"},
      {[](const auto& r, const auto& v) { return rotkit::mean_quaternion(r, v); }, "mean_quaternion"},
      {[](const auto& r, const auto& v) { return rotkit::mean_geodesic(r, v); }, "mean_geodesic"},
      {[](const auto& r, const auto& v) { return rotkit::median_l1(r, v); }, "median_l1"}};
  for (const auto& [mean, name] : all_means) {
    try {
      check(mean(rotations, w), name);
    } catch (const rotkit::invalid_input& e) {
      expect_message(e);
    }
  }
  try {
    rotkit::Matrix3<double> a;
    for (int k = 0; k < 9; ++k) a(k / 3, k % 3) = in.number();
    rotkit_fuzz::require_valid(rotkit::orthonormalize(a), "orthonormalize");
  } catch (const rotkit::invalid_input& e) {
    expect_message(e);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in(data, size);
  if (in.byte() & 1) {
    means(in);
  } else {
    alignments(in);
  }
  return 0;
}
