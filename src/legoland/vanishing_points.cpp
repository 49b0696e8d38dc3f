// rotkit::legoland_precompiled: the double versions of vanishing_points.hpp, compiled once
// (the precompiled mode; README, "Compile time"). This file includes its
// header alone, so it also checks that the header's templates instantiate on
// their own.
#include <rotkit/legoland/vanishing_points.hpp>

ROTKIT_LEGOLAND_VANISHING_POINTS_INSTANTIATIONS()
