#include <cutcell/io.hpp>

#include <algorithm>
#include <stdexcept>

namespace cutcell::io {

// A closed mesh has about half as many vertices as facets.
Welder::Welder(std::string source, std::size_t facets_expected) : source_(std::move(source)), index_(3 * facets_expected / 4) {
  mesh_.triangles.reserve(facets_expected);
  mesh_.facet.reserve(facets_expected);
}

namespace {
// -0.0 welds with 0.0, and is stored as 0.0. Built whole: the coordinates changed one by one in
// place and the point then read whole stalled on store forwarding.
Vec3 welded_position(const Vec3& v) { return {v[0] + 0.0, v[1] + 0.0, v[2] + 0.0}; }
}  // namespace

// The two ways of adding facets number vertices differently (by position here, by listed point
// there): mixed, a facet's corners would name the wrong vertices.
void Welder::add_facet(const Vec3& a, const Vec3& b, const Vec3& c) {
  if (indexed_) throw std::logic_error("Welder::add_facet after list_points: use add_facet_of");
  add_triangle({index_.insert(welded_position(a)), index_.insert(welded_position(b)), index_.insert(welded_position(c))});
}

void Welder::list_points(const std::vector<Vec3>& points) {
  if (indexed_ || facets_ > 0) throw std::logic_error("Welder::list_points: once, before any facet");
  indexed_ = true;
  listed_.resize(points.size());
  for (std::size_t p = 0; p < points.size(); ++p) listed_[p] = index_.insert(welded_position(points[p]));
  vertex_.assign(index_.size(), PositionTable::kNone);
  mesh_.vertices.reserve(index_.size());
}

void Welder::add_facet_of(std::uint64_t i, std::uint64_t j, std::uint64_t k) {
  // The readers check their indices against the list and name the file and facet; this only
  // keeps a reader's bug from writing out of bounds.
  if (!indexed_) throw std::logic_error("Welder::add_facet_of without list_points");
  if (std::max({i, j, k}) >= listed_.size()) throw std::logic_error("Welder::add_facet_of: an index past the listed points");
  const auto vertex_of = [&](std::uint64_t p) {
    std::uint32_t& v = vertex_[listed_[p]];
    if (v == PositionTable::kNone) v = std::uint32_t(mesh_.vertices.size()), mesh_.vertices.push_back(index_.key(listed_[p]));
    return v;
  };
  add_triangle({vertex_of(i), vertex_of(j), vertex_of(k)});
}

void Welder::add_triangle(const Tri& t) {
  ++facets_;
  if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
    if (dropped_++ == 0) first_dropped_ = facets_;
    return;
  }
  mesh_.triangles.push_back(t);
  mesh_.facet.push_back(static_cast<std::uint32_t>(facets_));
}

TriangleMesh Welder::finish(const WarningSink& warn) && {
  // The vertices, not a copy of them (with listed points, mesh_ has them in the order of use)
  if (!indexed_) mesh_.vertices = std::move(index_).release();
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
