#pragma once
// rotkit::legoland — umbrella header: a camera's rotation from the straight
// lines of one image of a Manhattan ("legoland") scene (Förstner 1999, sec. 4).
// Eigen only; templated on the scalar (double the tested default; the
// precompiled mode, rotkit::legoland_precompiled from src/legoland/,
// compiles the double versions once).
// The conventions: the README's "Conventions".

#include "rotkit/legoland/accumulator.hpp"
#include "rotkit/legoland/atlanta.hpp"
#include "rotkit/legoland/camera.hpp"
#include "rotkit/legoland/camera_estimate.hpp"
#include "rotkit/legoland/distortion.hpp"
#include "rotkit/legoland/estimate.hpp"
#include "rotkit/legoland/estimator.hpp"
#include "rotkit/legoland/gravity.hpp"
#include "rotkit/legoland/grouping.hpp"
#include "rotkit/legoland/horizon.hpp"
#include "rotkit/legoland/line_refit.hpp"
#include "rotkit/legoland/segment_joining.hpp"
#include "rotkit/legoland/self_calibration.hpp"
#include "rotkit/legoland/sphere_clustering.hpp"
#include "rotkit/legoland/tracker.hpp"
#include "rotkit/legoland/tolerances.hpp"
#include "rotkit/legoland/upright.hpp"
#include "rotkit/legoland/vanishing_points.hpp"
