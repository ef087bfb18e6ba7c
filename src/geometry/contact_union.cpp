// See contact_union.hpp. The classification at an intersection edge is the one CGAL's own union
// makes (the other mesh's volume is a wedge round the edge between its two faces there); it is
// written here because CGAL 5.5 keeps it inside corefine_and_compute_union, with no way to give it
// only part of a mesh.
#include "geometry/contact_union.hpp"

#include "geometry/cgal_mesh.hpp"
#include "geometry/disjoint_sets.hpp"

#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/box_intersection_d.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <numeric>
#include <utility>
#include <vector>

namespace cutcell::geometry::detail {

Side side_at_edge(const ExactPoint& p, const ExactPoint& q, const ExactPoint& r, const ExactPoint& s1, const ExactPoint& s2) {
  // Positive: y lies on the outer side of the face (p, q, x).
  const auto turn = [&](const ExactPoint& x, const ExactPoint& y) { return CGAL::orientation(p, q, x, y); };
  const auto along = [&](const ExactPoint& s) { return turn(s, r) == CGAL::COPLANAR && CGAL::coplanar_orientation(p, q, s, r) == CGAL::POSITIVE; };
  if (along(s1)) return Side::on_same;
  if (along(s2)) return Side::on_opposite;
  const bool inner1 = turn(s1, r) == CGAL::NEGATIVE;  // inner side of the face (p, q, s1)
  const bool inner2 = turn(s2, r) == CGAL::POSITIVE;  // inner side of the face (q, p, s2)
  switch (turn(s1, s2)) {
    case CGAL::NEGATIVE: return inner1 && inner2 ? Side::inside : Side::outside;  // a convex edge
    case CGAL::POSITIVE: return inner1 || inner2 ? Side::inside : Side::outside;  // a reflex edge
    default: return inner1 ? Side::inside : Side::outside;                          // a flat one
  }
}

namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Point = ExactPoint;
using V = ExactMesh::Vertex_index;
using H = ExactMesh::Halfedge_index;
using F = ExactMesh::Face_index;
using E = ExactMesh::Edge_index;
using OnOther = ExactMesh::Property_map<E, bool>;  // the edges on the other mesh's surface

// Per vertex of each part on the other's surface, its intersection node: CGAL numbers the nodes
// for both meshes at once, so a node's two vertices are one point without comparing points
// (exact comparisons of the two constructions of each point took 40 ms on the casting set).
struct Nodes {
  std::array<const ExactMesh*, 2> mesh{};
  std::array<std::vector<std::pair<std::size_t, V>>, 2> at;  // (node, vertex), per part
  void add(const ExactMesh& m, std::size_t node, V v) { at[&m == mesh[0] ? 0 : 1].emplace_back(node, v); }
};

// Per part, each vertex's node (or none) and each node's vertex.
struct NodeMaps {
  std::array<std::vector<std::size_t>, 2> node_of;
  std::array<std::vector<V>, 2> vertex_of;
};
constexpr std::size_t kNoNode = SIZE_MAX;

NodeMaps node_maps(const Nodes& nodes) {
  NodeMaps maps;
  std::size_t count = 0;
  for (const auto& at : nodes.at)
    for (const auto& [node, v] : at) count = std::max(count, node + 1);
  for (int i = 0; i < 2; ++i) {
    maps.node_of[i].assign(nodes.mesh[i]->num_vertices(), kNoNode);
    maps.vertex_of[i].assign(count, V());
    for (const auto& [node, v] : nodes.at[i]) maps.node_of[i][v.idx()] = node, maps.vertex_of[i][node] = v;
  }
  return maps;
}

struct NodeVisitor : PMP::Corefinement::Default_visitor<ExactMesh> {
  Nodes* nodes = nullptr;  // the visitor is copied by value
  void new_vertex_added(std::size_t node, V v, const ExactMesh& m) { nodes->add(m, node, v); }
  void intersection_point_detected(std::size_t node, int dimension, H h1, H h2, const ExactMesh& m1, const ExactMesh& m2, bool target_on,
                                   bool source_on) {
    if (dimension == PMP::Corefinement::ON_VERTEX) nodes->add(m2, node, m2.target(h2));
    if (target_on) nodes->add(m1, node, m1.target(h1));
    else if (source_on) nodes->add(m1, node, m1.source(h1));
  }
};

// Per face (by index) of `a` and of `b`: 1 where its box meets the box of a face of the other
// (what a corefinement may cut).
std::array<std::vector<std::uint8_t>, 2> faces_near_each_other(const ExactMesh& a, const ExactMesh& b) {
  using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::uint32_t>;
  const auto bounds_of = [](const ExactMesh& m) {
    CGAL::Bbox_3 all;
    for (const V v : m.vertices()) all += m.point(v).bbox();
    return all;
  };
  // Boxes only of the faces within the other mesh's box: a box of every face of the casting set's
  // 58,000 was 3 MB of fresh pages, a page fault each 4 KiB (10 ms).
  const auto boxes_within = [](const ExactMesh& m, const CGAL::Bbox_3& other) {
    std::vector<Box> out;
    for (const F f : m.faces()) {
      const H h = m.halfedge(f);
      const CGAL::Bbox_3 box = m.point(m.target(h)).bbox() + m.point(m.target(m.next(h))).bbox() + m.point(m.source(h)).bbox();
      if (CGAL::do_overlap(box, other)) out.emplace_back(box, std::uint32_t(f.idx()));
    }
    return out;
  };
  const CGAL::Bbox_3 all_a = bounds_of(a), all_b = bounds_of(b);
  std::vector<Box> boxes_a = boxes_within(a, all_b), boxes_b = boxes_within(b, all_a);
  std::array<std::vector<std::uint8_t>, 2> near{std::vector<std::uint8_t>(a.num_faces()), std::vector<std::uint8_t>(b.num_faces())};
  CGAL::box_intersection_d(boxes_a.begin(), boxes_a.end(), boxes_b.begin(), boxes_b.end(),
                           [&](const Box& x, const Box& y) { near[0][x.info()] = near[1][y.info()] = 1; });
  return near;
}

// The flagged faces of a mesh as a mesh of their own. Its border is made of edges of unflagged
// faces, which the other mesh does not meet. A vertex where flagged faces make two fans apart is
// one vertex with two fans: CGAL's add_face and corefine take it, since no intersection is there
// (the faces round a point on the other surface are all flagged) and so nothing circulates round
// it; a copy of it for each fan made CGAL's self-intersection test take the fans for crossing
// faces (test ContactUnion.NearFacesInTwoFansRoundAVertex).
struct Part {
  ExactMesh mesh;
  std::vector<V> origin;  // per vertex of `mesh` as built: its vertex in the whole mesh
};

std::optional<Part> part_of(const ExactMesh& m, const std::vector<std::uint8_t>& flagged) {
  Part part;
  std::vector<V> in_part(m.num_vertices());  // per vertex of a flagged face: its vertex in the part
  const auto vertex = [&](V v) {
    if (in_part[v.idx()] == V()) in_part[v.idx()] = part.mesh.add_vertex(m.point(v)), part.origin.push_back(v);
    return in_part[v.idx()];
  };
  for (const F f : m.faces()) {
    if (!flagged[f.idx()]) continue;
    const H h = m.halfedge(f);
    const V a = vertex(m.target(h)), b = vertex(m.target(m.next(h))), c = vertex(m.source(h));
    if (part.mesh.add_face(a, b, c) == ExactMesh::null_face()) return std::nullopt;
  }
  return part;
}

// One mesh of the two: its faces far from the other (slots 0 .. faces of `whole`, by index; the
// near ones unused) and those of its corefined part (the slots after them), joined into patches
// that no edge on the other mesh's surface crosses.
struct Operand {
  const ExactMesh& whole;
  const std::vector<std::uint8_t>& near;
  Part& part;
  OnOther on_other;
  std::vector<std::uint32_t> parent;  // per slot, for the patches

