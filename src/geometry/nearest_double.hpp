#pragma once
// Rounding of exact coordinates to doubles (only for the CGAL translation units).
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>

#include <array>
#include <optional>

namespace cutcell::geometry::detail {

// The double nearest to v's exact value (ties to the lower); +0 for zero. Not CGAL::to_double:
// that rounds the lazy number's current interval, whose width depends on whether some earlier
// predicate happened to force the exact value, and that depends on the order the corefinement
// visited things in, which follows heap addresses: the same union rounded differently from run
// to run.
double nearest_double(const CGAL::Exact_predicates_exact_constructions_kernel::FT& v);

// A point's nearest doubles, where known already, and the doubles round each coordinate (CGAL's
// interval of it once its exact value is known: interval_volume() takes those).
struct NearestPoint {
  std::array<double, 3> at{}, lo{}, hi{};
  bool known = false;
};

// The nearest doubles (as nearest_double gives them) of the point where the line through p and q
// meets the plane through a, b and c, from the exact points' doubles; none where a coordinate is
// not a double (a constructed point) or the line is parallel to the plane. The corefinement's new
// points are such intersections of an edge and a face: their exact values by CGAL's lazy numbers
// took 7 us a point on the casting set (GMP rationals, normalised at every step), these take
// integers of one common scale and one rational a coordinate.
std::optional<NearestPoint> nearest_line_plane_point(const CGAL::Exact_predicates_exact_constructions_kernel::Point_3& p,
                                                     const CGAL::Exact_predicates_exact_constructions_kernel::Point_3& q,
                                                     const CGAL::Exact_predicates_exact_constructions_kernel::Point_3& a,
                                                     const CGAL::Exact_predicates_exact_constructions_kernel::Point_3& b,
                                                     const CGAL::Exact_predicates_exact_constructions_kernel::Point_3& c);

}  // namespace cutcell::geometry::detail
