// Union of intersecting bodies (the paper's "Union" step): corefinement with CGAL's exact kernel
// (of the faces near the contact, see contact_union.hpp) where its preconditions hold, Nef
// polyhedra otherwise (it was measured 50x slower here, so it is the fallback). Disjoint bodies
// are left alone.
#include <cutcell/error.hpp>
#include <cutcell/geometry.hpp>
#include <cutcell/parallel.hpp>

#include "geometry/cgal_mesh.hpp"
#include "geometry/contact_union.hpp"
#include "geometry/disjoint_sets.hpp"
#include "geometry/nearest_double.hpp"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Nef_polyhedron_3.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/intersection.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/repair_degeneracies.h>
#include <CGAL/Polygon_mesh_processing/triangulate_faces.h>
#include <CGAL/Surface_mesh.h>
#include <gmpxx.h>
#include <CGAL/boost/graph/convert_nef_polyhedron_to_polygon_mesh.h>

#include <algorithm>
#include <functional>
#include <map>
#include <climits>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <optional>
#include <set>
#include <stdexcept>
#include <tuple>

namespace cutcell::geometry {
namespace PMP = CGAL::Polygon_mesh_processing;

namespace {
// The double nearest to an exact rational (ties to the lower), and the interval round it.
template <class Q>
double nearest_of_exact(const Q& e, std::pair<double, double>* around = nullptr) {
  const auto [lo, hi] = CGAL::to_interval(e);  // tight: hi is lo's successor or lo itself
  if (around) *around = {lo, hi};
  if (lo == hi) return lo + 0.0;
  const Q mid = (Q(lo) + Q(hi)) / 2;
  return (e > mid ? hi : lo) + 0.0;
}
}  // namespace

double detail::nearest_double(const CGAL::Exact_predicates_exact_constructions_kernel::FT& v) {
  // A point interval holds the exact value whatever the history (input points are all such), and
  // the exact value costs a GMP number and a lock: about 0.2 s on the casting set.
  if (const auto [lo, hi] = CGAL::to_interval(v); lo == hi) return lo + 0.0;
  return nearest_of_exact(CGAL::exact(v));
}

std::optional<detail::NearestPoint> detail::nearest_line_plane_point(const CGAL::Exact_predicates_exact_constructions_kernel::Point_3& p,
                                                                      const CGAL::Exact_predicates_exact_constructions_kernel::Point_3& q,
                                                                      const CGAL::Exact_predicates_exact_constructions_kernel::Point_3& a,
                                                                      const CGAL::Exact_predicates_exact_constructions_kernel::Point_3& b,
                                                                      const CGAL::Exact_predicates_exact_constructions_kernel::Point_3& c) {
  using Q = std::decay_t<decltype(CGAL::exact(p.x()))>;  // GMP rationals
  static_assert(std::is_same_v<Q, mpq_class>, "the exact kernel's rationals are gmpxx's (CGAL_USE_GMPXX)");
  using Z = mpz_class;
  // The coordinates as doubles (each point interval is exact), then as integers of one scale 2^low.
  std::array<std::array<double, 3>, 5> d{};
  const std::array<const CGAL::Exact_predicates_exact_constructions_kernel::Point_3*, 5> points{&p, &q, &a, &b, &c};
  int low = INT_MAX;
  for (int k = 0; k < 5; ++k)
    for (int i = 0; i < 3; ++i) {
      const auto [lo, hi] = CGAL::to_interval((*points[k])[i]);
      if (lo != hi || !std::isfinite(lo)) return std::nullopt;
      d[k][i] = lo;
      if (lo != 0) {
        int e = 0;
        std::frexp(lo, &e);
        low = std::min(low, e - 53);
      }
    }
  if (low == INT_MAX) low = 0;
  const auto integer = [&](double x) {
    if (x == 0) return Z(0);
    int e = 0;
    const double f = std::frexp(x, &e);
    Z z(static_cast<long>(std::ldexp(f, 53)));  // exact: 53 bits
    return Z(z << (e - 53 - low));
  };
  std::array<std::array<Z, 3>, 5> z;
  for (int k = 0; k < 5; ++k)
    for (int i = 0; i < 3; ++i) z[k][i] = integer(d[k][i]);
  std::array<Z, 3> u, v, n, pa, pq;
  for (int i = 0; i < 3; ++i) u[i] = z[3][i] - z[2][i], v[i] = z[4][i] - z[2][i], pa[i] = z[2][i] - z[0][i], pq[i] = z[1][i] - z[0][i];
  for (int i = 0; i < 3; ++i) n[i] = u[(i + 1) % 3] * v[(i + 2) % 3] - u[(i + 2) % 3] * v[(i + 1) % 3];
  const Z num = n[0] * pa[0] + n[1] * pa[1] + n[2] * pa[2], den = n[0] * pq[0] + n[1] * pq[1] + n[2] * pq[2];
  if (den == 0) return std::nullopt;
  NearestPoint out;
  out.known = true;
  for (int i = 0; i < 3; ++i) {
    // p + t (q - p), t = num / den, in units of 2^low
    Z top = z[0][i] * den + num * pq[i], bottom = den;
    if (low > 0) top <<= low;
    else bottom <<= -low;
    Q x(top, bottom);
    x.canonicalize();
    std::pair<double, double> around;
    out.at[i] = nearest_of_exact(x, &around);
    out.lo[i] = around.first, out.hi[i] = around.second;
  }
  return out;
}

namespace {

using EK = CGAL::Exact_predicates_exact_constructions_kernel;
using ExactMesh = CGAL::Surface_mesh<EK::Point_3>;
using Nef = CGAL::Nef_polyhedron_3<EK>;

// Per corner of `m` (3t + c), the number of its fan of triangles round its vertex, in the order of
// the fans' first corners: a vertex with a fan 1 is where two or more fans meet at a point only (a
// pinched body, such as two cubes sharing a corner, which check_topology accepts).
std::vector<std::uint32_t> fans_of_corners(const TriangleMesh& m) {
  const std::size_t n = m.vertices.size();
  std::vector<std::uint32_t> start(n + 1, 0), corners(3 * m.triangles.size()), fan(corners.size(), 0);
  for (const Tri& t : m.triangles)
    for (const auto v : t) ++start[v + 1];
  for (std::size_t v = 0; v < n; ++v) start[v + 1] += start[v];
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::uint32_t k = 0; k < corners.size(); ++k) corners[fill[m.triangles[k / 3][k % 3]]++] = k;  // in triangle order
  }
  std::vector<std::uint32_t> parent, number;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> neighbours;  // (other end of an edge at v, index among v's corners)
  for (std::size_t v = 0; v < n; ++v) {
    const std::uint32_t first = start[v], count = start[v + 1] - first;
    parent.resize(count);
    std::iota(parent.begin(), parent.end(), 0u);
    neighbours.clear();
    for (std::uint32_t i = 0; i < count; ++i) {
      const std::uint32_t k = corners[first + i];
      for (int d = 1; d <= 2; ++d) neighbours.push_back({m.triangles[k / 3][(k % 3 + d) % 3], i});
    }
    std::sort(neighbours.begin(), neighbours.end());
    for (std::size_t i = 1; i < neighbours.size(); ++i)
      if (neighbours[i].first == neighbours[i - 1].first) join(parent, neighbours[i].second, neighbours[i - 1].second);
    number.assign(count, UINT32_MAX);  // per fan (by its root)
    std::uint32_t fans = 0;
    for (std::uint32_t i = 0; i < count; ++i) {
      std::uint32_t& f = number[find_root(parent, i)];
      if (f == UINT32_MAX) f = fans++;
      fan[corners[first + i]] = f;
    }
  }
  return fan;
}

