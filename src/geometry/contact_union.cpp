// See contact_union.hpp. The classification at an intersection edge is the one CGAL's own union
// makes (the other mesh's volume is a wedge round the edge between its two faces there); it is
// written here because CGAL 5.5 keeps it inside corefine_and_compute_union, with no way to give it
// only part of a mesh.
#include "geometry/contact_union.hpp"

#include "geometry/cgal_mesh.hpp"
#include "geometry/disjoint_sets.hpp"
#include "geometry/nearest_double.hpp"

#include <cutcell/parallel.hpp>

#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/boost/graph/Euler_operations.h>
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

CGAL::Bbox_3 face_box(const ExactMesh& m, F f) {
  const H h = m.halfedge(f);
  return m.point(m.target(h)).bbox() + m.point(m.target(m.next(h))).bbox() + m.point(m.source(h)).bbox();
}

// The faces of `m` that may meet the other mesh, by index: those flagged in `given`, or without
// flags those within the other mesh's box. Boxes only of those: a box of every face of the casting
// set's 58,000 was 3 MB of fresh pages, a page fault each 4 KiB (10 ms).
std::vector<std::uint32_t> candidate_faces(const ExactMesh& m, const std::vector<std::uint8_t>* given, const CGAL::Bbox_3& other) {
  std::vector<std::uint32_t> out;
  for (const F f : m.faces())
    if (given ? (*given)[f.idx()] != 0 : CGAL::do_overlap(face_box(m, f), other)) out.push_back(std::uint32_t(f.idx()));
  return out;
}

CGAL::Bbox_3 bounds_of(const ExactMesh& m) {
  CGAL::Bbox_3 all;
  for (const V v : m.vertices()) all += m.point(v).bbox();
  return all;
}

// The faces of `a` and of `b` whose boxes may meet the other mesh (see candidate_faces), numbered
// a's first, then b's, and the pairs of those numbers whose boxes meet (a's first in each).
struct MeetingBoxes {
  std::array<std::vector<std::uint32_t>, 2> faces;  // per number of each mesh: its face's index
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
  std::uint32_t count() const { return std::uint32_t(faces[0].size() + faces[1].size()); }
};
MeetingBoxes meeting_boxes(const ExactMesh& a, const ExactMesh& b, const NearFaces& given) {
  using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::uint32_t>;
  const bool fits = given[0] && given[1] && given[0]->size() == a.num_faces() && given[1]->size() == b.num_faces();
  const std::array<const ExactMesh*, 2> mesh{&a, &b};
  MeetingBoxes out;
  if (fits) {
    for (int i = 0; i < 2; ++i) out.faces[i] = candidate_faces(*mesh[i], given[i], {});
  } else {
    const CGAL::Bbox_3 all_a = bounds_of(a), all_b = bounds_of(b);
    out.faces = {candidate_faces(a, nullptr, all_b), candidate_faces(b, nullptr, all_a)};
  }
  const auto na = std::uint32_t(out.faces[0].size());
  std::array<std::vector<Box>, 2> boxes;
  for (int i = 0; i < 2; ++i)
    for (std::uint32_t k = 0; k < out.faces[i].size(); ++k) boxes[i].emplace_back(face_box(*mesh[i], F(out.faces[i][k])), (i ? na : 0) + k);
  CGAL::box_intersection_d(boxes[0].begin(), boxes[0].end(), boxes[1].begin(), boxes[1].end(),
                           [&](const Box& x, const Box& y) { out.pairs.push_back(std::minmax(x.info(), y.info())); });
  return out;
}

