// rotkit::legoland_precompiled: the double versions of atlanta.hpp, compiled once
// (the precompiled mode; README, "Compile time"). This file includes its
// header alone, so it also checks that the header's templates instantiate on
// their own.
#include <rotkit/legoland/atlanta.hpp>

ROTKIT_LEGOLAND_ATLANTA_INSTANTIATIONS()