// The first vertex where two or more fans of triangles meet at a point only, if any.
std::optional<std::uint32_t> first_pinched_vertex(const TriangleMesh& m) {
  const auto fan = fans_of_corners(m);
  std::optional<std::uint32_t> first;
  for (std::size_t k = 0; k < fan.size(); ++k)
    if (fan[k] > 0 && (!first || m.triangles[k / 3][k % 3] < *first)) first = m.triangles[k / 3][k % 3];
  return first;
}

// The mesh with a copy of each pinched vertex for each fan but its first, so that a halfedge mesh
// can hold it.
TriangleMesh with_fans_apart(const TriangleMesh& m) {
  const auto fan = fans_of_corners(m);
  TriangleMesh out = m;
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> copy;  // (vertex, fan) -> its copy
  std::vector<std::pair<std::uint32_t, std::uint32_t>> order;  // (vertex, corner) of the corners in a later fan
  for (std::uint32_t k = 0; k < fan.size(); ++k)
    if (fan[k] > 0) order.push_back({m.triangles[k / 3][k % 3], k});
  std::sort(order.begin(), order.end());
  for (const auto& [v, k] : order) {
    const auto [it, added] = copy.try_emplace({v, fan[k]}, std::uint32_t(out.vertices.size()));
    if (added) out.vertices.push_back(m.vertices[v]);
    out.triangles[k / 3][k % 3] = it->second;
  }
  return out;
}

ExactMesh to_exact(const TriangleMesh& m) { return detail::halfedge_mesh<ExactMesh>(m); }

// Each triangle from its smallest vertex (orientation kept), the triangles sorted, facets numbered
// in that order.
void number_canonically(TriangleMesh& m) {
  for (Tri& t : m.triangles) std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
  std::sort(m.triangles.begin(), m.triangles.end());
  m.facet.resize(m.triangles.size());
  std::iota(m.facet.begin(), m.facet.end(), 1u);
}

