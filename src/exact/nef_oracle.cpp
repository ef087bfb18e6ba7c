// --verify-exact=nef: each cut cell against CGAL's Nef polyhedron of (cell box ∩ solid). Slow
// (Nef booleans on the whole solid per cell), meant for small models and tests; it shares no
// code with either path.
#include <cutcell/exact.hpp>

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Nef_polyhedron_3.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/convert_nef_polyhedron_to_polygon_mesh.h>
#include <CGAL/boost/graph/generators.h>

#include <chrono>
#include <map>
#include <set>

namespace cutcell::exact {
namespace {
using K = CGAL::Exact_predicates_exact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<K::Point_3>;
using Nef = CGAL::Nef_polyhedron_3<K>;

// The body's shells (facets connected across edges), each as its own mesh: a Surface_mesh cannot
// hold two shells that touch at a vertex, so one mesh of the whole body would lose facets there.
std::vector<Mesh> shell_meshes(const TriangleMesh& m) {
  std::vector<std::uint32_t> parent(m.triangles.size());
  for (std::uint32_t t = 0; t < parent.size(); ++t) parent[t] = t;
  auto root = [&](std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> edge_owner;
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) {
      auto e = std::minmax(m.triangles[t][c], m.triangles[t][(c + 1) % 3]);
      auto [it, fresh] = edge_owner.emplace(e, t);
      if (!fresh) parent[root(t)] = root(it->second);
    }
  std::map<std::uint32_t, Mesh> shells;
  std::map<std::uint32_t, std::map<std::uint32_t, Mesh::Vertex_index>> vertex_of;
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t) {
    const auto r = root(t);
    Mesh& mesh = shells[r];
    std::array<Mesh::Vertex_index, 3> v;
    for (int c = 0; c < 3; ++c) {
      const auto id = m.triangles[t][c];
      auto [it, fresh] = vertex_of[r].emplace(id, Mesh::Vertex_index());
      if (fresh) it->second = mesh.add_vertex(K::Point_3(m.vertices[id][0], m.vertices[id][1], m.vertices[id][2]));
      v[c] = it->second;
    }
    mesh.add_face(v[0], v[1], v[2]);
  }
  std::vector<Mesh> out;
  for (auto& [r, mesh] : shells) out.push_back(std::move(mesh));
  return out;
}
}  // namespace

void verify_nef(const Grid& grid, const Body& body, const mesh::BodyCells& cells, double tolerance, VerifyReport& report) {
  const auto t0 = std::chrono::steady_clock::now();
  report.method = "nef";
  // The solid is the symmetric difference of its shells (a cavity's shell lies inside its outer
  // one), and a point is inside when an odd number of shells hold it.
  const auto shells = shell_meshes(body.mesh);
  Nef solid;
  std::vector<CGAL::Side_of_triangle_mesh<Mesh, K>> sides;
  for (const auto& shell : shells) {
    solid = solid ^ Nef(shell);
    sides.emplace_back(shell);
  }
  auto side_of = [&](const K::Point_3& p) {
    int inside = 0;
    for (const auto& side : sides) inside += side(p) == CGAL::ON_BOUNDED_SIDE;
    return inside % 2 ? CGAL::ON_BOUNDED_SIDE : CGAL::ON_UNBOUNDED_SIDE;
  };
  // Planes that hold an input triangle: only there can a box face be a wall.
  std::array<std::set<double>, 3> wall_planes;
  for (const auto& t : body.mesh.triangles)
    for (int a = 0; a < 3; ++a)
      if (body.mesh.vertices[t[0]][a] == body.mesh.vertices[t[1]][a] && body.mesh.vertices[t[0]][a] == body.mesh.vertices[t[2]][a])
        wall_planes[a].insert(body.mesh.vertices[t[0]][a]);
  for (const auto& c : cells.cells) {
    if (!c.cut) continue;
    const auto idx = grid.cell_index(c.cell);
    std::array<K::FT, 3> lo, hi;
    for (int a = 0; a < 3; ++a) lo[a] = grid.plane[a][idx[a]], hi[a] = grid.plane[a][idx[a] + 1];
    Mesh box;
    CGAL::make_hexahedron(K::Point_3(lo[0], lo[1], lo[2]), K::Point_3(hi[0], lo[1], lo[2]), K::Point_3(hi[0], hi[1], lo[2]),
                          K::Point_3(lo[0], hi[1], lo[2]), K::Point_3(lo[0], hi[1], hi[2]), K::Point_3(lo[0], lo[1], hi[2]),
                          K::Point_3(hi[0], lo[1], hi[2]), K::Point_3(hi[0], hi[1], hi[2]), box);
    const Nef part = solid * Nef(box);
    Mesh out;
    CGAL::convert_nef_polyhedron_to_polygon_mesh(part, out, true);
    double vf = 0;
    std::array<double, 6> af{};
    if (out.number_of_faces() > 0) {
      vf = CGAL::to_double(CGAL::Polygon_mesh_processing::volume(out) / ((hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2])));
      std::array<K::FT, 6> area{0, 0, 0, 0, 0, 0};
      for (auto f : out.faces()) {
        // (triangulated faces) A face on the box's plane counts only where the solid goes on
        // beyond the plane: the wall rule's "strictly inside".
        std::vector<K::Point_3> p;
        for (auto v : CGAL::vertices_around_face(out.halfedge(f), out)) p.push_back(out.point(v));
        for (int a = 0; a < 3; ++a)
          for (int side = 0; side < 2; ++side) {
            const K::FT& plane = side ? hi[a] : lo[a];
            if (!std::all_of(p.begin(), p.end(), [&](const K::Point_3& q) { return q[a] == plane; })) continue;
            const int u = (a + 1) % 3, v = (a + 2) % 3;
            K::FT twice = 0;
            for (std::size_t k = 0; k < p.size(); ++k) twice += p[k][u] * p[(k + 1) % p.size()][v] - p[k][v] * p[(k + 1) % p.size()][u];
            std::array<K::FT, 3> beyond{(p[0][0] + p[1][0] + p[2][0]) / 3, (p[0][1] + p[1][1] + p[2][1]) / 3,
                                        (p[0][2] + p[1][2] + p[2][2]) / 3};
            beyond[a] += (side ? 1 : -1) * (hi[a] - lo[a]) / 1000000;
            const bool may_be_wall = wall_planes[a].count(grid.plane[a][idx[a] + side]) > 0;
            if (!may_be_wall || side_of(K::Point_3(beyond[0], beyond[1], beyond[2])) == CGAL::ON_BOUNDED_SIDE)
              area[2 * a + side] += CGAL::abs(twice) / 2;
          }
      }
      for (int d = 0; d < 6; ++d) {
        const int a = d / 2, u = (a + 1) % 3, v = (a + 2) % 3;
        af[d] = CGAL::to_double(area[d] / ((hi[u] - lo[u]) * (hi[v] - lo[v])));
      }
    }
    ++report.cells;
    auto check = [&](const std::string& q, double fast, double exact, double& max) {
      const double dd = std::abs(fast - exact);
      max = std::max(max, dd);
      if (dd > tolerance) report.over_tolerance.push_back({c.cell, body.id, q, fast, exact});
    };
    check("vf", c.vf, vf, report.max_vf);
    for (int d = 0; d < 6; ++d) check("af[" + std::to_string(d) + "]", c.af[d], af[d], report.max_af);
  }
  report.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace cutcell::exact
