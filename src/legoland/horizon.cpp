// rotkit::legoland_precompiled: the double versions of horizon.hpp, compiled once
// (the precompiled mode; README, "Compile time"). This file includes its
// header alone, so it also checks that the header's templates instantiate on
// their own.
#include <rotkit/legoland/horizon.hpp>

ROTKIT_LEGOLAND_HORIZON_INSTANTIATIONS()