// The mesh of `sm`'s faces on `points` (one a vertex of sm), equal points welded into one vertex,
// numbered canonically; faces that weld collapses are dropped.
template <class Mesh>
TriangleMesh welded(const std::vector<Vec3>& points, const Mesh& sm) {
  TriangleMesh m;
  m.vertices.reserve(sm.number_of_vertices());
  for (auto v : sm.vertices()) m.vertices.push_back(points[v.idx()]);  // not those of removed vertices
  std::sort(m.vertices.begin(), m.vertices.end());
  m.vertices.erase(std::unique(m.vertices.begin(), m.vertices.end()), m.vertices.end());
  std::vector<std::uint32_t> index(points.size());
  for (auto v : sm.vertices())
    index[v.idx()] = std::uint32_t(std::lower_bound(m.vertices.begin(), m.vertices.end(), points[v.idx()]) - m.vertices.begin());
  for (auto f : sm.faces()) {
    Tri t{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) t[k++] = index[v.idx()];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    m.triangles.push_back(t);
  }
  number_canonically(m);
  return m;
}

// The exact result's points rounded to doubles, by vertex index (removed vertices included). Then
// welded() welds equal points again, in a canonical order: vertices sorted by coordinates, each
// triangle starting at its smallest vertex, triangles sorted. The corefinement's own order of
// vertices and faces follows the heap's layout (the same triangles came out in another order after
// other allocations, or with longer input paths), and the order decides the facet numbers, the
// order of a cell's body faces and the last digits of sums.
// Forces every exact point, so that the intervals interval_volume() then sees are the tight ones,
// except those `known` holds (the corefinement's edges through faces: see union_group). The exact
// values are forced on all threads: CGAL's lazy numbers evaluate each node of their
// history once, under a once-flag (CGAL_HAS_THREADS), and the value does not depend on who
// evaluated it. Casting set: the rounding 29 -> 13 ms on two threads.
// A mesh with removed elements (a corefinement's result in place) is taken as it is: collecting the
// garbage took 8 ms on the casting set.
std::vector<Vec3> rounded_points(const ExactMesh& sm, const std::vector<detail::NearestPoint>& known, Threads threads) {
  std::vector<Vec3> rounded(sm.num_vertices());
  const bool with_known = known.size() == sm.num_vertices();
  const auto bounds = chunk_bounds(rounded.size(), 2048);
  parallel_for(bounds.size() - 1, threads, [&](std::size_t c) {
    for (std::size_t i = bounds[c]; i < bounds[c + 1]; ++i) {
      const ExactMesh::Vertex_index v{std::uint32_t(i)};
      if (sm.is_removed(v)) continue;
      if (with_known && known[i].known) {
        rounded[i] = {known[i].at[0], known[i].at[1], known[i].at[2]};
        continue;
      }
      const auto& p = sm.point(v);
      rounded[i] = {detail::nearest_double(p.x()), detail::nearest_double(p.y()), detail::nearest_double(p.z())};
    }
  });
  return rounded;  // nearest_double gives no -0, so equal points compare equal in welded()
}

// The ulps of the largest coordinate within which mend_rounding_slivers() mends: rounding moves a
// point by at most half of one, a sliver folds when its exact height is below about one, and no
// shape a casting's engineer draws is within 2e-15 of its size of degenerate.
constexpr int kSliverUlps = 8;

std::size_t collinear_triangles(const TriangleMesh& m) {
  return std::size_t(std::count_if(m.triangles.begin(), m.triangles.end(), [&](const Tri& t) {
    const auto p = [&](int k) { return detail::Kernel::Point_3(m.vertices[t[k]][0], m.vertices[t[k]][1], m.vertices[t[k]][2]); };
    return CGAL::collinear(p(0), p(1), p(2));
  }));
}

// Exactly collinear triangles the mends left (a strip of them along one line, where each flip
// meets another flat triangle): CGAL's repair collapses and flips them with exact predicates.
// Returns how many there were.
std::size_t remove_collinear_triangles(TriangleMesh& m) {
  const std::size_t collinear = collinear_triangles(m);
  if (collinear == 0) return 0;
  detail::SurfaceMesh sm = detail::to_surface_mesh(m);
  PMP::remove_degenerate_faces(sm);
  sm.collect_garbage();
  std::vector<Vec3> points;
  for (auto v : sm.vertices()) points.push_back({sm.point(v).x(), sm.point(v).y(), sm.point(v).z()});
  m = welded(points, sm);
  return collinear;
}

// Mends the slivers rounding made (see mend_rounding_slivers) and numbers the result again.
SliverMends mend_slivers(TriangleMesh& m) {
  double largest = 0;
  for (const auto& v : m.vertices) largest = std::max({largest, std::abs(v[0]), std::abs(v[1]), std::abs(v[2])});
  const double ulp = std::nextafter(largest, INFINITY) - largest;
  SliverMends mends = mend_rounding_slivers(m, kSliverUlps * ulp);
  if (mends.merged || mends.flipped) number_canonically(m);
  mends.removed = remove_collinear_triangles(m);
  return mends;
}

