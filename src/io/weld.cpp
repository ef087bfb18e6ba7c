#include <cutcell/io.hpp>

#include <cutcell/position_table.hpp>

namespace cutcell::io {

TriangleMesh weld(const TriangleSoup& soup, const WarningSink& warn) {
  TriangleMesh mesh;
  PositionTable index(soup.corners.size() / 4);  // a closed mesh has about half as many vertices as triangles
  auto vertex_of = [&](Vec3 v) {
    for (double& x : v) x += 0.0;  // -0.0 welds with 0.0, and is stored as 0.0
    return index.insert(v);
  };
  std::size_t dropped = 0, first_dropped = 0;
  for (std::size_t f = 0; f * 3 < soup.corners.size(); ++f) {
    Tri t{vertex_of(soup.corners[3 * f]), vertex_of(soup.corners[3 * f + 1]), vertex_of(soup.corners[3 * f + 2])};
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      if (dropped++ == 0) first_dropped = f + 1;
      continue;
    }
    mesh.triangles.push_back(t);
    mesh.facet.push_back(static_cast<std::uint32_t>(f + 1));
  }
  mesh.vertices = std::move(index).release();  // the vertices, not a copy of them
  if (dropped && warn)
    warn(soup.source + ": dropped " + std::to_string(dropped) +
         " facet(s) with coincident corners (first: facet " + std::to_string(first_dropped) + ")");
  return mesh;
}

}  // namespace cutcell::io
