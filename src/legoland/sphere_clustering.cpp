// rotkit::legoland_precompiled: the double versions of sphere_clustering.hpp, compiled once
// (the precompiled mode; README, "Compile time"). This file includes its
// header alone, so it also checks that the header's templates instantiate on
// their own.
#include <rotkit/legoland/sphere_clustering.hpp>

ROTKIT_LEGOLAND_SPHERE_CLUSTERING_INSTANTIATIONS()