// Whether two vertices of the mesh are at the same point.
bool has_pinched_vertex(const ExactMesh& sm) {
  std::vector<EK::Point_3> points;
  points.reserve(sm.number_of_vertices());
  for (auto v : sm.vertices()) points.push_back(sm.point(v));
  std::sort(points.begin(), points.end());
  return std::adjacent_find(points.begin(), points.end()) != points.end();
}

Nef nef_of(const Body& b) {
  ExactMesh sm = to_exact(b.mesh);
  return Nef(sm);
}

// The union by Nef polyhedra; none when it is not a 2-manifold (bodies touching along an edge or
// at a point outside the others' volumes): CGAL's conversion of such a one to a mesh gives holes
// at the contact, or crashes.
std::optional<ExactMesh> union_by_nef(const std::vector<const Body*>& group) {
  Nef result;
  for (const Body* b : group) result += nef_of(*b);
  if (!result.is_simple()) return std::nullopt;
  ExactMesh out;
  CGAL::convert_nef_polyhedron_to_polygon_mesh(result, out, /*triangulate_all_faces=*/true);
  return out;
}

// Whether two bodies only touch (their regularised intersection, the closure of the common
// interior, is empty: they share at most faces, edges or points).
bool only_touch(const Body& a, const Body& b) { return (nef_of(a) * nef_of(b)).regularization().is_empty(); }

// Which bodies of a group meet (touch, cross or hold one another), by their index in the group.
using Meets = std::vector<std::vector<std::uint8_t>>;

// Bodies that pairwise do not meet bound, side by side, exactly the union of their volumes, so one
// mesh holding all of them is a valid operand of a corefinement and joining them costs nothing.
// Greedy colouring, the largest bodies first: each body joins the first class none of whose bodies
// it meets. On the casting set the four bosses, the sprue, the ribs and the gates make one class
// and the plate and the runner another: one corefinement of 58,000 + 24 triangles instead of
// thirteen (two of them between bosses that do not meet, each a full pass over both).
std::vector<std::vector<std::size_t>> disjoint_classes(const std::vector<const Body*>& group, const Meets& meets) {
  std::vector<std::size_t> order(group.size());
  std::iota(order.begin(), order.end(), std::size_t(0));
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return group[a]->mesh.triangles.size() > group[b]->mesh.triangles.size(); });
  std::vector<std::vector<std::size_t>> classes;
  for (const std::size_t b : order) {
    auto fits = [&](const std::vector<std::size_t>& c) { return std::none_of(c.begin(), c.end(), [&](std::size_t o) { return meets[b][o]; }); };
    const auto it = std::find_if(classes.begin(), classes.end(), fits);
    if (it == classes.end()) classes.push_back({b});
    else it->push_back(b);
  }
  for (auto& c : classes) std::sort(c.begin(), c.end());  // input order inside a class
  return classes;
}

// The members as one mesh, built at once: appending each body's mesh to the others' copied every
// face again.
ExactMesh to_exact(const std::vector<const Body*>& group, const std::vector<std::size_t>& members) {
  TriangleMesh all;
  for (const std::size_t b : members) {
    const TriangleMesh& m = group[b]->mesh;
    const auto offset = std::uint32_t(all.vertices.size());
    all.vertices.insert(all.vertices.end(), m.vertices.begin(), m.vertices.end());
    for (const Tri& t : m.triangles) all.triangles.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  }
  return to_exact(all);
}

