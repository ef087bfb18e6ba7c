#include "exact_oracle.hpp"

#include <CGAL/AABB_face_graph_triangle_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/clip.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>

namespace cutcell::test {
namespace PMP = CGAL::Polygon_mesh_processing;
using K = CGAL::Exact_predicates_exact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<K::Point_3>;

struct ExactOracle::Impl {
  Mesh mesh;
  std::unique_ptr<CGAL::Side_of_triangle_mesh<Mesh, K>> side;
};

ExactOracle::ExactOracle(const TriangleMesh& m) : impl_(std::make_unique<Impl>()) {
  for (const auto& v : m.vertices) impl_->mesh.add_vertex(K::Point_3(v[0], v[1], v[2]));
  for (const auto& t : m.triangles)
    impl_->mesh.add_face(Mesh::Vertex_index(t[0]), Mesh::Vertex_index(t[1]), Mesh::Vertex_index(t[2]));
  impl_->side = std::make_unique<CGAL::Side_of_triangle_mesh<Mesh, K>>(impl_->mesh);
}

ExactOracle::~ExactOracle() = default;

bool ExactOracle::inside(const Vec3& p) const {
  return (*impl_->side)(K::Point_3(p[0], p[1], p[2])) == CGAL::ON_BOUNDED_SIDE;
}

OracleCell ExactOracle::cell(const Grid& g, CellId id) const {
  const auto idx = g.cell_index(id);
  std::array<K::FT, 3> lo, hi;
  for (int a = 0; a < 3; ++a) lo[a] = g.plane[a][idx[a]], hi[a] = g.plane[a][idx[a] + 1];
  Mesh clipped = impl_->mesh;
  K::Iso_cuboid_3 box(K::Point_3(lo[0], lo[1], lo[2]), K::Point_3(hi[0], hi[1], hi[2]));
  PMP::clip(clipped, box, CGAL::parameters::clip_volume(true));
  OracleCell out{};
  if (clipped.number_of_faces() == 0) return out;
  out.vf = CGAL::to_double(PMP::volume(clipped) / ((hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2])));
  // Cap faces lie exactly in the box's planes; their projected areas are the face fractions.
  std::array<K::FT, 6> area{0, 0, 0, 0, 0, 0};
  for (auto f : clipped.faces()) {
    std::vector<K::Point_3> p;
    for (auto v : CGAL::vertices_around_face(clipped.halfedge(f), clipped)) p.push_back(clipped.point(v));
    for (int a = 0; a < 3; ++a)
      for (int side = 0; side < 2; ++side) {
        const K::FT& plane = side ? hi[a] : lo[a];
        bool on = true;
        for (const auto& q : p) on = on && q[a] == plane;
        if (!on) continue;
        const int u = (a + 1) % 3, v = (a + 2) % 3;
        K::FT twice = 0;
        for (std::size_t k = 0; k < p.size(); ++k) {
          const auto& s = p[k];
          const auto& t = p[(k + 1) % p.size()];
          twice += s[u] * t[v] - s[v] * t[u];
        }
        area[2 * a + side] += CGAL::abs(twice) / 2;
      }
  }
  for (int d = 0; d < 6; ++d) {
    const int a = d / 2, u = (a + 1) % 3, v = (a + 2) % 3;
    out.af[d] = CGAL::to_double(area[d] / ((hi[u] - lo[u]) * (hi[v] - lo[v])));
  }
  return out;
}

}  // namespace cutcell::test
