#include "geometry/predicates.hpp"

#include <gmpxx.h>

#include <atomic>
#include <cfloat>
#include <cmath>

namespace cutcell::geometry {
namespace {

using filter::kTiny;
using filter::sign_of;

int sign_of(const mpq_class& q) { return sgn(q); }

// x = b - a, and whether it is exact (Knuth's two-sum error is zero).
bool exact_difference(double b, double a, double& x) {
  x = b - a;
  const double bv = b - x, av = x + bv;
  return (b - av) + (bv - a) == 0;
}
// p = x * y, and whether it is exact (away from underflow, where the residual could vanish).
bool exact_product(double x, double y, double& p) {
  p = x * y;
  return (x == 0 || y == 0 || std::abs(p) > kTiny) && std::fma(x, y, -p) == 0;
}

int orient2d_exact(double ax, double ay, double bx, double by, double cx, double cy) {
  // Without GMP when both products are doubles: axis-parallel and grid-aligned input, where the
  // determinant is exactly zero and the filter cannot decide, is mostly like that.
  double u, v, w, z, left, right;
  if (exact_difference(bx, ax, u) && exact_difference(cy, ay, v) && exact_difference(by, ay, w) && exact_difference(cx, ax, z) &&
      exact_product(u, v, left) && exact_product(w, z, right))
    return (left > right) - (left < right);
  mpq_class det = (mpq_class(bx) - ax) * (mpq_class(cy) - ay) - (mpq_class(by) - ay) * (mpq_class(cx) - ax);
  return sign_of(det);
}

int orient3d_exact(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  mpq_class u[3], v[3], w[3];
  for (int i = 0; i < 3; ++i) {
    u[i] = mpq_class(b[i]) - a[i];
    v[i] = mpq_class(c[i]) - a[i];
    w[i] = mpq_class(d[i]) - a[i];
  }
  mpq_class det = (u[1] * v[2] - u[2] * v[1]) * w[0] + (u[2] * v[0] - u[0] * v[2]) * w[1] +
                  (u[0] * v[1] - u[1] * v[0]) * w[2];
  return sign_of(det);
}

// The leading non-zero coefficient decides a sign that is exactly zero before perturbation.
int first_nonzero(int s0, int s1, int s2 = 0) { return s0 ? s0 : (s1 ? s1 : s2); }

}  // namespace

namespace {
// Process-wide tallies only: no behaviour depends on them.
std::atomic<std::uint64_t> g_filtered{0}, g_exact{0};
struct ThreadCounts {
  std::uint64_t filtered = 0, exact = 0;
  ~ThreadCounts() {
    g_filtered += filtered;
    g_exact += exact;
  }
};
thread_local ThreadCounts t_counts;
}  // namespace

std::uint64_t thread_exact_count() { return t_counts.exact; }

PredicateCounts predicate_counts() { return {g_filtered.load() + t_counts.filtered, g_exact.load() + t_counts.exact}; }

PlaneFilter::PlaneFilter(const Vec3& a, const Vec3& b, const Vec3& c) : a_(a) {
  const Vec3 u = b - a, v = c - a;
  m_ = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  abs_ = {std::abs(u[1] * v[2]) + std::abs(u[2] * v[1]), std::abs(u[2] * v[0]) + std::abs(u[0] * v[2]),
          std::abs(u[0] * v[1]) + std::abs(u[1] * v[0])};
}

int orient3d_filtered(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) { return PlaneFilter(a, b, c).side(d); }

namespace {
// The exact fallback out of line, so that the filter inlines where orient2d is hot (the line walk
// calls it three times a line and triangle; as a call it was a quarter of the walk).
[[gnu::noinline]] int orient2d_by_expansions(double ax, double ay, double bx, double by, double cx, double cy) {
  ++t_counts.exact;
  return orient2d_exact(ax, ay, bx, by, cx, cy);
}
[[gnu::always_inline]] inline int orient2d_inline(double ax, double ay, double bx, double by, double cx, double cy) {
  if (const int s = orient2d_filtered(ax, ay, bx, by, cx, cy); s != kUndecided) {
    ++t_counts.filtered;
    return s;
  }
  return orient2d_by_expansions(ax, ay, bx, by, cx, cy);
}
}  // namespace

int orient2d(double ax, double ay, double bx, double by, double cx, double cy) { return orient2d_inline(ax, ay, bx, by, cx, cy); }

int orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const int s = orient3d_filtered(a, b, c, d);
  if (s != kUndecided) {
    ++t_counts.filtered;
    return s;
  }
  ++t_counts.exact;
  return orient3d_exact(a, b, c, d);
}

int edge_point_side(const Vec3& v0, const Vec3& v1, int a, double A, int c, double C) {
  // E_c - C' = N / d_a with N = N0 + e_c*d_a - e_a*d_c and N0 = -orient2d((v0a,v0c),(v1a,v1c),(A,C)).
  const int sa = sign_of(v1[a] - v0[a]);  // exact: v0 and v1 are on opposite sides of a = A'
  const int sc = sign_of(v1[c] - v0[c]);  // sign of a difference of doubles is exact
  int n = -orient2d(v0[a], v0[c], v1[a], v1[c], A, C);
  if (n == 0) n = a < c ? first_nonzero(-sc, sa) : sa;  // the lower axis has the larger shift
  return n * sa;
}

std::array<std::int8_t, 3> normal_signs(const Vec3& p0, const Vec3& p1, const Vec3& p2) {
  return {std::int8_t(orient2d(p0[1], p0[2], p1[1], p1[2], p2[1], p2[2])),
          std::int8_t(orient2d(p0[2], p0[0], p1[2], p1[0], p2[2], p2[0])),
          std::int8_t(orient2d(p0[0], p0[1], p1[0], p1[1], p2[0], p2[1]))};
}

int line_point_side(const Vec3& p0, const Vec3& p1, const Vec3& p2, const std::array<std::int8_t, 3>& ns, int a,
                    double A, int b, double B, double C) {
  const int c = 3 - a - b;
  Vec3 node;
  node[a] = A;
  node[b] = B;
  node[c] = C;
  // D' = n.(node' - p0) = D0 - n_x e - n_y e^2 - n_z e^3, and node' - P' = (C' - P_c) e_c.
  int d = orient3d(p0, p1, p2, node);
  if (d == 0) d = -first_nonzero(ns[0], ns[1], ns[2]);
  return -d * ns[c];
}

int line_pierces_triangle(const Vec3& p0, const Vec3& p1, const Vec3& p2, const std::array<std::int8_t, 3>& ns, int d,
                          double B, double C) {
  const int u = next_axis(d), v = next_axis(u);
  const int area = ns[d];
  if (area == 0) return 0;  // the triangle is parallel to the line
  const Vec3* p[3] = {&p0, &p1, &p2};
  for (int e = 0; e < 3; ++e) {
    const Vec3& s = *p[e];
    const Vec3& t = *p[(e + 1) % 3];
    // O = O0 - (t_u - s_u) e_v + (t_v - s_v) e_u for the point (B - e_u, C - e_v).
    int o = orient2d_inline(s[u], s[v], t[u], t[v], B, C);
    if (o == 0) {
      const int du = sign_of(t[u] - s[u]), dv = sign_of(t[v] - s[v]);
      o = u < v ? first_nonzero(dv, -du) : first_nonzero(-du, dv);
    }
    if (o != area) return 0;
  }
  return area;
}

}  // namespace cutcell::geometry
