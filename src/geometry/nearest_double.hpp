#pragma once
// Rounding of exact coordinates to doubles (only for the CGAL translation units).
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>

namespace cutcell::geometry::detail {

// The double nearest to v's exact value (ties to the lower); +0 for zero. Not CGAL::to_double:
// that rounds the lazy number's current interval, whose width depends on whether some earlier
// predicate happened to force the exact value, and that depends on the order the corefinement
// visited things in, which follows heap addresses: the same union rounded differently from run
// to run.
double nearest_double(const CGAL::Exact_predicates_exact_constructions_kernel::FT& v);

}  // namespace cutcell::geometry::detail
