#pragma once
// rotkit — closed-form and iterative estimators of rotations (Förstner 1999,
// sec. 3), each with an uncertainty. This umbrella includes one header per
// part: orthonormalize.hpp (3.1), means.hpp (3.2), alignment.hpp (3.3: by
// SVD, quaternions and Cayley vectors, and the shortest-arc rotation) and
// absolute_orientation.hpp (point sets).
//
// Covariances (the paper's outlook asks for them; rotkit gives them) describe
// the estimate's error, estimate minus truth. For a rotation that is the
// small vector δ on the left, R̂ = exp([δ]×) R_true, δ in the target frame
// (the frame of y in y = R x); its 3×3 covariance is also that of −δ, i.e.
// of R_true = exp([δ]×) R̂. Joint covariances (align_points) use the same
// δ beside translation and scale errors t̂ − t, ŝ − s. For the right-hand
// error ε (R̂ = R_true exp([ε]×)) use R̂ᵀ Σ R̂.
//
// Weights w_i ≥ 0 are relative precisions (inverse variances up to a common
// factor); that factor, the variance of unit weight, is estimated from the
// residuals, so covariances need no a-priori noise level. Empty weights mean
// all ones.

#include "rotkit/absolute_orientation.hpp"
#include "rotkit/alignment.hpp"
#include "rotkit/means.hpp"
#include "rotkit/orthonormalize.hpp"
