// Our self-intersection test against CGAL's PMP::self_intersections, whose rules it follows: on
// random pairs of triangles with lattice corners (coplanar, collinear and touching cases are
// common there) and on every pair of real meshes, self-intersecting ones included.
#include "checks.hpp"
#include "geometry/box_grid.hpp"
#include "shapes.hpp"

#include <cutcell/error.hpp>
#include <cutcell/geometry.hpp>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <cmath>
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

// A cone whose flat base is a fan round its centre going round `laps` times (the rim's corners at
// two radii, so that no two coincide), in the plane z = 0.25 (a flat fan's pairs that share only
// the centre are settled without a test when the fan goes round once, or when an open chain of
// them turns less than a full circle).
TriangleMesh fan_cone(int per_lap, int laps) {
  TriangleMesh m;
  const int n = per_lap * laps;
  m.vertices.push_back({0, 0, 0.25});  // centre
  m.vertices.push_back({0, 0, 1.5});   // apex
  for (int i = 0; i < n; ++i) {
    const double angle = 2 * M_PI * i / per_lap, radius = i / per_lap % 2 ? 0.75 : 1.0;
    m.vertices.push_back({radius * std::cos(angle), radius * std::sin(angle), 0.25});
  }
  for (std::uint32_t i = 0; i < std::uint32_t(n); ++i) {
    const std::uint32_t a = 2 + i, b = 2 + (i + 1) % n;
    m.triangles.push_back({0, b, a});
    m.triangles.push_back({1, a, b});
  }
  for (std::size_t t = 0; t < m.triangles.size(); ++t) m.facet.push_back(std::uint32_t(t + 1));
  return m;
}

TEST(SelfIntersections, FlatFansAsCgal) {
  const auto once = fan_cone(40, 1);
  EXPECT_EQ(cgal_pairs(once), std::make_optional(decltype(geometry::self_intersections(once, nullptr, 1)){}));
  EXPECT_TRUE(geometry::self_intersections(once, nullptr, std::size_t(-1)).empty());
  const auto twice = fan_cone(40, 2);
  const auto theirs = cgal_pairs(twice);
  ASSERT_TRUE(theirs);
  const auto ours = geometry::self_intersections(twice, nullptr, std::size_t(-1));
  EXPECT_EQ(ours, *theirs);
  // among them pairs of the base that share only the centre (even triangles are the base's)
  const auto base_pair = [&](const auto& p) {
    const Tri &a = twice.triangles[p.first], &b = twice.triangles[p.second];
    return p.first % 2 == 0 && p.second % 2 == 0 && a[1] != b[2] && a[2] != b[1];
  };
  EXPECT_GT(std::count_if(ours.begin(), ours.end(), base_pair), 40);
  // An open fan of three that overlaps itself though its turns pass the first corner's direction
  // once (from 200 to 370 degrees): not a closed cycle round the centre.
  TriangleMesh open;
  open.vertices.push_back({0, 0, 0.25});
  for (const auto& [degrees, radius] : {std::pair{0.0, 1.0}, {120.0, 1.0}, {240.0, 1.0}, {200.0, 0.8}, {10.0, 0.9}})
    open.vertices.push_back({radius * std::cos(degrees * M_PI / 180), radius * std::sin(degrees * M_PI / 180), 0.25});
  open.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 4, 5}};
  open.facet = {1, 2, 3};
  const auto open_theirs = cgal_pairs(open);
  ASSERT_TRUE(open_theirs);
  EXPECT_FALSE(open_theirs->empty());
  EXPECT_EQ(geometry::self_intersections(open, nullptr, std::size_t(-1)), *open_theirs);
  // Open chains of triangles round a centre, corner to corner, 15 degrees each: 300 degrees in
  // all (no pair) and 540 (the second half lies on the first).
  for (const int steps : {20, 36}) {
    TriangleMesh chain;
    chain.vertices.push_back({0, 0, -2.0});
    for (int i = 0; i <= steps; ++i)
      chain.vertices.push_back({(1.0 - 0.01 * i) * std::cos(i * M_PI / 12), (1.0 - 0.01 * i) * std::sin(i * M_PI / 12), -2.0});
    for (std::uint32_t i = 0; i < std::uint32_t(steps); ++i) chain.triangles.push_back({0, i + 1, i + 2}), chain.facet.push_back(i + 1);
    const auto chain_theirs = cgal_pairs(chain);
    ASSERT_TRUE(chain_theirs);
    EXPECT_EQ(chain_theirs->empty(), steps == 20);
    EXPECT_EQ(geometry::self_intersections(chain, nullptr, std::size_t(-1)), *chain_theirs) << steps << " steps";
  }
}