  std::uint32_t slot(F part_face) const { return std::uint32_t(whole.num_faces() + part_face.idx()); }
};

// Joins the faces of `o` into patches; false where the part's border does not match the whole.
bool join_patches(Operand& o) {
  const ExactMesh &w = o.whole, &p = o.part.mesh;
  o.parent.resize(w.num_faces() + p.num_faces());
  std::iota(o.parent.begin(), o.parent.end(), 0u);
  for (const H h : w.halfedges()) {
    const H r = w.opposite(h);
    if (h < r && !o.near[w.face(h).idx()] && !o.near[w.face(r).idx()]) join(o.parent, w.face(h).idx(), w.face(r).idx());
  }
  for (const E e : p.edges()) {
    const H h = p.halfedge(e), r = p.opposite(h);
    if (p.is_border(h) || p.is_border(r)) {
      const H border = p.is_border(h) ? h : r;
      if (std::max(p.source(border).idx(), p.target(border).idx()) >= o.part.origin.size()) return false;
      const auto [k, found] = CGAL::halfedge(o.part.origin[p.source(border).idx()], o.part.origin[p.target(border).idx()], w);
      if (!found || o.near[w.face(k).idx()]) return false;
      join(o.parent, w.face(k).idx(), o.slot(p.face(p.opposite(border))));
    } else if (!o.on_other[e]) {
      join(o.parent, o.slot(p.face(h)), o.slot(p.face(r)));
    }
  }
  return true;
}

// Per slot of `o`, the side of the other mesh's volume its patch lies on: from one edge of the
// patch on the other mesh (and CGAL's side test for patches without one); none where the other
// mesh lacks an edge this one has there. The patches are classified at one edge each: every edge
// of a patch tells the same (its faces meet the other surface at its edges only), and the exact
// predicates at an edge where the other's two faces are coplanar (a face split by the
// intersection) cost exact points.
std::optional<std::vector<Side>> sides_of_patches(Operand& o, const Operand& other, std::size_t self, const NodeMaps& maps) {
  std::vector<Side> side(o.parent.size(), Side::unknown);
  const ExactMesh &p = o.part.mesh, &q = other.part.mesh;
  const auto other_vertex = [&](V v) {
    const std::size_t node = maps.node_of[self][v.idx()];
    return node == kNoNode ? V() : maps.vertex_of[1 - self][node];
  };
  for (const E e : p.edges()) {
    if (!o.on_other[e]) continue;
    for (const H h : {p.halfedge(e), p.opposite(p.halfedge(e))}) {
      Side& patch = side[find_root(o.parent, o.slot(p.face(h)))];
      if (patch != Side::unknown) continue;
      const V s = other_vertex(p.source(h)), t = other_vertex(p.target(h));
      if (s == V() || t == V()) return std::nullopt;
      const auto [k, found] = CGAL::halfedge(s, t, q);
      if (!found || q.is_border(k) || q.is_border(q.opposite(k))) return std::nullopt;
      patch = side_at_edge(p.point(p.source(h)), p.point(p.target(h)), p.point(p.target(p.next(h))), q.point(q.target(q.next(k))),
                           q.point(q.target(q.next(q.opposite(k)))));
    }
  }
  // Patches without such an edge: a body held by the other, or apart from it.
  std::unique_ptr<CGAL::Side_of_triangle_mesh<ExactMesh, ExactKernel>> inside_other;  // built on first use: its tree costs the size of the mesh
  const auto test = [&](const ExactMesh& m, F f, Side& patch) {
    if (patch != Side::unknown) return true;
    if (!inside_other) inside_other = std::make_unique<CGAL::Side_of_triangle_mesh<ExactMesh, ExactKernel>>(other.whole);
    std::array<Point, 3> c;
    int k = 0;
    for (const V v : CGAL::vertices_around_face(m.halfedge(f), m)) c[k++] = m.point(v);
    const auto where = (*inside_other)(CGAL::centroid(c[0], c[1], c[2]));
    patch = where == CGAL::ON_BOUNDED_SIDE ? Side::inside : Side::outside;
    return where != CGAL::ON_BOUNDARY;
  };
  for (const F f : o.whole.faces())
    if (!o.near[f.idx()] && !test(o.whole, f, side[find_root(o.parent, f.idx())])) return std::nullopt;
  for (const F f : p.faces())
    if (!test(p, f, side[find_root(o.parent, o.slot(f))])) return std::nullopt;
  for (std::size_t n = 0; n < side.size(); ++n) side[n] = side[find_root(o.parent, std::uint32_t(n))];
  return side;
}

// The kept faces of both operands on one numbering of vertices: first those of each whole mesh
// (by index, a's then b's), then the new ones of each part; the two vertices of a node are one.
struct Soup {
  std::vector<Point> points;
  std::vector<Tri> triangles;
};

Soup kept_faces(const std::array<Operand*, 2>& ops, const std::array<std::vector<Side>, 2>& sides, const NodeMaps& maps) {
  std::array<std::uint32_t, 2> whole_first{}, new_first{};
  std::uint32_t next = 0;
  for (int i = 0; i < 2; ++i) whole_first[i] = next, next += std::uint32_t(ops[i]->whole.num_vertices());
  for (int i = 0; i < 2; ++i) new_first[i] = next, next += std::uint32_t(ops[i]->part.mesh.num_vertices() - ops[i]->part.origin.size());
  const auto id_in_part = [&](int i, V v) {
    const Part& part = ops[i]->part;
    return v.idx() < part.origin.size() ? whole_first[i] + std::uint32_t(part.origin[v.idx()].idx())
                                        : new_first[i] + std::uint32_t(v.idx() - part.origin.size());
  };
  std::vector<std::uint32_t> same(next);  // per id: the id it is welded to
  std::iota(same.begin(), same.end(), 0u);
  for (std::size_t node = 0; node < maps.vertex_of[0].size(); ++node) {
    const V va = maps.vertex_of[0][node], vb = maps.vertex_of[1][node];
    if (va == V() || vb == V()) continue;
    const std::uint32_t x = id_in_part(0, va), y = id_in_part(1, vb);
    same[std::max(x, y)] = std::min(x, y);
  }
  Soup soup;
  std::vector<std::uint32_t> index(next, UINT32_MAX);
  std::vector<std::uint32_t> ids;  // of the used vertices, in the order they are numbered
  const auto keep = [&](int i, Side s) { return s == Side::outside || (i == 0 && s == Side::on_same); };
  const auto add = [&](const std::array<std::uint32_t, 3>& corner) {
    Tri t{};
    for (int k = 0; k < 3; ++k) {
      std::uint32_t& n = index[same[corner[k]]];
      if (n == UINT32_MAX) n = std::uint32_t(ids.size()), ids.push_back(same[corner[k]]);
      t[k] = n;
    }
    soup.triangles.push_back(t);
  };
  for (int i = 0; i < 2; ++i) {
    const Operand& o = *ops[i];
    for (const F f : o.whole.faces()) {
      if (o.near[f.idx()] || !keep(i, sides[i][f.idx()])) continue;
      std::array<std::uint32_t, 3> c{};
      int k = 0;
      for (const V v : CGAL::vertices_around_face(o.whole.halfedge(f), o.whole)) c[k++] = whole_first[i] + std::uint32_t(v.idx());
      add(c);
    }
    for (const F f : o.part.mesh.faces()) {
      if (!keep(i, sides[i][o.slot(f)])) continue;
      std::array<std::uint32_t, 3> c{};
      int k = 0;
      for (const V v : CGAL::vertices_around_face(o.part.mesh.halfedge(f), o.part.mesh)) c[k++] = id_in_part(i, v);
      add(c);
    }
  }
  const auto point_of = [&](std::uint32_t id) -> const Point& {  // ids run whole a, whole b, new of a, new of b
    const bool fresh = id >= new_first[0];
    const auto& first = fresh ? new_first : whole_first;
    const int i = id >= first[1] ? 1 : 0;
    const Operand& o = *ops[i];
    const std::uint32_t k = id - first[i];
    return fresh ? o.part.mesh.point(V(std::uint32_t(o.part.origin.size()) + k)) : o.whole.point(V(k));
  };
  soup.points.reserve(ids.size());
  for (const std::uint32_t id : ids) soup.points.push_back(point_of(id));
  return soup;
}

}  // namespace

