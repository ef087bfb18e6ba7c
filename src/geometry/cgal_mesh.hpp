#pragma once
// Conversion of our meshes to CGAL's Surface_mesh (only for the CGAL translation units).
#include <cutcell/io.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>

namespace cutcell::geometry::detail {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;

inline SurfaceMesh to_surface_mesh(const TriangleMesh& m) {
  SurfaceMesh sm;
  sm.reserve(m.vertices.size(), m.triangles.size() * 3 / 2, m.triangles.size());
  for (const auto& v : m.vertices) sm.add_vertex(Kernel::Point_3(v[0], v[1], v[2]));
  for (const auto& t : m.triangles)
    sm.add_face(SurfaceMesh::Vertex_index(t[0]), SurfaceMesh::Vertex_index(t[1]), SurfaceMesh::Vertex_index(t[2]));
  return sm;
}

}  // namespace cutcell::geometry::detail