// Curved stars (a bumpy cone closed by an apex, tilted at random) round once or twice, some with a
// corner pushed back past its neighbour's (a fold) or a facet turned over: the pairs that share
// the centre or the apex are where a shortcut at a shared corner would go wrong (one that took a
// star seen along one axis as settled was tried: a wrong count of its turns failed this test).
// Our pairs must be CGAL's in every case.
TEST(SelfIntersections, CurvedStarsAsCgal) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0, 1);
  int with_pairs = 0, without = 0;
  for (int round = 0; round < 300; ++round) {
    const int per_lap = 3 + int(unit(rng) * 28), laps = unit(rng) < 0.3 ? 2 : 1, n = per_lap * laps;
    TriangleMesh m;
    m.vertices.push_back({0, 0, 0});     // centre
    m.vertices.push_back({0, 0, -1.5});  // apex
    const int fold = unit(rng) < 0.3 ? int(unit(rng) * n) : -1;
    for (int i = 0; i < n; ++i) {
      double angle = 2 * M_PI * i / per_lap;
      if (i == fold) angle -= 2.5 * M_PI / per_lap;
      const double radius = i / per_lap % 2 ? 0.75 : 1.0;
      m.vertices.push_back({radius * std::cos(angle), radius * std::sin(angle), 0.2 * std::sin(3 * angle) + 0.3 * radius});
    }
    for (std::uint32_t i = 0; i < std::uint32_t(n); ++i) {
      const std::uint32_t a = 2 + i, b = 2 + (i + 1) % std::uint32_t(n);
      m.triangles.push_back({0, a, b});
      m.triangles.push_back({1, b, a});
    }
    if (unit(rng) < 0.2) std::swap(m.triangles[0][1], m.triangles[0][2]);  // a facet turned over
    for (std::size_t t = 0; t < m.triangles.size(); ++t) m.facet.push_back(std::uint32_t(t + 1));
    m = transformed(m, rotation({unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5}, 3 * unit(rng)), {0.1, 0.2, 0.3});
    const auto theirs = cgal_pairs(m);
    if (!theirs) continue;  // the turned facet: not a mesh CGAL's Surface_mesh holds
    EXPECT_EQ(geometry::self_intersections(m, nullptr, std::size_t(-1)), *theirs) << "round " << round;
    (theirs->empty() ? without : with_pairs) += 1;
  }
  EXPECT_GT(with_pairs, 50);
  EXPECT_GT(without, 50);
}

// Random flat fans of 16-40 triangles round a centre (the size at which the fan rule applies):
// open chains and closed cycles, turning up to one and a half times round, sometimes with a facet
// turned over, a corner lifted out of the plane or a gap that makes two chains; our pairs must be
// CGAL's in every case.
TEST(SelfIntersections, RandomFlatFansMatchCgal) {
  std::mt19937_64 rng(20261217);
  std::uniform_real_distribution<double> step(0.05, 1.1), radius(0.5, 1.5), unit(0, 1);
  int compared = 0, with_pairs = 0, without = 0;
  for (int n = 0; n < 400; ++n) {
    const int triangles = 16 + int(rng() % 25);
    const bool cycle = n % 2;
    TriangleMesh m;
    m.vertices.push_back({0.25, -0.5, 3.0});  // centre
    double angle = unit(rng);
    const int corners = cycle ? triangles : triangles + 1;
    // a cycle's steps add up to about one turn (or more, for some) so that its last triangle closes
    // it; a chain's to 0.4-1.6 turns
    const double turns = cycle ? (n % 8 == 1 ? 1.3 : 1.0) : 0.4 + 1.2 * unit(rng);
    const double scale = turns * 2 * M_PI / (0.575 * triangles);
    for (int i = 0; i < corners; ++i) {
      const double r = radius(rng);
      m.vertices.push_back({0.25 + r * std::cos(angle), -0.5 + r * std::sin(angle), n % 5 == 0 && i == 3 ? 3.1 : 3.0});
      angle += std::min(3.0, step(rng) * scale);
    }
    for (std::uint32_t i = 0; i < std::uint32_t(triangles); ++i) {
      const std::uint32_t a = 1 + i, b = 1 + (i + 1) % std::uint32_t(corners);
      m.triangles.push_back(n % 7 == 0 && i == 5 ? Tri{0, b, a} : Tri{0, a, b});
      m.facet.push_back(i + 1);
    }
    if (n % 6 == 3) m.triangles.erase(m.triangles.begin() + 8), m.facet.pop_back();  // two chains
    const auto theirs = cgal_pairs(m);
    if (!theirs) continue;
    EXPECT_EQ(geometry::self_intersections(m, nullptr, std::size_t(-1)), *theirs) << "case " << n;
    ++compared;
    (theirs->empty() ? without : with_pairs)++;
  }
  EXPECT_GT(compared, 300);
  EXPECT_GT(with_pairs, 50);
  EXPECT_GT(without, 50);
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
  changed[all.back().first] = changed[all.back().second] = 1;  // a pair of two changed triangles
  std::vector<std::pair<std::uint32_t, std::uint32_t>> want;
  for (const auto& p : all)
    if (changed[p.first] || changed[p.second]) want.push_back(p);
  for (int threads : {1, 2, 3}) {
    EXPECT_EQ(geometry::self_intersections(b.mesh, &changed, std::size_t(-1), threads), want) << threads << " threads";
    const decltype(all) smallest(all.begin(), all.begin() + 2);
    EXPECT_EQ(geometry::self_intersections(b.mesh, nullptr, 2, threads), smallest) << threads << " threads";
  }
}

