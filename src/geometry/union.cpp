// Union of intersecting bodies (the paper's "Union" step): corefinement with CGAL's exact kernel
// where its preconditions hold, Nef polyhedra otherwise (it was measured 50x slower here, so it
// is the fallback). Disjoint bodies are left alone.
#include <cutcell/error.hpp>
#include <cutcell/geometry.hpp>

#include "geometry/cgal_mesh.hpp"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Nef_polyhedron_3.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/intersection.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/triangulate_faces.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/convert_nef_polyhedron_to_polygon_mesh.h>

#include <map>
#include <numeric>

namespace cutcell::geometry {
namespace PMP = CGAL::Polygon_mesh_processing;
namespace {

using EK = CGAL::Exact_predicates_exact_constructions_kernel;
using ExactMesh = CGAL::Surface_mesh<EK::Point_3>;
using Nef = CGAL::Nef_polyhedron_3<EK>;

ExactMesh to_exact(const TriangleMesh& m) {
  ExactMesh sm;
  for (const auto& v : m.vertices) sm.add_vertex(EK::Point_3(v[0], v[1], v[2]));
  for (const auto& t : m.triangles)
    sm.add_face(ExactMesh::Vertex_index(t[0]), ExactMesh::Vertex_index(t[1]), ExactMesh::Vertex_index(t[2]));
  return sm;
}

// Rounds the exact result to doubles, welding equal points again.
TriangleMesh to_rounded(const ExactMesh& sm) {
  TriangleMesh m;
  std::vector<std::uint32_t> index(sm.number_of_vertices());
  std::map<Vec3, std::uint32_t> weld;
  for (auto v : sm.vertices()) {
    const auto& p = sm.point(v);
    const Vec3 q{CGAL::to_double(p.x()) + 0.0, CGAL::to_double(p.y()) + 0.0, CGAL::to_double(p.z()) + 0.0};
    auto [it, inserted] = weld.try_emplace(q, std::uint32_t(m.vertices.size()));
    if (inserted) m.vertices.push_back(q);
    index[v.idx()] = it->second;
  }
  for (auto f : sm.faces()) {
    Tri t{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) t[k++] = index[v.idx()];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;  // collapsed by rounding
    m.triangles.push_back(t);
    m.facet.push_back(std::uint32_t(m.triangles.size()));
  }
  return m;
}

ExactMesh union_by_nef(const std::vector<const Body*>& group) {
  Nef result;
  for (const Body* b : group) {
    ExactMesh sm = to_exact(b->mesh);
    result += Nef(sm);
  }
  ExactMesh out;
  CGAL::convert_nef_polyhedron_to_polygon_mesh(result, out, /*triangulate_all_faces=*/true);
  return out;
}

ExactMesh union_group(const std::vector<const Body*>& group, std::string& method) {
  ExactMesh acc = to_exact(group.front()->mesh);
  try {
    for (std::size_t i = 1; i < group.size(); ++i) {
      ExactMesh next = to_exact(group[i]->mesh), out;
      if (!PMP::corefine_and_compute_union(acc, next, out)) throw std::runtime_error("non-manifold result");
      acc = std::move(out);
    }
    method = "corefinement";
    return acc;
  } catch (const std::exception&) {
    // Contacts along edges or vertices give non-manifold results that corefinement refuses.
    method = "nef";
    return union_by_nef(group);
  }
}

std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace

UnionReport union_intersecting_bodies(std::vector<Body>& bodies, const WarningSink& warn) {
  UnionReport report;
  if (bodies.size() < 2) return report;
  std::vector<detail::SurfaceMesh> meshes;
  for (const auto& b : bodies) meshes.push_back(detail::to_surface_mesh(b.mesh));
  std::vector<std::uint32_t> parent(bodies.size());
  std::iota(parent.begin(), parent.end(), 0u);
  for (std::size_t i = 0; i < bodies.size(); ++i)
    for (std::size_t j = i + 1; j < bodies.size(); ++j)
      if (PMP::do_intersect(meshes[i], meshes[j], CGAL::parameters::do_overlap_test_of_bounded_sides(true),
                            CGAL::parameters::do_overlap_test_of_bounded_sides(true)))
        parent[find_root(parent, std::uint32_t(i))] = find_root(parent, std::uint32_t(j));
  std::vector<Body> out;
  for (std::uint32_t root = 0; root < bodies.size(); ++root) {
    std::vector<const Body*> group;
    for (std::uint32_t i = 0; i < bodies.size(); ++i)
      if (find_root(parent, i) == root) group.push_back(&bodies[i]);
    if (group.empty()) continue;
    if (group.size() == 1) {
      out.push_back(*group.front());
      continue;
    }
    std::string method;
    const ExactMesh exact = union_group(group, method);
    Body u;
    u.id = group.front()->id;
    u.source = "union of";
    std::string ids;
    for (const Body* b : group) u.source += " " + b->source, ids += (ids.empty() ? "" : "+") + std::to_string(b->id);
    u.mesh = to_rounded(exact);
    if (u.mesh.triangles.empty()) fail(ErrorKind::Geometry, u.source + ": the union is empty");
    report.groups.push_back({ids, method, u.mesh.triangles.size(), CGAL::to_double(PMP::volume(exact))});
    if (warn) warn("bodies " + ids + " intersect: meshed as their union (" + method + "), body id " + std::to_string(u.id));
    out.push_back(std::move(u));
  }
  bodies = std::move(out);
  return report;
}

}  // namespace cutcell::geometry
