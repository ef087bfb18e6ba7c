#include <cutcell/io.hpp>

namespace cutcell::io {

// A closed mesh has about half as many vertices as facets.
Welder::Welder(std::string source, std::size_t facets_expected) : source_(std::move(source)), index_(3 * facets_expected / 4) {
  mesh_.triangles.reserve(facets_expected);
  mesh_.facet.reserve(facets_expected);
}

void Welder::add_facet(const Vec3& a, const Vec3& b, const Vec3& c) {
  ++facets_;
  const auto vertex_of = [&](Vec3 v) {
    for (double& x : v) x += 0.0;  // -0.0 welds with 0.0, and is stored as 0.0
    return index_.insert(v);
  };
  const Tri t{vertex_of(a), vertex_of(b), vertex_of(c)};
  if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
    if (dropped_++ == 0) first_dropped_ = facets_;
    return;
  }
  mesh_.triangles.push_back(t);
  mesh_.facet.push_back(static_cast<std::uint32_t>(facets_));
}

TriangleMesh Welder::finish(const WarningSink& warn) && {
  mesh_.vertices = std::move(index_).release();  // the vertices, not a copy of them
  if (dropped_ && warn)
    warn(source_ + ": dropped " + std::to_string(dropped_) + " facet(s) with coincident corners (first: facet " + std::to_string(first_dropped_) + ")");
  return std::move(mesh_);
}

TriangleMesh weld(const TriangleSoup& soup, const WarningSink& warn) {
  Welder welder(soup.source, soup.corners.size() / 3);
  for (std::size_t f = 0; f * 3 < soup.corners.size(); ++f) welder.add_facet(soup.corners[3 * f], soup.corners[3 * f + 1], soup.corners[3 * f + 2]);
  return std::move(welder).finish(warn);
}

}  // namespace cutcell::io