// contact_groups() from the meshes' meeting boxes.
ContactGroups groups_of(const ExactMesh& a, const ExactMesh& b, const MeetingBoxes& meeting, bool one_group) {
  const std::array<const ExactMesh*, 2> mesh{&a, &b};
  const auto& faces = meeting.faces;
  // The pairs of boxes that meet join their faces.
  const auto na = std::uint32_t(faces[0].size()), count = meeting.count();
  std::vector<std::uint32_t> parent(count);
  std::iota(parent.begin(), parent.end(), 0u);
  std::vector<std::uint8_t> paired(count);
  for (const auto& [x, y] : meeting.pairs) {
    paired[x] = paired[y] = 1;
    join(parent, x, y);
  }
  // The connected sets of faces, in the order of their first face, with their sizes.
  std::vector<std::uint32_t> cluster_of(count, UINT32_MAX);
  std::vector<std::size_t> size;
  for (std::uint32_t k = 0; k < count; ++k) {
    if (!paired[k]) continue;
    std::uint32_t& c = cluster_of[find_root(parent, k)];
    if (c == UINT32_MAX) c = std::uint32_t(size.size()), size.push_back(0);
    ++size[c];
  }
  // The largest first, each into the group with the fewest faces so far (the lowest on ties).
  std::vector<std::uint32_t> order(size.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t x, std::uint32_t y) { return size[x] > size[y]; });
  ContactGroups out;
  out.count = one_group ? std::min<std::size_t>(size.size(), 1) : std::min(size.size(), kMaxCorefinements);
  std::vector<std::size_t> load(out.count);
  std::vector<std::uint8_t> group_of(size.size());
  for (const std::uint32_t c : order) {
    const auto g = std::size_t(std::min_element(load.begin(), load.end()) - load.begin());
    group_of[c] = std::uint8_t(g), load[g] += size[c];
  }
  for (int i = 0; i < 2; ++i) {
    out.of[i].assign(mesh[i]->num_faces(), kNoGroup);
    for (std::uint32_t k = 0; k < faces[i].size(); ++k) {
      const std::uint32_t n = (i ? na : 0) + k;
      if (paired[n]) out.of[i][faces[i][k]] = group_of[cluster_of[find_root(parent, n)]];
    }
  }
  return out;
}

}  // namespace

ContactGroups contact_groups(const ExactMesh& a, const ExactMesh& b, const NearFaces& given, bool one_group) {
  return groups_of(a, b, meeting_boxes(a, b, given), one_group);
}

namespace {

// The faces of one group of a mesh as a mesh of their own. Its border is made of edges of faces in
// no group or in another, which the other mesh does not meet: a face of the other that met the
// edge would have a box meeting both faces', which would then be in one group. A vertex where the
// group's faces make two fans apart is one vertex with two fans: CGAL's add_face and corefine take
// it, since no intersection is there (the faces round a point on the other surface are all in one
// group) and so nothing circulates round it; a copy of it for each fan made CGAL's
// self-intersection test take the fans for crossing faces (test ContactUnion.NearFacesInTwoFansRoundAVertex).
struct Part {
  ExactMesh mesh;
  std::vector<V> origin;  // per vertex of `mesh` as built: its vertex in the whole mesh
  OnOther on_other;
  std::vector<std::pair<V, V>> by_origin;  // (whole vertex, part vertex), sorted: only with other groups
  V vertex_of(V whole) const {
    const auto it = std::lower_bound(by_origin.begin(), by_origin.end(), std::pair(whole, V(0)));
    return it != by_origin.end() && it->first == whole ? it->second : V();
  }
};

// One mesh of the two: its faces far from the other (slots 0 .. faces of `whole`, by index; those
// in a group unused) and those of its corefined parts (the slots after them, part after part),
// joined into patches that no edge on the other mesh's surface crosses.
struct Operand {
  const ExactMesh& whole;
  const std::vector<std::uint8_t>& group;  // per face of `whole`
  std::vector<Part> parts;                 // per group
  std::vector<std::uint32_t> first_slot;   // per part
  std::vector<std::uint32_t> parent;       // per slot, for the patches