std::optional<ExactMesh> union_near_contact(const ExactMesh& a, const ExactMesh& b, bool check_self_intersections, const NearFaces& given) {
  const bool fits = given[0] && given[1] && given[0]->size() == a.num_faces() && given[1]->size() == b.num_faces();
  std::array<std::vector<std::uint8_t>, 2> found;
  if (!fits) found = faces_near_each_other(a, b);
  const std::vector<std::uint8_t>& near_a = fits ? *given[0] : found[0];
  const std::vector<std::uint8_t>& near_b = fits ? *given[1] : found[1];
  auto part_a = part_of(a, near_a);
  auto part_b = part_of(b, near_b);
  if (!part_a || !part_b) return std::nullopt;
  Operand oa{a, near_a, *part_a, part_a->mesh.add_property_map<E, bool>("e:on_other", false).first, {}};
  Operand ob{b, near_b, *part_b, part_b->mesh.add_property_map<E, bool>("e:on_other", false).first, {}};
  Nodes nodes;
  nodes.mesh = {&part_a->mesh, &part_b->mesh};
  NodeVisitor visitor;
  visitor.nodes = &nodes;
  PMP::corefine(part_a->mesh, part_b->mesh,
                CGAL::parameters::edge_is_constrained_map(oa.on_other).throw_on_self_intersection(check_self_intersections).visitor(visitor),
                CGAL::parameters::edge_is_constrained_map(ob.on_other));
  if (!join_patches(oa) || !join_patches(ob)) return std::nullopt;
  const NodeMaps maps = node_maps(nodes);
  auto side_a = sides_of_patches(oa, ob, 0, maps);
  auto side_b = side_a ? sides_of_patches(ob, oa, 1, maps) : std::nullopt;
  if (!side_b) return std::nullopt;
  const Soup soup = kept_faces({&oa, &ob}, {std::move(*side_a), std::move(*side_b)}, maps);
  return closed_halfedge_mesh<ExactMesh>(soup.points.size(), soup.triangles, [&](std::size_t v) { return soup.points[v]; });
}

}  // namespace cutcell::geometry::detail