// With `changed`, the test is set up on the triangles near the changed ones only (their boxes
// meet a changed one's): the pairs must still be every intersecting pair with a changed triangle,
// whatever the changed ones are: scattered (bull), a flat fan going round twice (all in one plane),
// or a small region pierced by long triangles reaching far beyond it.
TEST(SelfIntersections, ChangedTrianglesFindTheirPartnersAnywhere) {
  const auto expect_filtered = [](const TriangleMesh& m, const std::vector<std::uint8_t>& changed, const std::string& what) {
    const auto all = geometry::self_intersections(m, nullptr, std::size_t(-1));
    std::vector<std::pair<std::uint32_t, std::uint32_t>> want;
    for (const auto& p : all)
      if (changed[p.first] || changed[p.second]) want.push_back(p);
    EXPECT_FALSE(want.empty()) << what << ": a case with no pair tests nothing";
    for (int threads : {1, 2}) EXPECT_EQ(geometry::self_intersections(m, &changed, std::size_t(-1), threads), want) << what << ", " << threads << " threads";
  };
  auto bodies = read_bodies({std::string(CUTCELL_CGAL_DATA) + "/bull.off"}, silent());
  Body& bull = bodies.front();
  geometry::check_topology(bull, {});
  const auto bulls = geometry::self_intersections(bull.mesh, nullptr, std::size_t(-1));
  std::mt19937_64 rng(7);
  for (int percent : {0, 5, 20}) {
    std::vector<std::uint8_t> changed(bull.mesh.triangles.size());
    for (auto& c : changed) c = std::uniform_int_distribution<int>(0, 99)(rng) < percent;
    for (std::size_t i = 0; i < bulls.size(); i += 3) changed[i % 2 ? bulls[i].first : bulls[i].second] = 1;  // its partner unchanged, likely
    expect_filtered(bull.mesh, changed, "bull, " + std::to_string(percent) + "% changed");
  }
  const TriangleMesh twice = fan_cone(40, 2);
  std::vector<std::uint8_t> base(twice.triangles.size());
  for (std::size_t t = 0; t < base.size(); t += 2) base[t] = 1;  // the base's triangles, in z = 0.25
  expect_filtered(twice, base, "a flat fan round twice");
  TriangleMesh pierced = uv_sphere({0, 0, 0}, 1, 24, 32);
  const std::size_t sphere = pierced.triangles.size();
  pierced = merged(pierced, tetrahedron({-500, 0.1, 0.05}, {500, 0.2, 0}, {0, 0.3, 400}, {0.1, -300, 0.2}));
  std::vector<std::uint8_t> cap(pierced.triangles.size());
  for (std::size_t t = 0; t < sphere; ++t) cap[t] = pierced.vertices[pierced.triangles[t][0]][2] > 0.5;
  expect_filtered(pierced, cap, "a sphere's cap pierced by a large tetrahedron");
}

// A fine detail crowded into a few cubes of the grid (two dense spheres through each other inside a
// tetrahedron 1,000 times their size): the grid is not worth it there, and CGAL's box intersection
// finds the pairs; they are CGAL's own, with and without `changed`, on 1 and 2 threads.
TEST(SelfIntersections, ACrowdedDetailInALargeModelMatchesCgal) {
  TriangleMesh m = merged(uv_sphere({300, 300, 300}, 0.5, 120, 160), uv_sphere({300.3, 300.1, 300.05}, 0.5, 120, 160));
  m = merged(m, tetrahedron({0, 0, 0}, {1000, 0, 0}, {0, 1000, 0}, {0, 0, 1000}));
  std::vector<geometry::detail::FloatBox> boxes;
  for (const Tri& t : m.triangles) {
    geometry::detail::FloatBox b;
    for (int a = 0; a < 3; ++a) {
      const double x = m.vertices[t[0]][a], y = m.vertices[t[1]][a], z = m.vertices[t[2]][a];
      b.lo[a] = float(std::min({x, y, z})), b.hi[a] = float(std::max({x, y, z}));
    }
    boxes.push_back(b);
  }
  ASSERT_FALSE(geometry::detail::BoxGrid(boxes).worth_it()) << "the test must take CGAL's way";
  const auto theirs = cgal_pairs(m);
  ASSERT_TRUE(theirs);
  ASSERT_GT(theirs->size(), 100u);
  std::vector<std::uint8_t> changed(m.triangles.size(), 0);
  for (std::size_t t = 0; t < changed.size(); t += 3) changed[t] = 1;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> want;
  for (const auto& p : *theirs)
    if (changed[p.first] || changed[p.second]) want.push_back(p);
  for (int threads : {1, 2}) {
    EXPECT_EQ(geometry::self_intersections(m, nullptr, std::size_t(-1), threads), *theirs) << threads << " threads";
    EXPECT_EQ(geometry::self_intersections(m, &changed, std::size_t(-1), threads), want) << threads << " threads, changed";
  }
}

}  // namespace
}  // namespace cutcell::test
