#include <rotkit/legoland/accumulator.hpp>
#include <rotkit/legoland/accumulator.hpp>  // and idempotent

#include "headers/alone.hpp"

ROTKIT_HEADER_ALONE("rotkit/legoland/accumulator.hpp") {
  // add_line calls MatrixBase::cross, which Eigen/Core declares but does not
  // define: without <Eigen/Geometry> this executable fails to link
  rotkit::legoland::GnomonicAccumulator acc(16, 1);
  const Eigen::Vector3d p(0.01, 0.02, 0.03);
  for (int axis = 0; axis < 3; ++axis) {
    acc.begin_voter();
    if (acc.add_line(p, Eigen::Vector3d::Unit(axis)) != acc.side()) return false;
  }
  acc.smooth(0.7);
  const auto peaks = acc.peaks(1, 3);
  return peaks.size() == 1 && peaks[0].cell == acc.cell_of(p) && acc.raw_vote(acc.cell_of(p)) == 3.0f;
}
