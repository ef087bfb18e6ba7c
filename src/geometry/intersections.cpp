// Self-intersection and body-body checks with CGAL's filtered exact predicates (Epick).
#include "geometry/cgal_mesh.hpp"

#include <cutcell/error.hpp>
#include <cutcell/geometry.hpp>

#include <CGAL/Polygon_mesh_processing/intersection.h>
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

void check_bodies_disjoint(const std::vector<Body>& bodies) {
  std::vector<SurfaceMesh> meshes;
  meshes.reserve(bodies.size());
  for (const auto& b : bodies) meshes.push_back(detail::to_surface_mesh(b.mesh));
  for (std::size_t i = 0; i < bodies.size(); ++i)
    for (std::size_t j = i + 1; j < bodies.size(); ++j)
      if (PMP::do_intersect(meshes[i], meshes[j], CGAL::parameters::do_overlap_test_of_bounded_sides(true),
                            CGAL::parameters::do_overlap_test_of_bounded_sides(true)))
        fail(ErrorKind::Geometry, "bodies " + std::to_string(bodies[i].id) + " (" + bodies[i].source + ") and " +
                                      std::to_string(bodies[j].id) + " (" + bodies[j].source +
                                      ") intersect, touch or are nested; the union of overlapping bodies is not "
                                      "implemented yet: merge them into one closed surface first");
}

}  // namespace cutcell::geometry