// Unions the classes pairwise, the two smallest first (Huffman's order): a corefinement costs
// about the size of both inputs whether or not they meet, so the large ones should take part in as
// few as possible. Two parts none of whose bodies meet are joined without one. Ties go to the
// earlier part, so the order is fixed by the input.
// `near`: per body of the group, its triangles near another body (see surface_contacts).
// `nearest`: per vertex of the union, its nearest doubles where its last corefinement knew them.
ExactMesh union_group(const std::vector<const Body*>& group, const std::vector<const std::vector<std::uint8_t>*>& near, const Meets& meets,
                      const std::function<void()>& inputs_checked, Threads threads, CoreClaims* claims, std::string& method, bool& manifold,
                      std::vector<detail::NearestPoint>& nearest) {
  nearest.clear();
  // Inputs not yet checked for self-intersections (see union_intersecting_bodies): the
  // corefinements rely on the faces they cut or compare being free of them, which are input
  // triangles near another body or pieces of them. Tested here, unless one crosses another there:
  // then CGAL tests them (and throws) itself, which took 15% of the casting set's corefinement.
  bool near_checked = true;
  for (std::size_t b = 0; b < group.size() && inputs_checked && near_checked; ++b) near_checked = free_of_crossings_among(group[b]->mesh, *near[b]);
  try {
    struct Part {
      std::size_t triangles, order;
      std::vector<std::size_t> members;
      ExactMesh mesh;
      std::vector<std::uint8_t> near;  // per face, of a part of input bodies: their `near` flags
      std::vector<detail::NearestPoint> nearest;  // per vertex, of a union near the contact as it came
    };
    std::vector<Part> parts;
    for (auto& members : disjoint_classes(group, meets)) {
      std::size_t triangles = 0;
      std::vector<std::uint8_t> near_faces;  // in the order to_exact() puts the faces
      for (const std::size_t b : members) {
        triangles += group[b]->mesh.triangles.size();
        near_faces.insert(near_faces.end(), near[b]->begin(), near[b]->end());
      }
      ExactMesh mesh = to_exact(group, members);
      parts.push_back({triangles, parts.size(), std::move(members), std::move(mesh), std::move(near_faces), {}});
    }
    std::size_t next_order = parts.size();
    auto any_meet = [&](const Part& a, const Part& b) {
      for (const std::size_t i : a.members)
        for (const std::size_t j : b.members)
          if (meets[i][j]) return true;
      return false;
    };
    // Operands that touch at a vertex give a union pinched there, which the mesh holds as two
    // vertices at one point: no valid operand of a further corefinement (a cube stack and an
    // octahedron touching one cube at a corner gave a union with holes, or a crash). Such a pair
    // waits: the pinch may lie inside another part, or be left for the last union, which may be
    // pinched (a pinched body is meshed).
    std::set<std::pair<std::size_t, std::size_t>> pinching;  // by Part::order
    while (parts.size() > 1) {
      std::sort(parts.begin(), parts.end(), [](const Part& a, const Part& b) { return std::tie(a.triangles, a.order) < std::tie(b.triangles, b.order); });
      std::size_t i = 0, j = 1;  // the two smallest, or the first pair in size order that is not waiting
      while (i + 1 < parts.size() && pinching.count({parts[i].order, parts[j].order}))
        if (++j == parts.size()) ++i, j = i + 1;
      if (i + 1 == parts.size()) throw std::runtime_error("pinched results");
      Part& a = parts[i];
      Part& b = parts[j];
      Part u{0, next_order, a.members, {}, {}, {}};
      u.members.insert(u.members.end(), b.members.begin(), b.members.end());
      if (any_meet(a, b)) {
        // Corefined near the contact only (see contact_union.hpp; casting set: 145 -> 110 ms, the
        // same triangles); where that refuses, CGAL's union decides, in place into the larger
        // operand: it then drops that one's patches inside the other and appends the other's
        // patches outside it, where a new mesh would take a copy of every face of both.
        std::optional<ExactMesh> before;  // b as it was, should the pair have to wait
        if (parts.size() > 2) before = b.mesh;
        std::vector<detail::NearestPoint> known;  // of the new mesh only: CGAL's union in place reuses vertices
        if (auto near_contact = detail::union_near_contact(a.mesh, b.mesh, !near_checked, {&a.near, &b.near}, threads, claims, &known)) {
          b.mesh = std::move(*near_contact);
        } else {
          known.clear();
          const auto guard = CGAL::parameters::throw_on_self_intersection(!near_checked);
          if (!PMP::corefine_and_compute_union(a.mesh, b.mesh, b.mesh, guard)) throw std::runtime_error("non-manifold result");
        }
        if (before && has_pinched_vertex(b.mesh)) {
          b.mesh = std::move(*before);
          pinching.insert({a.order, b.order});  // a and b stay (a corefined, which changes no shape)
          continue;
        }
        if (before) b.mesh.collect_garbage();  // an operand of a later union (a new mesh has no garbage)
        u.mesh = std::move(b.mesh);
        u.nearest = std::move(known);
      } else {
        u.mesh = std::move(a.mesh);
        u.mesh += b.mesh;
      }
      ++next_order;
      u.triangles = u.mesh.number_of_faces();
      parts.erase(parts.begin() + std::ptrdiff_t(j));
      parts.erase(parts.begin() + std::ptrdiff_t(i));
      parts.push_back(std::move(u));
    }
    method = "corefinement";
    nearest = std::move(parts.front().nearest);
    return std::move(parts.front().mesh);
  } catch (const std::exception&) {
    // Contacts along edges or vertices give non-manifold results that corefinement refuses (or a
    // self-intersecting input: Nef polyhedra are not built before the inputs have passed).
    if (inputs_checked) inputs_checked();
    method = "nef";
    auto nef = union_by_nef(group);
    manifold = nef.has_value();
    return nef ? std::move(*nef) : ExactMesh();
  }
}

