// Self-intersection and body-body checks with CGAL's filtered exact predicates (Epick).
#include "geometry/cgal_mesh.hpp"

#include <cutcell/error.hpp>
#include <cutcell/geometry.hpp>

#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/box_intersection_d.h>

#include <algorithm>

namespace cutcell::geometry {
namespace PMP = CGAL::Polygon_mesh_processing;
using detail::SurfaceMesh;

namespace {
struct FirstPairFound {};

using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::uint32_t>;

Box box_of(const TriangleMesh& m, std::uint32_t t) {
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = hi[a] = m.vertices[m.triangles[t][0]][a];
    for (int c = 1; c < 3; ++c) lo[a] = std::min(lo[a], m.vertices[m.triangles[t][c]][a]), hi[a] = std::max(hi[a], m.vertices[m.triangles[t][c]][a]);
  }
  return Box(lo, hi, t);
}

// The changed facets and every facet whose box meets one of theirs: the only ones that can be in
// an intersecting pair when the unchanged facets are known not to intersect each other.
std::vector<SurfaceMesh::Face_index> facets_near(const TriangleMesh& m, const std::vector<std::uint8_t>& changed) {
  std::vector<Box> all, moved;
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t) {
    all.push_back(box_of(m, t));
    if (changed[t]) moved.push_back(all.back());
  }
  std::vector<std::uint8_t> keep(changed);
  CGAL::box_intersection_d(moved.begin(), moved.end(), all.begin(), all.end(),
                           [&](const Box&, const Box& b) { keep[b.info()] = 1; });
  std::vector<SurfaceMesh::Face_index> faces;
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t)
    if (keep[t]) faces.push_back(SurfaceMesh::Face_index(t));
  return faces;
}
}  // namespace

void check_self_intersections(const Body& body, const std::vector<std::uint8_t>* changed) {
  SurfaceMesh sm = detail::to_surface_mesh(body.mesh);
  std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index> pair;
  struct Out {
    std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index>* dst;
    Out& operator*() { return *this; }
    Out& operator++() { return *this; }
    Out operator++(int) { return *this; }
    Out& operator=(const std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index>& p) {
      *dst = p;
      throw FirstPairFound{};
    }
  };
  try {
    if (changed)
      PMP::self_intersections(facets_near(body.mesh, *changed), sm, Out{&pair});
    else
      PMP::self_intersections(sm, Out{&pair});
  } catch (const FirstPairFound&) {
    fail(ErrorKind::Geometry, body.source + ": the surface intersects itself: facets " +
                                  std::to_string(body.mesh.facet[pair.first.idx()]) + " and " +
                                  std::to_string(body.mesh.facet[pair.second.idx()]) +
                                  " cross; repair the model (or split it into bodies for the union step)");
  }
}

}  // namespace cutcell::geometry
