#include <cutcell/io.hpp>

#include <unordered_map>

namespace cutcell::io {
namespace {
struct Vec3Hash {
  std::size_t operator()(const Vec3& v) const {
    std::size_t h = 0;
    for (double x : v) h = h * 1000003u ^ std::hash<double>{}(x);
    return h;
  }
};
}  // namespace

TriangleMesh weld(const TriangleSoup& soup, const WarningSink& warn) {
  TriangleMesh mesh;
  std::unordered_map<Vec3, std::uint32_t, Vec3Hash> index;
  index.reserve(soup.corners.size() / 2);
  auto vertex_of = [&](Vec3 v) {
    for (double& x : v) x += 0.0;  // -0.0 welds with 0.0
    auto [it, inserted] = index.try_emplace(v, static_cast<std::uint32_t>(mesh.vertices.size()));
    if (inserted) mesh.vertices.push_back(v);
    return it->second;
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
  if (dropped && warn)
    warn(soup.source + ": dropped " + std::to_string(dropped) +
         " facet(s) with coincident corners (first: facet " + std::to_string(first_dropped) + ")");
  return mesh;
}

}  // namespace cutcell::io