  bool far(F f) const { return group[f.idx()] == kNoGroup; }
  std::uint32_t slot(std::size_t part, F f) const { return first_slot[part] + std::uint32_t(f.idx()); }
};

// The parts of `o`, one a group; false where a face cannot be added (the whole mesh is not a
// manifold there).
bool build_parts(Operand& o, std::size_t groups) {
  const ExactMesh& m = o.whole;
  std::vector<std::vector<F>> faces(groups);
  for (const F f : m.faces())
    if (!o.far(f)) faces[o.group[f.idx()]].push_back(f);
  o.parts.resize(groups);
  std::vector<V> in_part(m.num_vertices());  // per vertex of a face of the part: its vertex there
  for (std::size_t g = 0; g < groups; ++g) {
    Part& part = o.parts[g];
    const auto vertex = [&](V v) {
      if (in_part[v.idx()] == V()) in_part[v.idx()] = part.mesh.add_vertex(m.point(v)), part.origin.push_back(v);
      return in_part[v.idx()];
    };
    for (const F f : faces[g]) {
      const H h = m.halfedge(f);
      const V x = vertex(m.target(h)), y = vertex(m.target(m.next(h))), z = vertex(m.source(h));
      if (part.mesh.add_face(x, y, z) == ExactMesh::null_face()) return false;
    }
    part.on_other = part.mesh.add_property_map<E, bool>("e:on_other", false).first;
    for (const V v : part.origin) {
      if (groups > 1) part.by_origin.emplace_back(v, in_part[v.idx()]);
      in_part[v.idx()] = V();
    }
    std::sort(part.by_origin.begin(), part.by_origin.end());
  }
  return true;
}

// Joins the faces of `o` into patches; false where a part's border does not match the whole.
bool join_patches(Operand& o) {
  const ExactMesh& w = o.whole;
  o.first_slot.clear();
  auto slots = std::uint32_t(w.num_faces());
  for (const Part& part : o.parts) o.first_slot.push_back(slots), slots += std::uint32_t(part.mesh.num_faces());
  o.parent.resize(slots);
  std::iota(o.parent.begin(), o.parent.end(), 0u);
  for (const H h : w.halfedges()) {
    const H r = w.opposite(h);
    if (h < r && o.far(w.face(h)) && o.far(w.face(r))) join(o.parent, w.face(h).idx(), w.face(r).idx());
  }
  for (std::size_t k = 0; k < o.parts.size(); ++k) {
    const Part& part = o.parts[k];
    const ExactMesh& p = part.mesh;
    for (const E e : p.edges()) {
      const H h = p.halfedge(e), r = p.opposite(h);
      if (p.is_border(h) || p.is_border(r)) {
        const H border = p.is_border(h) ? h : r;
        if (std::max(p.source(border).idx(), p.target(border).idx()) >= part.origin.size()) return false;
        const V s = part.origin[p.source(border).idx()], t = part.origin[p.target(border).idx()];
        const auto [across, found] = CGAL::halfedge(s, t, w);
        if (!found) return false;
        const std::uint32_t inside = o.slot(k, p.face(p.opposite(border)));
        const F beyond = w.face(across);
        if (o.far(beyond)) {
          join(o.parent, std::uint32_t(beyond.idx()), inside);
          continue;
        }
        // A face of another group: the same edge there, which neither corefinement split.
        const std::size_t g = o.group[beyond.idx()];
        if (g == k) return false;
        const Part& there = o.parts[g];
        const V ps = there.vertex_of(s), pt = there.vertex_of(t);
        if (ps == V() || pt == V()) return false;
        const auto [k2, found2] = CGAL::halfedge(ps, pt, there.mesh);
        if (!found2 || there.mesh.is_border(k2)) return false;
        join(o.parent, o.slot(g, there.mesh.face(k2)), inside);
      } else if (!part.on_other[e]) {
        join(o.parent, o.slot(k, p.face(h)), o.slot(k, p.face(r)));
      }
    }
  }
  return true;
}

// Per vertex of each part on the other's surface, its intersection node: CGAL numbers the nodes
// for both meshes at once, so a node's two vertices are one point without comparing points
// (exact comparisons of the two constructions of each point took 40 ms on the casting set).
struct Nodes {
  std::array<const ExactMesh*, 2> mesh{};
  std::array<std::vector<std::pair<std::size_t, V>>, 2> at;  // (node, vertex), per part
  std::vector<NearestPoint> nearest;                         // per node, where known
  void add(const ExactMesh& m, std::size_t node, V v) { at[&m == mesh[0] ? 0 : 1].emplace_back(node, v); }
  void set_nearest(std::size_t node, const NearestPoint& at_node) {
    if (nearest.size() <= node) nearest.resize(node + 1);
    nearest[node] = at_node;
  }
};

// Per part, each vertex's node (or none) and each node's vertex.
struct NodeMaps {
  std::array<std::vector<std::size_t>, 2> node_of;
  std::array<std::vector<V>, 2> vertex_of;
  std::vector<NearestPoint> nearest;  // per node
};
constexpr std::size_t kNoNode = SIZE_MAX;

NodeMaps node_maps(Nodes&& nodes) {
  NodeMaps maps;
  std::size_t count = 0;
  for (const auto& at : nodes.at)
    for (const auto& [node, v] : at) count = std::max(count, node + 1);
  for (int i = 0; i < 2; ++i) {
    maps.node_of[i].assign(nodes.mesh[i]->num_vertices(), kNoNode);
    maps.vertex_of[i].assign(count, V());
    for (const auto& [node, v] : nodes.at[i]) maps.node_of[i][v.idx()] = node, maps.vertex_of[i][node] = v;
  }
  maps.nearest = std::move(nodes.nearest);
  maps.nearest.resize(count);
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
    // An edge of m1 through a face of m2: the point's nearest doubles now, while its edge and face
    // are known (see rounded_points in union.cpp).
    if (dimension == PMP::Corefinement::ON_FACE && !target_on && !source_on) {
      if (const auto at = nearest_line_plane_point(m1.point(m1.source(h1)), m1.point(m1.target(h1)), m2.point(m2.source(h2)), m2.point(m2.target(h2)),
                                                   m2.point(m2.target(m2.next(h2)))))
        nodes->set_nearest(node, *at);
    }
  }
};