// The union's volume from interval bounds of its exact points, without an exact sum (CGAL's exact
// volume took longer than the union): the midpoint of a rigorous interval whose half-width grows
// with the number of facets (3e-12 of the volume on the casting set's 46,000 facets), so two
// triangulations of the same union can differ in the last digits. Deterministic for one
// triangulation once rounded_points() has made every point's interval tight, or `known` (as
// rounded_points takes it) holds the point's interval.
double interval_volume(const ExactMesh& sm, const std::vector<detail::NearestPoint>& known) {
  const bool with_known = known.size() == sm.num_vertices();
  using I = CGAL::Interval_nt<false>;
  using Point = std::array<I, 3>;
  typename I::Protector protect;
  const auto key = [](const Point& p) { return std::tuple(p[0].inf(), p[0].sup(), p[1].inf(), p[1].sup(), p[2].inf(), p[2].sup()); };
  // Each face from its smallest corner, and the terms summed in sorted order: the sum then depends
  // on the faces only, not on the order the corefinement left them in.
  std::vector<std::pair<double, double>> terms;
  terms.reserve(sm.number_of_faces());
  for (auto f : sm.faces()) {
    std::array<Point, 3> p;
    int k = 0;
    for (auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) {
      if (with_known && known[v.idx()].known) {
        const detail::NearestPoint& n = known[v.idx()];
        p[k++] = {I(n.lo[0], n.hi[0]), I(n.lo[1], n.hi[1]), I(n.lo[2], n.hi[2])};
        continue;
      }
      const auto q = CGAL::approx(sm.point(v));
      p[k++] = {q.x(), q.y(), q.z()};
    }
    std::rotate(p.begin(), std::min_element(p.begin(), p.end(), [&](const Point& a, const Point& b) { return key(a) < key(b); }), p.end());
    const I term = p[0][0] * (p[1][1] * p[2][2] - p[1][2] * p[2][1]) + p[0][1] * (p[1][2] * p[2][0] - p[1][0] * p[2][2]) +
                   p[0][2] * (p[1][0] * p[2][1] - p[1][1] * p[2][0]);
    terms.emplace_back(term.inf(), term.sup());
  }
  std::sort(terms.begin(), terms.end());
  I six = 0;
  for (const auto& [lo, hi] : terms) six += I(lo, hi);
  return (six.inf() + six.sup()) / 12;
}

struct Bounds {
  Vec3 lo, hi;
  bool meets(const Bounds& o) const {
    for (int a = 0; a < 3; ++a)
      if (hi[a] < o.lo[a] || o.hi[a] < lo[a]) return false;
    return true;
  }
};

Bounds bounds_of(const TriangleMesh& m) {
  const auto [lo, hi] = vertex_bounds(m);
  return {lo, hi};
}

std::string format_point(const Vec3& v) {
  char text[96];
  std::snprintf(text, sizeof text, "%.17g %.17g %.17g", v[0], v[1], v[2]);
  return text;
}

std::string ids_of(const std::vector<const Body*>& group) {
  std::string ids;
  for (const Body* b : group) ids += (ids.empty() ? "" : "+") + std::to_string(b->id);
  return ids;
}

std::string mends_text(const SliverMends& m) {
  if (!m.merged && !m.flipped && !m.removed) return "";
  return "; rounding it to doubles left slivers within " + std::to_string(kSliverUlps) + " ulps of degenerate, mended by merging " +
         std::to_string(m.merged) + " vertices, flipping " + std::to_string(m.flipped) + " edges and repairing " + std::to_string(m.removed) +
         " collinear triangles";
}

}  // namespace

InputTriangles::InputTriangles(const std::vector<const TriangleMesh*>& meshes) {
  std::size_t triangles = 0;
  for (const TriangleMesh* m : meshes) triangles += m->triangles.size();
  corners_ = PositionTable(triangles / 2 + 1);
  triangles_ = IdTable<Key, KeyWords>(triangles);
  std::vector<std::uint32_t> id;
  for (const TriangleMesh* m : meshes) {
    id.resize(m->vertices.size());
    for (std::size_t v = 0; v < m->vertices.size(); ++v) id[v] = corners_.insert(m->vertices[v]);
    for (const Tri& t : m->triangles) {
      Key k{id[t[0]], id[t[1]], id[t[2]]};
      std::sort(k.begin(), k.end());
      triangles_.insert(k);
    }
  }
}

bool InputTriangles::holds(Key corners) const {
  if (corners[0] == PositionTable::kNone || corners[1] == PositionTable::kNone || corners[2] == PositionTable::kNone) return false;
  std::sort(corners.begin(), corners.end());
  return triangles_.find(corners) != triangles_.kNone;
}

bool InputTriangles::contains(const Vec3& a, const Vec3& b, const Vec3& c) const { return holds({corners_.find(a), corners_.find(b), corners_.find(c)}); }

// A vertex is in about six triangles: looked up by triangle, the corners were 5.7 ms of the casting
// set's union check, on the path its self-intersection test waits on.
std::vector<std::uint8_t> InputTriangles::changed(const TriangleMesh& mesh) const {
  std::vector<std::uint32_t> id(mesh.vertices.size());
  for (std::size_t v = 0; v < id.size(); ++v) id[v] = corners_.find(mesh.vertices[v]);
  std::vector<std::uint8_t> out(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Tri& c = mesh.triangles[t];
    out[t] = !holds({id[c[0]], id[c[1]], id[c[2]]});
  }
  return out;
}

