#pragma once
// rotkit — umbrella header: representations, Rotation, composition, finite
// groups and estimators. Eigen only. The conventions: the README's "Conventions".

#include "rotkit/compose.hpp"
#include "rotkit/constants.hpp"
#include "rotkit/errors.hpp"
#include "rotkit/estimators.hpp"
#include "rotkit/groups.hpp"
#include "rotkit/representations.hpp"
#include "rotkit/rotation.hpp"
#include "rotkit/tolerances.hpp"
