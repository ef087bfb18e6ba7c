// Our self-intersection test against CGAL's PMP::self_intersections, whose rules it follows: on
// random pairs of triangles with lattice corners (coplanar, collinear and touching cases are
// common there) and on every pair of real meshes, self-intersecting ones included.
#include "checks.hpp"

#include <cutcell/error.hpp>
#include <cutcell/geometry.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <optional>
#include <random>

namespace cutcell::test {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using SM = CGAL::Surface_mesh<K::Point_3>;
namespace PMP = CGAL::Polygon_mesh_processing;

// CGAL's pairs; none at all when the mesh is not a manifold Surface_mesh can hold (one that
// check_topology accepts can still have a vertex where two cones of facets meet).
std::optional<std::vector<std::pair<std::uint32_t, std::uint32_t>>> cgal_pairs(const TriangleMesh& m) {
  SM sm;
  for (const auto& v : m.vertices) sm.add_vertex(K::Point_3(v[0], v[1], v[2]));
  for (const auto& t : m.triangles)
    if (sm.add_face(SM::Vertex_index(t[0]), SM::Vertex_index(t[1]), SM::Vertex_index(t[2])) == SM::null_face()) return std::nullopt;
  std::vector<std::pair<SM::Face_index, SM::Face_index>> faces;
  PMP::self_intersections(sm, std::back_inserter(faces));
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
  for (const auto& [f, g] : faces) pairs.push_back(std::minmax(std::uint32_t(f.idx()), std::uint32_t(g.idx())));
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

bool collinear(const Vec3& a, const Vec3& b, const Vec3& c) { return norm(cross(b - a, c - a)) == 0; }

// Two triangles with corners on a small lattice, sharing `shared` corners (an edge traversed the
// other way, as in an oriented mesh, when two), scaled so that differences are not all exact.
TriangleMesh random_pair(std::mt19937_64& rng, int shared, double scale, const Vec3& offset) {
  std::uniform_int_distribution<int> coord(0, 3);
  auto lattice = [&] {
    Vec3 p;
    for (double& x : p) x = coord(rng) * scale;
    return p + offset;
  };
  TriangleMesh m;
  auto fresh = [&] {
    for (;;) {
      const Vec3 p = lattice();
      if (std::find(m.vertices.begin(), m.vertices.end(), p) == m.vertices.end()) {
        m.vertices.push_back(p);
        return std::uint32_t(m.vertices.size() - 1);
      }
    }
  };
  const std::uint32_t u = fresh(), v = fresh(), r = fresh();
  m.triangles.push_back({u, v, r});
  if (shared == 2) m.triangles.push_back({v, u, fresh()});
  if (shared == 1) m.triangles.push_back({u, fresh(), fresh()});
  if (shared == 0) m.triangles.push_back({fresh(), fresh(), fresh()});
  m.facet = {1, 2};
  return m;
}

TEST(SelfIntersections, RandomLatticePairsMatchCgal) {
  std::mt19937_64 rng(20261216);
  int tested = 0, intersecting[3] = {0, 0, 0};
  for (int n = 0; n < 60000; ++n) {
    const int shared = n % 3;
    const double scale = std::array<double, 3>{1.0, 0.1, 1.0 / 3}[(n / 3) % 3];
    const Vec3 offset = (n / 9) % 2 ? Vec3{0.7, -1.3, 2.9} : Vec3{0, 0, 0};
    const TriangleMesh m = random_pair(rng, shared, scale, offset);
    bool degenerate = false;
    for (const auto& t : m.triangles) degenerate |= collinear(m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]);
    if (degenerate) continue;
    const bool ours = !geometry::self_intersections(m, nullptr, 1).empty();
    const auto pairs = cgal_pairs(m);
    ASSERT_TRUE(pairs) << "case " << n;
    const bool cgal = !pairs->empty();
    std::string corners;
    for (const auto& t : m.triangles)
      for (auto c : t) corners += " (" + std::to_string(m.vertices[c][0]) + "," + std::to_string(m.vertices[c][1]) + "," + std::to_string(m.vertices[c][2]) + ")";
    ASSERT_EQ(ours, cgal) << "case " << n << " (" << shared << " shared corners):" << corners;
    ++tested;
    intersecting[shared] += ours;
  }
  EXPECT_GT(tested, 40000);
  for (int s = 0; s < 3; ++s) EXPECT_GT(intersecting[s], 100) << s << " shared corners: too few intersecting cases to test";
}

// Every intersecting pair, on closed real meshes: valid ones (no pair) and self-intersecting ones
// (many), so that both answers are checked on real geometry.
TEST(SelfIntersections, RealMeshesGiveCgalsPairs) {
  int compared = 0, with_pairs = 0;
  for (const char* f : {"elephant.off", "knot1.off", "rotor.off", "anchor.off", "fandisk_large.off", "turbine.off", "bull.off",
                        "ChineseDragon-10kv.off", "camel.off", "mushroom.off", "cow.off", "bunny00.off"}) {
    auto bodies = read_bodies({std::string(CUTCELL_CGAL_DATA) + "/" + f}, silent());
    Body& b = bodies.front();
    try {
      geometry::check_topology(b, {});
    } catch (const Error&) {
      continue;  // open or non-manifold: CGAL's self_intersections needs a triangle mesh
    }
    const auto theirs = cgal_pairs(b.mesh);
    if (!theirs) continue;
    const auto ours = geometry::self_intersections(b.mesh, nullptr, std::size_t(-1));
    EXPECT_EQ(ours, *theirs) << f;
    for (int threads : {2, 3}) EXPECT_EQ(geometry::self_intersections(b.mesh, nullptr, std::size_t(-1), threads), ours) << f << ", " << threads << " threads";
    ++compared;
    with_pairs += !ours.empty();
  }
  EXPECT_GE(compared, 8);
  EXPECT_GE(with_pairs, 2);
}

// `changed` limits the pairs to those with a changed triangle; max_pairs keeps the smallest, for
// any thread count.
TEST(SelfIntersections, ChangedTrianglesAndMaxPairs) {
  auto bodies = read_bodies({std::string(CUTCELL_CGAL_DATA) + "/bull.off"}, silent());
  Body& b = bodies.front();
  geometry::check_topology(b, {});
  const auto all = geometry::self_intersections(b.mesh, nullptr, std::size_t(-1));
  ASSERT_GE(all.size(), 2u);
  std::vector<std::uint8_t> changed(b.mesh.triangles.size());
  changed[all.front().second] = 1;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> want;
  for (const auto& p : all)
    if (changed[p.first] || changed[p.second]) want.push_back(p);
  for (int threads : {1, 2, 3}) {
    EXPECT_EQ(geometry::self_intersections(b.mesh, &changed, std::size_t(-1), threads), want) << threads << " threads";
    const decltype(all) smallest(all.begin(), all.begin() + 2);
    EXPECT_EQ(geometry::self_intersections(b.mesh, nullptr, 2, threads), smallest) << threads << " threads";
  }
}

}  // namespace
}  // namespace cutcell::test
