// rotkit::legoland_precompiled: the double versions of grouping.hpp, compiled once
// (the precompiled mode; README, "Compile time"). This file includes its
// header alone, so it also checks that the header's templates instantiate on
// their own.
#include <rotkit/legoland/grouping.hpp>

ROTKIT_LEGOLAND_GROUPING_INSTANTIATIONS()
