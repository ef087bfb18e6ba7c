#pragma once
// Exact predicates with the symbolic perturbation of DESIGN.md: the grid is shifted by
// (-e, -e^2, -e^3), so no input point lies on a grid plane, line or node and every decision has a
// definite answer that all stages share. Each predicate is a floating-point filter (Shewchuk's
// error bounds) with an exact GMP rational fallback; inputs are doubles, so the fallback is exact.
#include <cutcell/notation.hpp>

#include <cfloat>
#include <cmath>


namespace cutcell::geometry {

// How often the filter decided and how often the exact fallback ran (for summary.json). Counted
// per thread (a shared atomic in this hot path would stop two threads from scaling) and summed
// when a worker thread ends; the total covers the calling thread and every finished worker.
struct PredicateCounts {
  std::uint64_t filtered = 0, exact = 0;
};
PredicateCounts predicate_counts();
// Exact fallbacks run so far on the calling thread (to flag the cells that needed them).
std::uint64_t thread_exact_count();

// sign((b-a) x (c-a)) for 2D points given as (x, y) pairs: +1 counter-clockwise, 0 collinear.
int orient2d(double ax, double ay, double bx, double by, double cx, double cy);
// sign(((b-a) x (c-a)) . (d-a)): the side of d relative to the plane through a, b, c.
int orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);
// The same signs from the floating-point filter alone, kUndecided where it cannot tell (no exact
// fallback, not counted): for tests that have a cheaper way out than exact arithmetic.
inline constexpr int kUndecided = 2;
inline int orient2d_filtered(double ax, double ay, double bx, double by, double cx, double cy);  // defined below
int orient3d_filtered(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);
// orient3d_filtered for one plane (a, b, c) and many points d, its cross product computed once.
class PlaneFilter {
 public:
  PlaneFilter(const Vec3& a, const Vec3& b, const Vec3& c);
  int side(const Vec3& d) const;

 private:
  Vec3 a_, m_, abs_;
};

// The filters' constants and the filters themselves inline: the self-intersection test calls them
// a few times a pair, and as calls into another file they were a fifth of its time.
namespace filter {
inline constexpr double kEps = DBL_EPSILON / 2;  // unit round-off
// Shewchuk's first-stage bounds, doubled for margin.
inline constexpr double kOrient2dBound = 2 * (3.0 + 16.0 * kEps) * kEps;
inline constexpr double kOrient3dBound = 2 * (7.0 + 56.0 * kEps) * kEps;
inline constexpr double kTiny = 1e-250;  // below this products may be subnormal: go exact
inline int sign_of(double x) { return (x > 0) - (x < 0); }
}  // namespace filter

inline int orient2d_filtered(double ax, double ay, double bx, double by, double cx, double cy) {
  const double left = (bx - ax) * (cy - ay);
  const double right = (by - ay) * (cx - ax);
  const double det = left - right;
  const double sum = std::abs(left) + std::abs(right);
  return std::abs(det) > filter::kOrient2dBound * sum && sum > filter::kTiny ? filter::sign_of(det) : kUndecided;
}

inline int PlaneFilter::side(const Vec3& d) const {
  const Vec3 w = d - a_;
  const double det = m_[0] * w[0] + m_[1] * w[1] + m_[2] * w[2];
  const double perm = abs_[0] * std::abs(w[0]) + abs_[1] * std::abs(w[1]) + abs_[2] * std::abs(w[2]);
  return std::abs(det) > filter::kOrient3dBound * perm && perm > filter::kTiny ? filter::sign_of(det) : kUndecided;
}

// Side of the perturbed plane (axis q, value Q) a triangle corner lies on: +1 when coord >= Q.
inline int corner_side(double coord, double Q) { return coord >= Q ? 1 : -1; }

// Sign of (E_c - C') for E = segment v0-v1 intersected with the perturbed plane a = A', where
// v0 and v1 lie on opposite sides of that plane and c != a.
int edge_point_side(const Vec3& v0, const Vec3& v1, int a, double A, int c, double C);

// Exact signs of the components of the normal (p1-p0) x (p2-p0); computed once per triangle,
// since triangles parallel to an axis make these exactly zero, which only the exact stage decides.
std::array<std::int8_t, 3> normal_signs(const Vec3& p0, const Vec3& p1, const Vec3& p2);

// Sign of (P_c - C') for P = plane of triangle (p0,p1,p2) intersected with the perturbed grid
// line (a = A', b = B'), a != b, c the third axis. The line must not be parallel to the triangle.
// `ns` are the triangle's normal_signs.
int line_point_side(const Vec3& p0, const Vec3& p1, const Vec3& p2, const std::array<std::int8_t, 3>& ns, int a,
                    double A, int b, double B, double C);

// Whether the perturbed grid line along axis d at (d1 = B', d2 = C'), d1 = d+1, d2 = d+2, pierces
// triangle (p0,p1,p2). Returns 0 when it misses, else the sign of the triangle normal's d component.
int line_pierces_triangle(const Vec3& p0, const Vec3& p1, const Vec3& p2, const std::array<std::int8_t, 3>& ns, int d,
                          double B, double C);

}  // namespace cutcell::geometry