// Corefines the parts of group g of both operands; their nodes.
NodeMaps corefine_group(Operand& oa, Operand& ob, std::size_t g, bool check_self_intersections) {
  Part &pa = oa.parts[g], &pb = ob.parts[g];
  Nodes nodes;
  nodes.mesh = {&pa.mesh, &pb.mesh};
  NodeVisitor visitor;
  visitor.nodes = &nodes;
  PMP::corefine(pa.mesh, pb.mesh,
                CGAL::parameters::edge_is_constrained_map(pa.on_other).throw_on_self_intersection(check_self_intersections).visitor(visitor),
                CGAL::parameters::edge_is_constrained_map(pb.on_other));
  return node_maps(std::move(nodes));
}

// Per slot of `o`, the side of the other mesh's volume its patch lies on: from one edge of the
// patch on the other mesh (and CGAL's side test for patches without one); none where the other
// mesh lacks an edge this one has there. The patches are classified at one edge each: every edge
// of a patch tells the same (its faces meet the other surface at its edges only), and the exact
// predicates at an edge where the other's two faces are coplanar (a face split by the
// intersection) cost exact points.
std::optional<std::vector<Side>> sides_of_patches(Operand& o, const Operand& other, std::size_t self, const std::vector<NodeMaps>& maps) {
  std::vector<Side> side(o.parent.size(), Side::unknown);
  for (std::size_t g = 0; g < o.parts.size(); ++g) {
    const ExactMesh &p = o.parts[g].mesh, &q = other.parts[g].mesh;
    const auto other_vertex = [&](V v) {
      const std::size_t node = maps[g].node_of[self][v.idx()];
      return node == kNoNode ? V() : maps[g].vertex_of[1 - self][node];
    };
    for (const E e : p.edges()) {
      if (!o.parts[g].on_other[e]) continue;
      for (const H h : {p.halfedge(e), p.opposite(p.halfedge(e))}) {
        Side& patch = side[find_root(o.parent, o.slot(g, p.face(h)))];
        if (patch != Side::unknown) continue;
        const V s = other_vertex(p.source(h)), t = other_vertex(p.target(h));
        if (s == V() || t == V()) return std::nullopt;
        const auto [k, found] = CGAL::halfedge(s, t, q);
        if (!found || q.is_border(k) || q.is_border(q.opposite(k))) return std::nullopt;
        patch = side_at_edge(p.point(p.source(h)), p.point(p.target(h)), p.point(p.target(p.next(h))), q.point(q.target(q.next(k))),
                             q.point(q.target(q.next(q.opposite(k)))));
      }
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
    if (o.far(f) && !test(o.whole, f, side[find_root(o.parent, f.idx())])) return std::nullopt;
  for (std::size_t g = 0; g < o.parts.size(); ++g)
    for (const F f : o.parts[g].mesh.faces())
      if (!test(o.parts[g].mesh, f, side[find_root(o.parent, o.slot(g, f))])) return std::nullopt;
  for (std::size_t n = 0; n < side.size(); ++n) side[n] = side[find_root(o.parent, std::uint32_t(n))];
  return side;
}

// The kept faces of both operands on one numbering of vertices: first those of each whole mesh
// (by index, a's then b's), then the new ones of each part (a's parts, then b's); the two vertices
// of a node are one.
struct Soup {
  std::vector<Point> points;
  std::vector<NearestPoint> nearest;  // per point, where known
  std::vector<Tri> triangles;
};

// The vertex ids of kept_faces: per range, its first id, operand and part (none: the whole mesh).
struct VertexIds {
  struct Range {
    std::uint32_t first;
    int operand;
    std::size_t part;
  };
  static constexpr std::size_t kWhole = SIZE_MAX;
  std::vector<Range> ranges;
  std::array<std::uint32_t, 2> whole_first{};
  std::array<std::vector<std::uint32_t>, 2> new_first;  // per part
  std::uint32_t count = 0;

  explicit VertexIds(const std::array<Operand*, 2>& ops) {
    for (int i = 0; i < 2; ++i) ranges.push_back({count, i, kWhole}), whole_first[i] = count, count += std::uint32_t(ops[i]->whole.num_vertices());
    for (int i = 0; i < 2; ++i)
      for (std::size_t k = 0; k < ops[i]->parts.size(); ++k) {
        const Part& part = ops[i]->parts[k];
        ranges.push_back({count, i, k}), new_first[i].push_back(count);
        count += std::uint32_t(part.mesh.num_vertices() - part.origin.size());
      }
  }
  std::uint32_t in_part(const Operand& o, int i, std::size_t k, V v) const {
    const Part& part = o.parts[k];
    return v.idx() < part.origin.size() ? whole_first[i] + std::uint32_t(part.origin[v.idx()].idx())
                                        : new_first[i][k] + std::uint32_t(v.idx() - part.origin.size());
  }
  const Range& range_of(std::uint32_t id) const {
    return *std::prev(std::upper_bound(ranges.begin(), ranges.end(), id, [](std::uint32_t x, const Range& y) { return x < y.first; }));
  }
  const Point& point(const std::array<Operand*, 2>& ops, std::uint32_t id) const {
    const Range& r = range_of(id);
    const Operand& o = *ops[r.operand];
    if (r.part == kWhole) return o.whole.point(V(id - r.first));
    const Part& part = o.parts[r.part];
    return part.mesh.point(V(std::uint32_t(part.origin.size()) + (id - r.first)));
  }
  // What is known of the point's nearest doubles: a node's, from its corefinement.
  NearestPoint nearest(const std::array<Operand*, 2>& ops, const std::vector<NodeMaps>& maps, std::uint32_t id) const {
    const Range& r = range_of(id);
    if (r.part == kWhole) return {};
    const std::size_t v = ops[r.operand]->parts[r.part].origin.size() + (id - r.first);
    const std::size_t node = maps[r.part].node_of[r.operand][v];
    return node == kNoNode ? NearestPoint{} : maps[r.part].nearest[node];
  }
};

Soup kept_faces(const std::array<Operand*, 2>& ops, const std::array<std::vector<Side>, 2>& sides, const std::vector<NodeMaps>& maps) {
  const VertexIds ids(ops);
  std::vector<std::uint32_t> same(ids.count);  // per id: the id it is welded to
  std::iota(same.begin(), same.end(), 0u);
  for (std::size_t g = 0; g < maps.size(); ++g)
    for (std::size_t node = 0; node < maps[g].vertex_of[0].size(); ++node) {
      const V va = maps[g].vertex_of[0][node], vb = maps[g].vertex_of[1][node];
      if (va == V() || vb == V()) continue;
      const std::uint32_t x = ids.in_part(*ops[0], 0, g, va), y = ids.in_part(*ops[1], 1, g, vb);
      same[std::max(x, y)] = std::min(x, y);
    }
  Soup soup;
  std::vector<std::uint32_t> index(ids.count, UINT32_MAX);
  std::vector<std::uint32_t> used;  // the ids of the used vertices, in the order they are numbered
  const auto keep = [&](int i, Side s) { return s == Side::outside || (i == 0 && s == Side::on_same); };
  const auto add = [&](const std::array<std::uint32_t, 3>& corner) {
    Tri t{};
    for (int k = 0; k < 3; ++k) {
      std::uint32_t& n = index[same[corner[k]]];
      if (n == UINT32_MAX) n = std::uint32_t(used.size()), used.push_back(same[corner[k]]);
      t[k] = n;
    }
    soup.triangles.push_back(t);
  };
  for (int i = 0; i < 2; ++i) {
    const Operand& o = *ops[i];
    for (const F f : o.whole.faces()) {
      if (!o.far(f) || !keep(i, sides[i][f.idx()])) continue;
      std::array<std::uint32_t, 3> c{};
      int k = 0;
      for (const V v : CGAL::vertices_around_face(o.whole.halfedge(f), o.whole)) c[k++] = ids.whole_first[i] + std::uint32_t(v.idx());
      add(c);
    }
    for (std::size_t g = 0; g < o.parts.size(); ++g) {
      const ExactMesh& p = o.parts[g].mesh;
      for (const F f : p.faces()) {
        if (!keep(i, sides[i][o.slot(g, f)])) continue;
        std::array<std::uint32_t, 3> c{};
        int k = 0;
        for (const V v : CGAL::vertices_around_face(p.halfedge(f), p)) c[k++] = ids.in_part(o, i, g, v);
        add(c);
      }
    }
  }
  soup.points.reserve(used.size());
  soup.nearest.reserve(used.size());
  for (const std::uint32_t id : used) soup.points.push_back(ids.point(ops, id)), soup.nearest.push_back(ids.nearest(ops, maps, id));
  return soup;
}

// A face whose box meets more boxes of the other mesh's faces than this is crowded: the
// corefinement's triangulation of it takes all their intersection points at once. A face whose box
// meets faces of two pieces of the other mesh joins them into one cluster. With 128 and 2 (below)
// the casting set's contact is nine clusters; with a factor of 4 below, three or four (for any
// count from 16 to 512 here), whose largest bounded the union.
constexpr std::size_t kCrowded = 128;
// Such a face is split only while it is larger than this many times its partners' median size
// (a fan of small faces round a point on it stays crowded however small its faces there become).
constexpr double kLargerThanPartners = 2;

// The largest side of a box.
double extent(const CGAL::Bbox_3& b) { return std::max({b.xmax() - b.xmin(), b.ymax() - b.ymin(), b.zmax() - b.zmin()}); }

// Per face of `faces` (indices into m), its piece: the faces of `faces` connected across edges
// of two of them, named by their first. The faces of m near the other mesh are few: the pieces
// of those cost less than m's components (1.2 ms for the casting set's 58,000 faces), and a face
// that meets two pieces of one body (where the body comes near it twice) is split as well.
std::vector<std::uint32_t> pieces_of(const ExactMesh& m, const std::vector<std::uint32_t>& faces) {
  std::vector<std::uint32_t> number(m.num_faces(), UINT32_MAX), parent(faces.size());
  for (std::uint32_t k = 0; k < faces.size(); ++k) number[faces[k]] = k;
  std::iota(parent.begin(), parent.end(), 0u);
  for (std::uint32_t k = 0; k < faces.size(); ++k)
    for (const H h : CGAL::halfedges_around_face(m.halfedge(F(faces[k])), m)) {
      const F across = m.face(m.opposite(h));
      if (across != ExactMesh::null_face() && number[across.idx()] != UINT32_MAX) join(parent, k, number[across.idx()]);
    }
  for (std::uint32_t k = 0; k < parent.size(); ++k) parent[k] = find_root(parent, k);
  return parent;
}

// One mesh of the two, its crowded faces and those joining two pieces of the other mesh split in
// halves across their longest edges (the face across each such edge too) until none is left, or
// larger than kLargerThanPartners times its partners; each new vertex is the exact midpoint of
// its edge, so the surface keeps its shape. A face's partners are the other mesh's faces whose
// boxes meet its box (as the other mesh was before its own splits): the halves keep those of
// their face's partners that meet their own boxes. The new faces take their face's near flag.
class CrowdedFaces {
 public:
  // `partners`: per face of m by index (an empty list for far faces), numbers into `boxes` and
  // `component` (their pieces), of the other mesh's candidate faces.
  CrowdedFaces(const ExactMesh& m, std::vector<std::vector<std::uint32_t>> partners, std::vector<CGAL::Bbox_3> boxes,
               std::vector<std::uint32_t> component)
      : source_(m), partners_(std::move(partners)), boxes_(std::move(boxes)), component_(std::move(component)) {}

  // The mesh with those faces split, or none where it has none; `near` (where given) grows with it.
  std::optional<ExactMesh> split(std::vector<std::uint8_t>* near) {
    std::vector<F> todo;
    for (const F f : source_.faces())
      if (to_split(source_, f)) todo.push_back(f);
    if (todo.empty()) return std::nullopt;
    ExactMesh m = source_;
    near_ = near;
    // At most a split per box of the other mesh, each adding two faces: no run away.
    for (std::size_t budget = boxes_.size(); !todo.empty() && budget > 0;) {
      const F f = todo.back();
      todo.pop_back();
      if (!to_split(m, f)) continue;
      --budget;
      for (const F g : split_across(m, longest_edge(m, f)))
        if (to_split(m, g)) todo.push_back(g);
    }
    return m;
  }

 private:
  bool to_split(const ExactMesh& m, F f) const {
    const auto& p = partners_[f.idx()];
    if (p.size() <= kCrowded && std::all_of(p.begin(), p.end(), [&](std::uint32_t k) { return component_[k] == component_[p.front()]; })) return false;
    std::vector<double> sizes;
    for (const std::uint32_t k : p) sizes.push_back(extent(boxes_[k]));
    const auto median = sizes.begin() + std::ptrdiff_t(sizes.size() / 2);
    std::nth_element(sizes.begin(), median, sizes.end());
    return extent(face_box(m, f)) > kLargerThanPartners * *median;
  }
  // The halfedge of f along its longest edge (the first of equals from f's halfedge on).
  static H longest_edge(const ExactMesh& m, F f) {
    H best = m.halfedge(f);
    for (H h = m.next(best); h != m.halfedge(f); h = m.next(h))
      if (CGAL::squared_distance(m.point(m.source(h)), m.point(m.target(h))) > CGAL::squared_distance(m.point(m.source(best)), m.point(m.target(best))))
        best = h;
    return best;
  }
  // Splits h's edge at its midpoint and both faces at it; returns the four faces.
  std::array<F, 4> split_across(ExactMesh& m, H h) {
    const std::array<F, 2> from{m.face(h), m.face(m.opposite(h))};
    const Point mid = CGAL::midpoint(m.point(m.source(h)), m.point(m.target(h)));
    const H to_mid = CGAL::Euler::split_edge(h, m);  // source(h) -> mid, followed by h: mid -> target(h)
    m.point(m.target(to_mid)) = mid;
    const H on_f = CGAL::Euler::split_face(to_mid, m.next(h), m);                                // mid -> h's opposite corner
    const H on_g = CGAL::Euler::split_face(m.opposite(h), m.next(m.opposite(to_mid)), m);  // mid -> the other's
    const std::array<F, 4> faces{m.face(on_f), m.face(m.opposite(on_f)), m.face(on_g), m.face(m.opposite(on_g))};
    const std::array<std::vector<std::uint32_t>, 2> before{partners_[from[0].idx()], partners_[from[1].idx()]};
    partners_.resize(m.num_faces());
    if (near_) near_->resize(m.num_faces());
    for (int k = 0; k < 4; ++k) {
      const CGAL::Bbox_3 box = face_box(m, faces[k]);
      auto& kept = partners_[faces[k].idx()];
      kept.clear();
      for (const std::uint32_t p : before[k / 2])
        if (CGAL::do_overlap(box, boxes_[p])) kept.push_back(p);
      if (near_) (*near_)[faces[k].idx()] = (*near_)[from[k / 2].idx()];
    }
    return faces;
  }

  const ExactMesh& source_;
  std::vector<std::vector<std::uint32_t>> partners_;
  const std::vector<CGAL::Bbox_3> boxes_;
  const std::vector<std::uint32_t> component_;
  std::vector<std::uint8_t>* near_ = nullptr;
};

// without_crowded_faces() from the meshes' meeting boxes.
Uncrowded split_crowded(const ExactMesh& a, const ExactMesh& b, const NearFaces& given, const MeetingBoxes& meeting) {
  const std::array<const ExactMesh*, 2> mesh{&a, &b};
  const auto na = std::uint32_t(meeting.faces[0].size());
  Uncrowded out;
  if (meeting.pairs.empty()) return out;
  for (int i = 0; i < 2; ++i) {
    const ExactMesh& other = *mesh[1 - i];
    std::vector<std::vector<std::uint32_t>> partners(mesh[i]->num_faces());
    for (const auto& [x, y] : meeting.pairs) partners[meeting.faces[i][i ? y - na : x]].push_back(i ? x : y - na);
    std::vector<CGAL::Bbox_3> boxes;
    for (const std::uint32_t f : meeting.faces[1 - i]) boxes.push_back(face_box(other, F(f)));
    std::vector<std::uint32_t> component = pieces_of(other, meeting.faces[1 - i]);
    const bool flags = given[i] && given[i]->size() == mesh[i]->num_faces();  // others are not flags of this mesh's faces
    std::vector<std::uint8_t> near = flags ? *given[i] : std::vector<std::uint8_t>();
    out.mesh[i] = CrowdedFaces(*mesh[i], std::move(partners), std::move(boxes), std::move(component)).split(flags ? &near : nullptr);
    if (out.mesh[i]) out.near[i] = std::move(near);
  }
  return out;
}

}  // namespace

Uncrowded without_crowded_faces(const ExactMesh& a, const ExactMesh& b, const NearFaces& given) {
  return split_crowded(a, b, given, meeting_boxes(a, b, given));
}

std::optional<ExactMesh> union_near_contact(const ExactMesh& a_in, const ExactMesh& b_in, bool check_self_intersections, const NearFaces& near_in,
                                            Threads threads, CoreClaims* claims, std::vector<NearestPoint>* nearest) {
  const MeetingBoxes meeting = meeting_boxes(a_in, b_in, near_in);
  const Uncrowded uncrowded = split_crowded(a_in, b_in, near_in, meeting);
  const ExactMesh& a = uncrowded.mesh[0] ? *uncrowded.mesh[0] : a_in;
  const ExactMesh& b = uncrowded.mesh[1] ? *uncrowded.mesh[1] : b_in;
  NearFaces near = near_in;
  for (int i = 0; i < 2; ++i)
    if (uncrowded.mesh[i] && !uncrowded.near[i].empty()) near[i] = &uncrowded.near[i];
  // CGAL's self-intersection test sees the faces of one corefinement only: one group then. The
  // boxes are compared again only where faces were split.
  const ContactGroups groups = uncrowded.mesh[0] || uncrowded.mesh[1] ? contact_groups(a, b, near, check_self_intersections)
                                                                      : groups_of(a, b, meeting, check_self_intersections);
  Operand oa{a, groups.of[0], {}, {}, {}}, ob{b, groups.of[1], {}, {}, {}};
  if (!build_parts(oa, groups.count) || !build_parts(ob, groups.count)) return std::nullopt;
  std::vector<NodeMaps> maps(groups.count);
  parallel_for(groups.count, threads, [&](std::size_t g) {
    const CoreClaims::Claim core(claims);
    maps[g] = corefine_group(oa, ob, g, check_self_intersections);
  });
  if (!join_patches(oa) || !join_patches(ob)) return std::nullopt;
  auto side_a = sides_of_patches(oa, ob, 0, maps);
  auto side_b = side_a ? sides_of_patches(ob, oa, 1, maps) : std::nullopt;
  if (!side_b) return std::nullopt;
  Soup soup = kept_faces({&oa, &ob}, {std::move(*side_a), std::move(*side_b)}, maps);
  auto mesh = closed_halfedge_mesh<ExactMesh>(soup.points.size(), soup.triangles, [&](std::size_t v) { return soup.points[v]; });
  if (mesh && nearest) *nearest = std::move(soup.nearest);  // its vertices are the soup's points, in order
  return mesh;
}

}  // namespace cutcell::geometry::detail