bool any_boxes_meet(const std::vector<Body>& bodies) {
  std::vector<Bounds> bounds;
  for (const auto& b : bodies) bounds.push_back(bounds_of(b.mesh));
  for (std::size_t i = 0; i < bounds.size(); ++i)
    for (std::size_t j = i + 1; j < bounds.size(); ++j)
      if (bounds[i].meets(bounds[j])) return true;
  return false;
}

UnionReport union_intersecting_bodies(std::vector<Body>& bodies, const WarningSink& warn,
                                      Threads threads, const std::function<void()>& inputs_checked, CoreClaims* claims) {
  UnionReport report;
  if (bodies.size() < 2) return report;
  std::vector<Bounds> bounds(bodies.size());
  for (std::size_t i = 0; i < bodies.size(); ++i) bounds[i] = bounds_of(bodies[i].mesh);
  // Only bodies whose boxes meet can meet.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
  for (std::uint32_t i = 0; i < bodies.size(); ++i)
    for (std::uint32_t j = i + 1; j < bodies.size(); ++j)
      if (bounds[i].meets(bounds[j])) pairs.push_back({i, j});
  std::vector<const TriangleMesh*> inputs(bodies.size());
  for (std::size_t i = 0; i < bodies.size(); ++i) inputs[i] = &bodies[i].mesh;
  // Surfaces that meet, by our own test on the triangles near each other (CGAL's do_intersect on
  // halfedge meshes of every body took 20-45 ms on the casting set); where they do not, one body
  // may hold the other: CGAL's test of the bounded sides decides, on halfedge meshes of the two.
  SurfaceContacts contacts = surface_contacts(inputs, pairs);
  std::vector<std::uint8_t> meet = contacts.meet;
  std::vector<std::size_t> apart;
  std::vector<std::optional<detail::SurfaceMesh>> meshes(bodies.size());
  for (std::size_t k = 0; k < pairs.size(); ++k)
    if (!meet[k]) {
      apart.push_back(k);
      for (const auto i : {pairs[k].first, pairs[k].second})
        if (!meshes[i]) {
          // A halfedge mesh drops the faces of a pinched body that it cannot hold: the test runs on
          // a copy with its fans apart (CGAL's precondition that the mesh is closed failed
          // otherwise), but no union can take it (see unite).
          meshes[i] = detail::to_surface_mesh(bodies[i].mesh);
          if (meshes[i]->number_of_faces() != bodies[i].mesh.triangles.size()) meshes[i] = detail::to_surface_mesh(with_fans_apart(bodies[i].mesh));
        }
    }
  parallel_for(apart.size(), threads, [&](std::size_t a) {
    const auto [i, j] = pairs[apart[a]];
    meet[apart[a]] = PMP::do_intersect(*meshes[i], *meshes[j], CGAL::parameters::do_overlap_test_of_bounded_sides(true),
                                       CGAL::parameters::do_overlap_test_of_bounded_sides(true));
  });
  std::vector<std::pair<std::uint32_t, std::uint32_t>> meeting;  // sorted, as `pairs` is
  for (std::size_t k = 0; k < pairs.size(); ++k)
    if (meet[k]) meeting.push_back(pairs[k]);
  const auto meets_among = [&](const std::vector<std::uint32_t>& members) {
    Meets meets(members.size(), std::vector<std::uint8_t>(members.size()));
    for (std::size_t i = 0; i < members.size(); ++i)
      for (std::size_t j = i + 1; j < members.size(); ++j)
        meets[i][j] = meets[j][i] = std::binary_search(meeting.begin(), meeting.end(), std::pair(std::min(members[i], members[j]), std::max(members[i], members[j])));
    return meets;
  };
  const auto near_of = [&](const std::vector<std::uint32_t>& members) {
    std::vector<const std::vector<std::uint8_t>*> near;
    for (const auto i : members) near.push_back(&contacts.near[i]);
    return near;
  };
  const auto group_of = [&](const std::vector<std::uint32_t>& members) {
    std::vector<const Body*> group;
    for (const auto i : members) group.push_back(&bodies[i]);
    return group;
  };
  // The members' groups once the pairs that only touch are not counted as meeting, each sorted,
  // in the order of their first members.
  const auto without_touching_pairs = [&](const std::vector<std::uint32_t>& members) {
    std::vector<std::uint32_t> parent(members.size());
    std::iota(parent.begin(), parent.end(), 0u);
    const Meets meets = meets_among(members);
    for (std::uint32_t i = 0; i < members.size(); ++i)
      for (std::uint32_t j = i + 1; j < members.size(); ++j) {
        if (!meets[i][j]) continue;
        if (!only_touch(bodies[members[i]], bodies[members[j]])) join(parent, i, j);
      }
    std::vector<std::vector<std::uint32_t>> parts;
    std::vector<std::size_t> part_of(members.size(), SIZE_MAX);
    for (std::uint32_t i = 0; i < members.size(); ++i) {
      const std::uint32_t r = find_root(parent, i);
      if (part_of[r] == SIZE_MAX) part_of[r] = parts.size(), parts.emplace_back();
      parts[part_of[r]].push_back(members[i]);
    }
    return parts;
  };
  std::vector<Body> out;
  // Puts the union of `members` (bodies that meet, directly or through others, in input order)
  // into `out`. A union that is not a manifold because some of them only touch is tried once more
  // as the groups that are left when those pairs are not counted as meeting (a plate touching a
  // block along an edge while a boss overlaps the block: the plate is meshed beside the union).
  std::function<void(const std::vector<std::uint32_t>&, bool)> unite = [&](const std::vector<std::uint32_t>& members, bool may_split) {
    if (members.size() == 1) {
      out.push_back(bodies[members.front()]);
      report.input_of.push_back(members.front());
      return;
    }
    const std::vector<const Body*> group = group_of(members);
    // Neither a corefinement nor a Nef polyhedron takes a pinched body (the first would get one
    // with faces missing; with its fans apart, two vertices at one point, CGAL's Nef asserts). The
    // parts of a split (may_split false) are of members checked already.
    for (const auto i : may_split ? members : std::vector<std::uint32_t>{})
      if (const auto pinch = first_pinched_vertex(bodies[i].mesh))
        fail(ErrorKind::Geometry, bodies[i].source + ": pinched at (" + format_point(bodies[i].mesh.vertices[*pinch]) +
                                      "): two fans of facets meet there at a point only; such a body is meshed on its own, but the union "
                                      "with bodies " + ids_of(group) + " cannot take it: make its parts separate bodies (files or "
                                      "solids), or move them apart");
    std::string method;
    bool manifold = true;
    ExactMesh exact;
    std::vector<detail::NearestPoint> nearest;  // per vertex of exact, where known (see union_group)
    InputTriangles inputs;  // what InputTriangles::changed() compares the union with
    run_beside(
        threads,
        [&] { exact = union_group(group, near_of(members), meets_among(members), inputs_checked, threads, claims, method, manifold, nearest); },
        [&] {
          std::vector<const TriangleMesh*> meshes;
          for (const Body* b : group) meshes.push_back(&b->mesh);
          inputs = InputTriangles(meshes);
        });
    const auto side_by_side = [&](const std::vector<std::vector<std::uint32_t>>& parts) {
      if (warn) {
        if (parts.size() == members.size())
          warn("bodies " + ids_of(group) + " touch along an edge or at a vertex without overlapping: meshed as separate bodies");
        else
          warn("the union of bodies " + ids_of(group) + " is not a manifold where some of them only touch: meshed as " +
               std::to_string(parts.size()) + " groups side by side");
      }
      for (const auto& part : parts) unite(part, false);
    };
    if (!manifold) {
      if (may_split)
        if (const auto parts = without_touching_pairs(members); parts.size() > 1) return side_by_side(parts);
      fail(ErrorKind::Geometry, "bodies " + ids_of(group) + " (" + group.front()->source + ", ...): their union is not a manifold: it touches "
                                "itself along an edge or at a point outside the bodies' common volume (bodies that only touch there, or a "
                                "body pinched there); move a body off the contact (1e-6 of its size is enough) or mesh with --no-union");
    }
    // The rounding first (see rounded_points()); then the weld and the mends, with the volume
    // summed beside them: it reads the exact points only, they read only the rounded ones and the
    // exact mesh's faces (casting set: 4.4 ms of volume beside 8 ms of weld and mends).
    const std::vector<Vec3> points = rounded_points(exact, nearest, threads);
    TriangleMesh rounded;
    SliverMends mended;
    double union_volume = 0;
    run_beside(
        threads, [&] { rounded = welded(points, exact), mended = mend_slivers(rounded); }, [&] { union_volume = interval_volume(exact, nearest); });
    Body u;
    u.id = group.front()->id;
    u.source = "union of";
    u.is_union = true;
    const std::string ids = ids_of(group);
    for (const Body* b : group) u.source += " " + b->source;
    u.mesh = std::move(rounded);
    if (u.mesh.triangles.empty()) fail(ErrorKind::Geometry, u.source + ": the union is empty");
    report.groups.push_back({ids, method, mended, u.mesh.triangles.size(), union_volume, std::move(inputs)});
    if (warn) warn("bodies " + ids + " intersect: meshed as their union (" + method + "), body id " + std::to_string(u.id) + mends_text(mended));
    out.push_back(std::move(u));
    report.input_of.push_back(-1);
  };
  std::vector<std::uint32_t> parent(bodies.size());
  std::iota(parent.begin(), parent.end(), 0u);
  for (const auto& [i, j] : meeting) join(parent, i, j);
  for (std::uint32_t root = 0; root < bodies.size(); ++root) {
    std::vector<std::uint32_t> members;
    for (std::uint32_t i = 0; i < bodies.size(); ++i)
      if (find_root(parent, i) == root) members.push_back(i);
    if (!members.empty()) unite(members, true);
  }
  if (inputs_checked) inputs_checked();  // the tests read the bodies
  bodies = std::move(out);
  return report;
}

}  // namespace cutcell::geometry
