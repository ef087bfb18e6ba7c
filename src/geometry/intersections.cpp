// Self-intersection and body-body checks with CGAL's filtered exact predicates (Epick).
#include "geometry/cgal_mesh.hpp"

#include <cutcell/error.hpp>
#include <cutcell/geometry.hpp>

#include <CGAL/Polygon_mesh_processing/self_intersections.h>

namespace cutcell::geometry {
namespace PMP = CGAL::Polygon_mesh_processing;
using detail::SurfaceMesh;

namespace {
struct FirstPairFound {};
}  // namespace

void check_self_intersections(const Body& body) {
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
    PMP::self_intersections(sm, Out{&pair});
  } catch (const FirstPairFound&) {
    fail(ErrorKind::Geometry, body.source + ": the surface intersects itself: facets " +
                                  std::to_string(body.mesh.facet[pair.first.idx()]) + " and " +
                                  std::to_string(body.mesh.facet[pair.second.idx()]) +
                                  " cross; repair the model (or split it into bodies for the union step)");
  }
}

}  // namespace cutcell::geometry
