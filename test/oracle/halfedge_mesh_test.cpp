// The union's halfedge meshes (src/geometry/cgal_mesh.hpp): a closed, consistently oriented mesh is
// built directly, with the connectivity CGAL's add_face() gives it; any other mesh is refused, so
// that the caller falls back to add_face().
#include "geometry/cgal_mesh.hpp"
#include "shapes.hpp"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/boost/graph/helpers.h>
#include <gtest/gtest.h>

namespace cutcell::geometry {
namespace {

using EK = CGAL::Exact_predicates_exact_constructions_kernel;
using ExactMesh = CGAL::Surface_mesh<EK::Point_3>;
using detail::closed_halfedge_mesh;
using detail::SurfaceMesh;
using namespace cutcell::test;

template <class Mesh>
Mesh by_add_face(const TriangleMesh& m) {
  Mesh sm;
  for (const auto& v : m.vertices) sm.add_vertex(typename Mesh::Point(v[0], v[1], v[2]));
  for (const auto& t : m.triangles)
    sm.add_face(typename Mesh::Vertex_index(t[0]), typename Mesh::Vertex_index(t[1]), typename Mesh::Vertex_index(t[2]));
  return sm;
}

// Same faces (corners in order from each face's halfedge), same edges in the same order, same
// points; a valid closed halfedge mesh.
template <class Mesh>
::testing::AssertionResult same_as_add_face(const TriangleMesh& m) {
  const auto direct = closed_halfedge_mesh<Mesh>(m);
  if (!direct) return ::testing::AssertionFailure() << "refused";
  const Mesh reference = by_add_face<Mesh>(m);
  if (reference.number_of_faces() != m.triangles.size()) return ::testing::AssertionFailure() << "add_face dropped faces";
  if (!CGAL::is_valid_polygon_mesh(*direct) || !CGAL::is_closed(*direct)) return ::testing::AssertionFailure() << "not a valid closed mesh";
  if (direct->number_of_vertices() != reference.number_of_vertices() || direct->number_of_edges() != reference.number_of_edges() ||
      direct->number_of_faces() != reference.number_of_faces())
    return ::testing::AssertionFailure() << "counts differ";
  for (auto v : reference.vertices())
    if (direct->point(v) != reference.point(v)) return ::testing::AssertionFailure() << "point " << v.idx() << " differs";
  for (auto f : reference.faces()) {
    auto a = direct->halfedge(f), b = reference.halfedge(f);
    for (int k = 0; k < 3; ++k, a = direct->next(a), b = reference.next(b))
      if (direct->target(a) != reference.target(b)) return ::testing::AssertionFailure() << "face " << f.idx() << " differs";
  }
  for (auto e : reference.edges()) {
    const auto a = direct->halfedge(e), b = reference.halfedge(e);
    if (direct->source(a) != reference.source(b) || direct->target(a) != reference.target(b))
      return ::testing::AssertionFailure() << "edge " << e.idx() << " differs";
  }
  for (auto v : direct->vertices())
    if (direct->target(direct->halfedge(v)) != v || CGAL::degree(v, *direct) != CGAL::degree(v, reference))
      return ::testing::AssertionFailure() << "vertex " << v.idx() << "'s star differs";
  return ::testing::AssertionSuccess();
}

TEST(HalfedgeMesh, ClosedMeshesGetAddFacesConnectivity) {
  EXPECT_TRUE(same_as_add_face<SurfaceMesh>(box({0, 0, 0}, {1, 2, 3})));
  EXPECT_TRUE(same_as_add_face<ExactMesh>(box({0, 0, 0}, {1, 2, 3})));
  EXPECT_TRUE(same_as_add_face<ExactMesh>(torus({0, 0, 0}, 3, 1, 24, 16)));
  EXPECT_TRUE(same_as_add_face<SurfaceMesh>(uv_sphere({1, 2, 3}, 2, 12, 20)));
  // Two shells in one mesh.
  EXPECT_TRUE(same_as_add_face<ExactMesh>(merged(box({0, 0, 0}, {1, 1, 1}), octahedron({5, 0, 0}, 1))));
}

TEST(HalfedgeMesh, OtherMeshesAreRefused) {
  const TriangleMesh cube = box({0, 0, 0}, {1, 1, 1});
  TriangleMesh open = cube;
  open.triangles.pop_back();
  EXPECT_FALSE(closed_halfedge_mesh<ExactMesh>(open));
  TriangleMesh turned = cube;  // one facet facing the other way
  std::swap(turned.triangles[3][1], turned.triangles[3][2]);
  EXPECT_FALSE(closed_halfedge_mesh<ExactMesh>(turned));
  TriangleMesh doubled = cube;  // a facet twice: its edges are used three times
  doubled.triangles.push_back(doubled.triangles[0]);
  EXPECT_FALSE(closed_halfedge_mesh<ExactMesh>(doubled));
  TriangleMesh collapsed = cube;
  collapsed.triangles[0][1] = collapsed.triangles[0][0];
  EXPECT_FALSE(closed_halfedge_mesh<ExactMesh>(collapsed));
  TriangleMesh out_of_range = cube;
  out_of_range.triangles[0][2] = std::uint32_t(cube.vertices.size());
  EXPECT_FALSE(closed_halfedge_mesh<ExactMesh>(out_of_range));
  // Two cubes along one edge (four facets at it) and at one corner (two fans at a point): closed
  // and oriented, but no halfedge mesh holds them whole.
  EXPECT_FALSE(closed_halfedge_mesh<ExactMesh>(welded(merged(cube, box({1, 1, 0}, {2, 2, 1})))));
  const TriangleMesh pinched = welded(merged(cube, box({1, 1, 1}, {2, 2, 2})));
  EXPECT_FALSE(closed_halfedge_mesh<ExactMesh>(pinched));
  // The fallback keeps what add_face() keeps.
  EXPECT_EQ(detail::halfedge_mesh<ExactMesh>(pinched).number_of_faces(), by_add_face<ExactMesh>(pinched).number_of_faces());
  EXPECT_EQ(detail::halfedge_mesh<ExactMesh>(open).number_of_faces(), open.triangles.size());
}

}  // namespace
}  // namespace cutcell::geometry
