#pragma once
// The interaction range of a pair (docs/physics.md, "Pairs and ranges"): the centre distance
// below which a listed pair interacts at all (lubrication, contact, repulsion). Radii a0, a1
// and the outer lubrication gap xi_max (lub_max_gap): for radius ratios within (1/2, 2) the
// range is (2 + xi_max) (a0 + a1)/2, otherwise a0 + a1 + xi_max min(a0, a1) (LF_DEM's
// calcLubricationRange). The one formula: the neighbour list, the term kernels and the
// resistance build all call this.
#include "kernels/compat.hpp"

namespace lfdem {

KOKKOS_INLINE_FUNCTION double interaction_range(double a0, double a1, double lub_max_gap) {
  const double ratio = a0 / a1;
  if (ratio > 0.5 && ratio < 2.0) return (2.0 + lub_max_gap) * 0.5 * (a0 + a1);
  return a0 + a1 + lub_max_gap * (a0 < a1 ? a0 : a1);
}

// A listed pair interacts (any term) only when its current distance is below the range.
KOKKOS_INLINE_FUNCTION bool pair_in_range(double dist, double a0, double a1, double lub_max_gap) {
  return dist < interaction_range(a0, a1, lub_max_gap);
}

}  // namespace lfdem
