#include "checks.hpp"
#include "shapes.hpp"

#include <cutcell/error.hpp>
#include <cutcell/geometry.hpp>
#include <cutcell/parallel.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <set>
#include <map>
#include <memory>
#include <cstring>
#include <numeric>
#include <optional>
#include <random>
#include <stdexcept>
#include <thread>
#include <tuple>

namespace cutcell::test {
namespace {

double overlap(double a0, double a1, double b0, double b1) { return std::max(0.0, std::min(a1, b1) - std::max(a0, b0)); }

// A box: every volume fraction is the product of three 1D overlaps, every face fraction of two.
void expect_box_fractions(const MeshResult& r, const Vec3& lo, const Vec3& hi) {
  std::map<CellId, io::CellFractions> rec;
  for (const auto& f : io::merged_fractions(r)) rec[f.cell] = f;
  const auto& g = r.grid;
  int failures = 0;
  for (CellId c = 0; c < g.cell_count() && failures < 10; ++c) {
    const auto idx = g.cell_index(c);
    std::array<double, 3> ov{};
    for (int a = 0; a < 3; ++a)
      ov[a] = overlap(g.plane[a][idx[a]], g.plane[a][idx[a] + 1], lo[a], hi[a]) / g.spacing[a];
    const double vf = ov[0] * ov[1] * ov[2];
    auto it = rec.find(c);
    const double got_vf = it != rec.end() ? it->second.vf : (r.state.type(std::size_t(c)) == CellType::Inner ? 1.0 : 0.0);
    if (std::abs(got_vf - vf) > 1e-12) {
      ++failures;
      ADD_FAILURE() << "cell " << idx[0] << "," << idx[1] << "," << idx[2] << " vf " << got_vf << " expected " << vf;
    }
    const auto af = face_fractions(r, rec, c);
    for (int d = 0; d < 6; ++d) {
      const int a = d / 2, u = next_axis(a), v = next_axis(u);
      const double x = g.plane[a][idx[a] + (d % 2)];
      // A face in the box's plane is a wall: only what is strictly inside counts.
      const bool inside_plane = lo[a] < x && x < hi[a];
      const double want = inside_plane ? ov[u] * ov[v] : 0.0;
      if (std::abs(af[d] - want) > 1e-12) {
        ++failures;
        ADD_FAILURE() << "cell " << idx[0] << "," << idx[1] << "," << idx[2] << " face " << d << " af " << af[d] << " expected " << want;
      }
    }
  }
}

TEST(Box, FractionsAreProductsOfOverlapsAtArbitraryOffsets) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec3 lo{u(rng), u(rng), u(rng)};
    const Vec3 hi = lo + Vec3{0.3 + 2 * u(rng), 0.3 + 2 * u(rng), 0.3 + 2 * u(rng)};
    const double h = 0.17 + 0.2 * u(rng);
    const Vec3 origin{lo[0] - h * (1 + u(rng)), lo[1] - h * (1 + u(rng)), lo[2] - h * (1 + u(rng))};
    const auto r = mesh_one(make_body(box(lo, hi)), dx_grid(h, origin, {std::int64_t(std::ceil((hi[0] - origin[0]) / h)) + 1,
                                                                        std::int64_t(std::ceil((hi[1] - origin[1]) / h)) + 1,
                                                                        std::int64_t(std::ceil((hi[2] - origin[2]) / h)) + 1}));
    expect_box_fractions(r, lo, hi);
    expect_consistent(r);
  }
}

TEST(Box, OnGridPlanesGivesThePlainVoxelMesh) {
  const Vec3 lo{1, 2, 3}, hi{2.5, 3, 4.25};
  const auto r = mesh_one(make_body(box(lo, hi)), dx_grid(0.25, {0, 1, 2}, {14, 12, 12}));
  EXPECT_EQ(r.cut, 0);
  EXPECT_EQ(r.inner, 6 * 4 * 5);
  expect_box_fractions(r, lo, hi);
  expect_consistent(r);
}

TEST(Box, FaceOnOnePlaneOnly) {
  // x faces on planes, y and z faces off them.
  const Vec3 lo{1, 2.1, 3.05}, hi{2, 2.9, 3.6};
  const auto r = mesh_one(make_body(box(lo, hi)), dx_grid(0.25, {0, 1, 2}, {14, 12, 12}));
  expect_box_fractions(r, lo, hi);
  expect_consistent(r);
}

struct ShapeCase {
  std::string name;
  TriangleMesh mesh;
  std::int64_t cells;
};

class Shapes : public ::testing::TestWithParam<int> {};

std::vector<ShapeCase> shape_cases() {
  std::vector<ShapeCase> s;
  s.push_back({"rotated_cube", transformed(box({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}), rotation({1, 2, 3}, 0.7), {0.1, 0.2, 0.3}), 4000});
  s.push_back({"rotated_cube_fine", transformed(box({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}), rotation({-1, 0.3, 2}, 1.3), {5, 6, 7}), 30000});
  s.push_back({"tetrahedron", tetrahedron({0, 0, 0}, {1.1, 0.1, 0}, {0.2, 0.9, 0.1}, {0.3, 0.2, 1.2}), 3000});
  s.push_back({"octahedron", octahedron({0.013, -0.021, 0.007}, 1.0), 5000});
  s.push_back({"uv_sphere", uv_sphere({0.01, 0.02, 0.03}, 1.0, 16, 32), 20000});
  s.push_back({"torus", torus({0.0, 0.0, 0.0}, 1.0, 0.35, 16, 32), 20000});
  s.push_back({"hollow_box", merged(box({0, 0, 0}, {1, 1, 1}), box({0.3, 0.25, 0.35}, {0.7, 0.8, 0.6}), true), 8000});
  s.push_back({"two_disjoint_cubes", merged(box({0, 0, 0}, {1, 1, 1}), box({1.5, 0.2, 0.1}, {2.2, 0.9, 0.8})), 8000});
  s.push_back({"thin_plate", transformed(box({-1, -1, -0.01}, {1, 1, 0.01}), rotation({0.2, 0.1, 1}, 0.3), {0, 0, 0}), 6000});
  s.push_back({"cone", cone({0.03, 0.02, 0.01}, 1, 1.5, 24), 12000});
  return s;
}

TEST_P(Shapes, ConservesVolumeClosesCellsAndSharesFaces) {
  const auto c = shape_cases()[GetParam()];
  SCOPED_TRACE(c.name);
  const auto r = mesh_one(make_body(c.mesh), cells_grid(c.cells));
  EXPECT_GT(r.cut, 0);
  EXPECT_GT(r.inner + r.cut, 0);
  expect_consistent(r);
}

INSTANTIATE_TEST_SUITE_P(All, Shapes, ::testing::Range(0, int(shape_cases().size())),
                         [](const auto& info) { return shape_cases()[info.param].name; });

TEST(Cone, TipInsideACellWithoutTouchingItsFaces) {
  // The tip of this cone sits strictly inside cell (2,2,3) of a grid of h = 1, touching none of
  // its faces (the paper's sharp-vertex cell).
  const auto m = cone({2.5, 2.5, 0.5}, 1.6, 3.0, 12);  // tip at z = 3.5
  const auto r = mesh_one(make_body(m), dx_grid(1.0, {0, 0, -0.0}, {6, 6, 6}));
  const CellId tip = r.grid.cell_id(2, 2, 3);
  EXPECT_EQ(r.state.type(std::size_t(tip)), CellType::Cut);
  expect_consistent(r);
}

TEST(Bodies, TwoDisjointBodiesKeepTheirIds) {
  std::vector<Body> bodies{make_body(box({0, 0, 0}, {1, 1, 1}), 1, "a"), make_body(box({1.3, 0, 0}, {2.1, 1, 1}), 2, "b")};
  const auto r = mesh_bodies(bodies, cells_grid(5000), silent());
  ASSERT_EQ(r.cells.size(), 2u);
  EXPECT_EQ(r.cells[0].body, 1);
  EXPECT_EQ(r.cells[1].body, 2);
  expect_consistent(r);
}

TEST(Union, OverlappingBoxesAreMeshedAsTheirUnion) {
  std::vector<Body> bodies{make_body(box({0, 0, 0}, {1, 1, 1}), 1, "a"), make_body(box({0.5, 0.25, 0.125}, {2.1, 1.5, 0.75}), 2, "b")};
  const auto r = mesh_bodies(bodies, cells_grid(20000), silent());
  ASSERT_EQ(r.bodies.size(), 1u);
  ASSERT_EQ(r.unions.groups.size(), 1u);
  EXPECT_EQ(r.unions.groups[0].method, "corefinement");
  const double exact = 1.0 + 1.6 * 1.25 * 0.625 - 0.5 * 0.75 * 0.625;
  EXPECT_NEAR(r.mesh_volume, exact, 1e-12 * exact);
  expect_consistent(r);
}

TEST(Union, TwoOverlappingSpheresConserveTheUnionVolume) {
  std::vector<Body> bodies{make_body(uv_sphere({0, 0, 0}, 1.0, 16, 32), 1, "a"), make_body(uv_sphere({0.9, 0.3, 0.2}, 0.8, 16, 32), 2, "b"),
                           make_body(box({3, 3, 3}, {3.5, 3.5, 3.5}), 3, "far")};
  const auto r = mesh_bodies(bodies, cells_grid(30000), silent());
  ASSERT_EQ(r.bodies.size(), 2u) << "the far box stays a body of its own";
  EXPECT_EQ(r.bodies[0].id, 1);
  EXPECT_EQ(r.bodies[1].id, 3);
  EXPECT_LT(r.mesh_volume, 4.0 / 3 * 3.1416 * (1 + 0.512));
  expect_consistent(r);
}

// Bodies a and b meshed as one body of the given volume.
void expect_joined(const TriangleMesh& a, const TriangleMesh& b, double volume) {
  const auto r = mesh_bodies({make_body(a, 1, "a"), make_body(b, 2, "b")}, cells_grid(8000), silent());
  ASSERT_EQ(r.bodies.size(), 1u);
  EXPECT_NEAR(r.mesh_volume, volume, 1e-12);
  expect_consistent(r);
}

TEST(Union, TouchingCubesAreJoined) { expect_joined(box({0, 0, 0}, {1, 1, 1}), box({1, 0, 0}, {2, 1, 1}), 2.0); }

// No surfaces meet: CGAL's test of the bounded sides finds the inner body (see surface_contacts).
TEST(Union, ABodyInsideAnotherIsTheirUnion) { expect_joined(box({0, 0, 0}, {1, 1, 1}), box({0.25, 0.25, 0.25}, {0.75, 0.75, 0.75}), 1.0); }

// Their union would be non-manifold along the shared edge and adds no volume: meshed side by side.
TEST(Union, BodiesTouchingAlongAnEdgeStaySeparate) {
  std::vector<Body> bodies{make_body(box({0, 0, 0}, {1, 1, 1}), 1, "a"), make_body(box({1, 1, 0}, {2, 2, 1}), 2, "b")};
  const auto r = mesh_bodies(bodies, cells_grid(8000), silent());
  ASSERT_EQ(r.bodies.size(), 2u);
  EXPECT_TRUE(r.unions.groups.empty());
  EXPECT_NEAR(r.mesh_volume, 2.0, 1e-12);
  EXPECT_NEAR(r.fraction_volume, 2.0, 1e-12);
  expect_consistent(r);
}

// A chain A-B-C with D inside C: A and C do not meet, nor do B and D, so each pair shares one mesh
// in the corefinement (bodies that meet must not). Wrongly joined bodies would count the overlaps
// twice (volume 4.625) or leave a nested shell.
TEST(Union, BodiesThatDoNotMeetShareAnOperandOfTheCorefinement) {
  std::vector<Body> bodies{make_body(box({0, 0, 0}, {2, 1, 1}), 1, "a"), make_body(box({1.5, 0.25, 0.25}, {3.5, 0.75, 0.75}), 2, "b"),
                           make_body(box({3, 0, 0}, {5, 1, 1}), 3, "c"), make_body(box({4, 0.2, 0.2}, {4.5, 0.4, 0.4}), 4, "d")};
  const auto r = mesh_bodies(bodies, cells_grid(20000), silent());
  ASSERT_EQ(r.bodies.size(), 1u);
  ASSERT_EQ(r.unions.groups.size(), 1u);
  EXPECT_EQ(r.unions.groups[0].method, "corefinement");
  EXPECT_EQ(r.checks[0].shells, 1u);
  EXPECT_NEAR(r.mesh_volume, 4.25, 1e-12);
  EXPECT_NEAR(r.unions.groups[0].exact_volume, 4.25, 1e-12);
  expect_consistent(r);
}

// The corefinement leaves its vertices and faces in an order that follows the heap's history;
// the union is put in a canonical order (vertices sorted, each triangle from its smallest vertex,
// triangles sorted), so the same bodies give the same mesh whatever was allocated before.
TEST(Union, TheUnionDoesNotDependOnTheHeapsHistory) {
  const auto bodies = [] {
    return std::vector<Body>{make_body(uv_sphere({0, 0, 0}, 1.0, 12, 24), 1, "a"), make_body(box({0.2, -0.3, -0.4}, {1.6, 0.5, 0.3}), 2, "b"),
                             make_body(box({-1.2, -0.1, -0.2}, {0.1, 0.25, 0.9}), 3, "c")};
  };
  std::vector<TriangleMesh> unions;
  for (int history = 0; history < 4; ++history) {
    std::vector<std::unique_ptr<char[]>> junk;
    for (int i = 0; i < 300 * history; ++i) junk.emplace_back(new char[std::size_t(i * 7919 % 200000 + 16)]);
    for (std::size_t i = 0; i < junk.size(); i += 2) junk[i].reset();
    auto b = bodies();
    for (auto& body : b) geometry::check_topology(body, silent().warning);
    geometry::union_intersecting_bodies(b, silent().warning);
    ASSERT_EQ(b.size(), 1u);
    unions.push_back(b.front().mesh);
  }
  const auto& m = unions.front();
  EXPECT_TRUE(std::is_sorted(m.vertices.begin(), m.vertices.end()));
  EXPECT_TRUE(std::is_sorted(m.triangles.begin(), m.triangles.end()));
  for (const auto& t : m.triangles) EXPECT_TRUE(t[0] < t[1] && t[0] < t[2]);
  for (std::size_t k = 1; k < unions.size(); ++k) {
    EXPECT_EQ(unions[k].vertices, m.vertices) << k;
    EXPECT_EQ(unions[k].triangles, m.triangles) << k;
    EXPECT_EQ(unions[k].facet, m.facet) << k;
  }
}

// Rounding moves points by half an ulp; a torus whose equator lies in a cube's face, or a sphere
// whose pole is on a cube's edge, gives the exact union intersection points one ulp apart, and the
// rounded triangles between them fold over (these failed as "the surface intersects itself").
TEST(Union, RoundingSliversOfNearDegenerateContactsAreMended) {
  for (const auto* second : {"torus_24.stl", "sphere_32.stl"}) {
    const std::string dir = std::string(CUTCELL_SOURCE_DIR) + "/reference_models/";
    const auto r = mesh_bodies(read_bodies({dir + "cube.stl", dir + second}, silent()), cells_grid(20000), silent());
    ASSERT_EQ(r.unions.groups.size(), 1u) << second;
    const auto& g = r.unions.groups[0];
    EXPECT_GT(g.mended.merged, 0u) << second;
    EXPECT_NEAR(r.mesh_volume, g.exact_volume, 1e-12 * g.exact_volume) << second;
    expect_consistent(r);
  }
}

// The octahedron overlaps the stack's lower cube and touches the middle one at a corner only; the
// union of those two, the smallest pair, is pinched at that corner and was a broken operand for
// the next corefinement (a union with holes). That pair waits until the pinch is inside the rest.
TEST(Union, APinchedPartialUnionWaits) {
  const std::string dir = std::string(CUTCELL_SOURCE_DIR) + "/reference_models/";
  const auto r = mesh_bodies(read_bodies({dir + "cube_stack.stl", dir + "octahedron.stl"}, silent()), cells_grid(20000), silent());
  ASSERT_EQ(r.unions.groups.size(), 1u);
  EXPECT_EQ(r.unions.groups[0].method, "corefinement");
  const double exact = 17.0 / 8 + 4.0 / 3 - 1.0 / 6;  // the stack, the octahedron, their overlap
  EXPECT_NEAR(r.mesh_volume, exact, 1e-12 * exact);
  expect_consistent(r);
}

// A and B touch along an edge, C overlaps A only: the union of all three is not a manifold at
// the edge, but that of A and C is, and B is meshed beside it.
TEST(Union, ABodyThatOnlyTouchesTheUnionIsMeshedBesideIt) {
  std::vector<Body> bodies{make_body(box({0, 0, 0}, {1, 1, 1}), 1, "a"), make_body(box({1, 1, 0}, {2, 2, 1}), 2, "b"),
                           make_body(box({0.2, 0.2, 0.5}, {0.6, 0.6, 1.5}), 3, "c")};
  std::vector<std::string> warnings;
  Reporter r{[&](const std::string& w) { warnings.push_back(w); }, nullptr};
  const auto m = mesh_bodies(bodies, cells_grid(20000), r);
  ASSERT_EQ(m.bodies.size(), 2u);
  EXPECT_EQ(m.bodies[0].id, 1);
  EXPECT_EQ(m.bodies[1].id, 2);
  EXPECT_TRUE(m.bodies[0].is_union);  // its check's errors give no advice to repair a model
  EXPECT_FALSE(m.bodies[1].is_union);
  ASSERT_EQ(m.unions.groups.size(), 1u);
  EXPECT_EQ(m.unions.groups[0].bodies, "1+3");
  EXPECT_NEAR(m.mesh_volume, 2.08, 1e-12);
  EXPECT_TRUE(std::any_of(warnings.begin(), warnings.end(), [](const std::string& w) { return w.find("not a manifold") != std::string::npos; }));
  expect_consistent(m);
}

void expect_geometry_error(const std::vector<Body>& bodies, const std::string& message) {
  try {
    mesh_bodies(bodies, cells_grid(8000), silent());
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Geometry);
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
  }
}

// C overlaps both, covering only part of their contact edge: no grouping makes a manifold.
TEST(Union, AUnionThatIsNotAManifoldIsAnError) {
  std::vector<Body> bodies{make_body(box({0, 0, 0}, {1, 1, 1}), 1, "a"), make_body(box({1, 1, 0}, {2, 2, 1}), 2, "b"),
                           make_body(box({0.5, 0.5, 0.2}, {1.5, 1.5, 0.4}), 3, "c")};
  expect_geometry_error(bodies, "bodies 1+2+3 (a, ...): their union is not a manifold");
}

// Two cubes sharing a corner in one body (meshed on its own) cannot be held by a halfedge mesh, so
// neither corefinement nor Nef polyhedra can union it: a clear error instead of a broken operand
// (it made a union with holes, or asserted in CGAL's Nef).
TEST(Union, APinchedBodyIsAnErrorNamingItsPinch) {
  std::vector<Body> bodies{make_body(welded(merged(box({0, 0, 0}, {1, 1, 1}), box({1, 1, 1}, {2, 2, 2}))), 1, "bowtie"),
                           make_body(box({0.75, 0.75, 0.75}, {1.25, 1.25, 1.25}), 2, "cover")};
  EXPECT_NO_THROW(mesh_one(bodies[0], cells_grid(8000)));
  expect_geometry_error(bodies, "bowtie: pinched at (1 1 1)");
}

// Every triple of a box's corners, in every order, is found exactly when it is one of the box's
// triangles (-0.0 the same as 0.0); a triple with a point that is no corner, or of a second
// body's corners, is not found unless it is that body's triangle.
TEST(Union, InputTrianglesAreFoundByTheirCornersInAnyOrder) {
  const TriangleMesh a = box({0, 0, 0}, {1, 1, 1}), b = box({2, 0, 0}, {3, 1, 1});
  const geometry::InputTriangles inputs({&a, &b});
  std::set<std::array<Vec3, 3>> faces;
  for (const TriangleMesh* m : {&a, &b})
    for (const Tri& t : m->triangles) {
      std::array<Vec3, 3> c{m->vertices[t[0]], m->vertices[t[1]], m->vertices[t[2]]};
      std::sort(c.begin(), c.end());
      faces.insert(c);
    }
  std::vector<Vec3> corners = a.vertices;
  corners.insert(corners.end(), b.vertices.begin(), b.vertices.end());
  std::size_t found = 0;
  for (std::size_t i = 0; i < corners.size(); ++i)
    for (std::size_t j = 0; j < corners.size(); ++j)
      for (std::size_t k = 0; k < corners.size(); ++k) {
        if (i == j || j == k || i == k) continue;
        std::array<Vec3, 3> c{corners[i], corners[j], corners[k]};
        const bool want = faces.count([&] { auto s = c; std::sort(s.begin(), s.end()); return s; }()) > 0;
        EXPECT_EQ(inputs.contains(c[0], c[1], c[2]), want) << i << " " << j << " " << k;
        found += want;
      }
  EXPECT_EQ(found, 6 * faces.size());
  EXPECT_TRUE(inputs.contains({-0.0, 0, 0}, {1, 0, -0.0}, {1, 1, 0}) == (faces.count({Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{1, 1, 0}}) > 0));
  EXPECT_FALSE(inputs.contains({0, 0, 0}, {1, 0, 0}, {0.5, 0.5, 0}));
  EXPECT_FALSE(geometry::InputTriangles().contains({0, 0, 0}, {1, 0, 0}, {1, 1, 0}));
}

// The octahedron's top vertex split in two 1e-10 apart, joined by an edge with a sliver each side.
// The union's triangles that are input triangles, found by brute force, are the unchanged ones.
TEST(Union, ChangedTrianglesAreThoseNotAmongTheInputs) {
  std::vector<Body> bodies{make_body(box({0, 0, 0}, {1, 1, 1}), 1, "a"), make_body(uv_sphere({1, 1, 1}, 0.5, 10, 14), 2, "b")};
  const auto inputs = bodies;
  const auto report = geometry::union_intersecting_bodies(bodies, nullptr);
  ASSERT_EQ(bodies.size(), 1u);
  const TriangleMesh& u = bodies.front().mesh;
  const auto changed = report.groups.at(0).input_triangles.changed(u);
  std::size_t kept = 0;
  for (std::size_t t = 0; t < u.triangles.size(); ++t) {
    std::array<Vec3, 3> c{u.vertices[u.triangles[t][0]], u.vertices[u.triangles[t][1]], u.vertices[u.triangles[t][2]]};
    std::sort(c.begin(), c.end());
    bool input = false;
    for (const Body& b : inputs)
      for (const Tri& s : b.mesh.triangles) {
        std::array<Vec3, 3> d{b.mesh.vertices[s[0]], b.mesh.vertices[s[1]], b.mesh.vertices[s[2]]};
        std::sort(d.begin(), d.end());
        input = input || c == d;
      }
    EXPECT_EQ(changed[t], !input) << t;
    kept += input;
  }
  EXPECT_GT(kept, 0u);
  EXPECT_LT(kept, u.triangles.size());
}

TEST(Slivers, AShortEdgeCollapses) {
  const TriangleMesh o = octahedron({0, 0, 0}, 1);
  TriangleMesh m = o;
  m.vertices.push_back(o.vertices[4] + Vec3{1e-10, 0, 0});
  m.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 6}, {3, 0, 6}, {4, 1, 6}, {0, 4, 6}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  TriangleMesh kept = m;
  EXPECT_EQ(geometry::mend_rounding_slivers(kept, 1e-11).merged, 0u) << "longer than the tolerance";
  EXPECT_EQ(kept.triangles, m.triangles);
  const auto mends = geometry::mend_rounding_slivers(m, 1e-9);
  EXPECT_EQ(mends.merged, 1u);
  EXPECT_EQ(mends.flipped, 0u);
  EXPECT_EQ(m.vertices, o.vertices);
  auto sorted = [](std::vector<Tri> ts) {
    for (auto& t : ts) std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    std::sort(ts.begin(), ts.end());
    return ts;
  };
  EXPECT_EQ(sorted(m.triangles), sorted(o.triangles));
}

// Merging two vertices can leave two triangles on the same corners in opposite turns (a fin of
// no volume): both go. Beside a tetrahedron, a flat one whose corners u and v are 3e-16 apart:
// merging them collapses its faces through uv and folds the other two into a fin.
TEST(Slivers, AFinOfTwoOppositeTrianglesGoes) {
  const TriangleMesh t = tetrahedron({0, 0, 0}, {2, 0, 0}, {1, 2, 0}, {1, 1, 2});
  TriangleMesh m = merged(t, tetrahedron({5, 0, 0}, {6, 0, 0}, {5.5, 1, 0}, {5.5, 1, 3e-16}));
  const auto mends = geometry::mend_rounding_slivers(m, 1e-15);
  EXPECT_EQ(mends.merged, 1u);
  EXPECT_EQ(m.vertices, t.vertices);
  EXPECT_EQ(m.triangles, t.triangles);
}

// A tetrahedron's face abe split at c on edge ab, the T-junction closed by the flat triangle abc
// (what rounding leaves when c was a few ulps from ab): the flat triangle's longest edge ab is
// flipped with the base across it. With c exactly on ab, a few ulps outside or inside.
TEST(Slivers, AFlatTriangleLosesItsLongestEdge) {
  for (const double off : {0.0, -3e-16, 3e-16}) {
    TriangleMesh m;
    m.vertices = {{0, 0, 0}, {2, 0, 0}, {1, 2, 0}, {1, 1, 2}, {1, off, 0}};
    m.triangles = {{0, 2, 1}, {1, 2, 3}, {2, 0, 3}, {0, 4, 3}, {4, 1, 3}, {0, 1, 4}};
    TriangleMesh kept = m;
    EXPECT_EQ(geometry::mend_rounding_slivers(kept, 1e-16).flipped, off == 0 ? 1u : 0u) << off;
    const auto mends = geometry::mend_rounding_slivers(m, 1e-15);
    EXPECT_EQ(mends.flipped, 1u) << off;
    EXPECT_EQ(mends.merged, 0u) << off;
    EXPECT_EQ(m.triangles.size(), 6u);
    Body b = make_body(m);
    geometry::BodyCheck check;
    EXPECT_NO_THROW(check = geometry::check_topology(b, silent().warning)) << off;
    EXPECT_NEAR(check.volume, 4.0 / 3, 1e-14) << off;
    EXPECT_TRUE(geometry::self_intersections(b.mesh, nullptr, 1).empty()) << off;
  }
}

TEST(Union, NoUnionMeshesEachBodyOnItsOwn) {
  std::vector<Body> bodies{make_body(box({0, 0, 0}, {1, 1, 1}), 1, "a"), make_body(box({0.5, 0.25, 0.125}, {2.1, 1.5, 0.75}), 2, "b")};
  MeshSettings s;
  s.grid = cells_grid(20000);
  s.union_bodies = false;
  const auto r = mesh_bodies(bodies, s, silent());
  ASSERT_EQ(r.cells.size(), 2u);
  EXPECT_NEAR(r.mesh_volume, 1.0 + 1.6 * 1.25 * 0.625, 1e-12);
  EXPECT_NEAR(r.fraction_volume, r.mesh_volume, 1e-12 * r.mesh_volume);
}

TEST(Validation, InwardBodyIsFlipped) {
  auto m = box({0, 0, 0}, {1, 1, 1});
  for (auto& t : m.triangles) std::swap(t[1], t[2]);
  std::vector<std::string> warnings;
  Reporter rep{[&](const std::string& w) { warnings.push_back(w); }, nullptr};
  const auto r = mesh_bodies({make_body(m)}, cells_grid(1000), rep);
  EXPECT_TRUE(r.checks[0].flipped);
  EXPECT_EQ(warnings.size(), 1u);
  expect_consistent(r);
}

TEST(Validation, OpenSurfaceIsAnErrorNamingTheFacet) {
  auto m = box({0, 0, 0}, {1, 1, 1});
  m.triangles.pop_back();
  try {
    mesh_one(make_body(m, 1, "open.stl"), cells_grid(1000));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::BadInput);
    EXPECT_NE(std::string(e.what()).find("open.stl"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("not closed"), std::string::npos);
  }
}

TEST(Validation, SingleFlippedFacetIsReoriented) {
  auto m = box({0, 0, 0}, {1, 1, 1});
  std::swap(m.triangles[3][1], m.triangles[3][2]);
  std::vector<std::string> warnings;
  Reporter rep{[&](const std::string& w) { warnings.push_back(w); }, nullptr};
  const auto r = mesh_bodies({make_body(m)}, cells_grid(1000), rep);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("re-oriented 1 facet"), std::string::npos) << warnings[0];
  EXPECT_NEAR(r.mesh_volume, 1.0, 1e-15);
  expect_consistent(r);
}

TEST(Validation, DuplicateFacetsAreNamed) {
  auto m = box({0, 0, 0}, {1, 1, 1});
  m.triangles.push_back(m.triangles[2]);
  const std::string message = error_message([&] { mesh_one(make_body(m), cells_grid(1000)); });
  EXPECT_NE(message.find("duplicate facets 3 and 13"), std::string::npos) << message;
}

// An edge of four facets at the centre of a cone's base (a fan of 48 facets: its edges are sorted
// by stable_sort, a small vertex's by insertion) is named by its first two facets in file order,
// whichever order the file has.
TEST(Validation, ANonManifoldEdgeIsNamedByItsFirstFacets) {
  const auto fin = tetrahedron({0, 0, 0}, {1, 0, 0}, {0.5, 0.2, -1}, {0.5, -0.2, -1});
  for (const bool reversed : {false, true}) {
    auto m = welded(merged(cone({0, 0, 0}, 1, 1, 48), fin));
    if (reversed) std::reverse(m.triangles.begin(), m.triangles.end());
    Body b = make_body(m, 1, "fin.stl");
    const auto at = [&](const Vec3& p) { return std::uint32_t(std::find(m.vertices.begin(), m.vertices.end(), p) - m.vertices.begin()); };
    const std::uint32_t centre = at({0, 0, 0}), rim = at({1, 0, 0});
    std::vector<std::uint32_t> on_edge;
    std::size_t at_centre = 0;
    for (std::size_t t = 0; t < m.triangles.size(); ++t) {
      const auto& tri = m.triangles[t];
      const bool c = std::count(tri.begin(), tri.end(), centre), r = std::count(tri.begin(), tri.end(), rim);
      at_centre += c;
      if (c && r) on_edge.push_back(b.mesh.facet[t]);
    }
    ASSERT_EQ(on_edge.size(), 4u);
    ASSERT_GT(2 * at_centre, 32u) << "the fan's edges take the stable_sort";
    const std::string message = error_message([&] { geometry::check_topology(b, nullptr); });
    const std::string want = "shared by 4 facets (facet " + std::to_string(on_edge[0]) + ", facet " + std::to_string(on_edge[1]) + ", ...)";
    EXPECT_NE(message.find("fin.stl: non-manifold edge"), std::string::npos) << message;
    EXPECT_NE(message.find(want), std::string::npos) << message << " -- want " << want;
  }
}

TEST(Validation, SelfIntersectionIsAnError) {
  // Two interpenetrating cubes merged into one body.
  auto m = merged(box({0, 0, 0}, {1, 1, 1}), box({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5}));
  try {
    mesh_one(make_body(m), cells_grid(1000));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::Geometry);
  }
}

// The test run part by part by threads that join it finds the pairs of the one-call test, for any
// number of parts and threads, with and without `changed` (two spheres through each other, a
// cube through both: dozens of pairs).
TEST(Validation, PartsClaimedByAnyThreadsFindTheSamePairs) {
  const auto m = merged(merged(uv_sphere({0, 0, 0}, 1, 8, 12), uv_sphere({0.7, 0.2, 0.1}, 1, 8, 12)), box({-0.2, -0.3, -1.5}, {0.4, 0.3, 1.5}));
  std::vector<std::uint8_t> changed(m.triangles.size(), 0);
  for (std::size_t t = 0; t < changed.size(); t += 3) changed[t] = 1;
  for (const std::vector<std::uint8_t>* c : std::vector<const std::vector<std::uint8_t>*>{nullptr, &changed}) {
    const auto want = geometry::self_intersections(m, c, 10000, 1);
    ASSERT_GT(want.size(), 20u);
    for (const std::size_t parts : {1u, 2u, 3u, 7u, 16u, 1000u})
      for (const int threads : {1, 2, 3}) {
        geometry::SelfIntersectionTest test(m, c, 10000, parts);
        parallel_for(std::size_t(threads), threads, [&](std::size_t) { test.work(); });
        EXPECT_EQ(test.pairs(), want) << parts << " parts, " << threads << " threads";
      }
    geometry::SelfIntersectionTest first(m, c, 1, 3);
    first.work();
    EXPECT_EQ(first.pairs(), std::vector(want.begin(), want.begin() + 1));
  }
}

// A mesh whose triangles are scattered through the file is tested in spatial order (see
// in_spatial_order), and its pairs come back by the file's numbers: the same pairs as of the mesh in a
// local order, renumbered by the shuffle.
TEST(Validation, AScatteredMeshGivesItsPairsByItsOwnNumbers) {
  const auto local = merged(merged(uv_sphere({0, 0, 0}, 1, 8, 12), uv_sphere({0.7, 0.2, 0.1}, 1, 8, 12)), box({-0.2, -0.3, -1.5}, {0.4, 0.3, 1.5}));
  std::vector<std::uint32_t> position(local.triangles.size());  // of each triangle in the shuffled mesh
  std::iota(position.begin(), position.end(), 0u);
  std::shuffle(position.begin(), position.end(), std::mt19937{7});
  TriangleMesh shuffled = local;
  for (std::size_t t = 0; t < position.size(); ++t) shuffled.triangles[position[t]] = local.triangles[t];
  std::vector<std::uint8_t> changed(local.triangles.size(), 0), shuffled_changed(local.triangles.size(), 0);
  for (std::size_t t = 0; t < changed.size(); t += 3) changed[t] = shuffled_changed[position[t]] = 1;
  for (const bool with_changed : {false, true}) {
    auto want = geometry::self_intersections(local, with_changed ? &changed : nullptr, 10000, 1);
    ASSERT_GT(want.size(), 20u);
    for (auto& [f, g] : want) std::tie(f, g) = std::minmax(position[f], position[g]);
    std::sort(want.begin(), want.end());
    for (const int threads : {1, 2})
      EXPECT_EQ(geometry::self_intersections(shuffled, with_changed ? &shuffled_changed : nullptr, 10000, threads), want) << threads << " threads";
  }
}

// The union's own test of its inputs (see union_group): crossings among the triangles near another
// body are found, crossings elsewhere are not its business (the full tests beside it find them).
TEST(Validation, CrossingsNearOtherBodiesAreFound) {
  const auto far_crossing = merged(box({0, 5, 0}, {1, 6, 1}), box({0.5, 5.5, 0.5}, {1.5, 6.5, 1.5}));
  const auto a = merged(box({0, 0, 0}, {1, 1, 1}), far_crossing);
  const auto near_cube = box({0.5, 0.3, 0.3}, {2, 0.7, 0.7}), near_crossing = box({0.9, 5.4, 0.6}, {2, 5.6, 0.9});
  const auto clean = box({0, 0, 0}, {1, 1, 1});
  const std::vector<const TriangleMesh*> meshes{&a, &near_cube, &near_crossing, &clean};
  const auto contacts = geometry::surface_contacts(meshes, {{0, 1}});
  EXPECT_TRUE(geometry::free_of_crossings_among(a, contacts.near[0]));
  EXPECT_FALSE(geometry::free_of_crossings_among(a, geometry::surface_contacts(meshes, {{0, 2}}).near[0]));
  EXPECT_FALSE(geometry::free_of_crossings_among(a, geometry::surface_contacts(meshes, {{2, 0}}).near[0]));  // either order
  EXPECT_TRUE(geometry::free_of_crossings_among(clean, geometry::surface_contacts(meshes, {{3, 1}}).near[3]));
  EXPECT_TRUE(std::all_of(contacts.near[2].begin(), contacts.near[2].end(), [](auto f) { return f == 0; })) << "not in a pair";
}

// Whether the surfaces of two bodies meet: crossing, touching at a face, an edge or a corner, apart,
// or one inside the other (which surfaces do not tell: the union asks CGAL, see the test below).
TEST(Union, SurfacesThatMeetAreFound) {
  const auto a = box({0, 0, 0}, {1, 1, 1});
  const std::vector<TriangleMesh> others{box({0.5, 0.5, 0.5}, {2, 2, 2}), box({1, 0.2, 0.2}, {2, 0.8, 0.8}), box({1, 1, 0}, {2, 2, 1}),
                                         box({1, 1, 1}, {2, 2, 2}),       box({1.0000001, 0, 0}, {2, 1, 1}), box({0.25, 0.25, 0.25}, {0.75, 0.75, 0.75})};
  const std::vector<int> expected{1, 1, 1, 1, 0, 0};
  for (std::size_t k = 0; k < others.size(); ++k)
    EXPECT_EQ(geometry::surface_contacts({&a, &others[k]}, {{0, 1}}).meet[0], expected[k]) << "body " << k;
  // Triangle 0 of each: CGAL's box intersection drops pairs of equal ids, even from two meshes.
  TriangleMesh s, t;
  s.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  t.vertices = {{0.2, 0.2, -1}, {0.3, 0.2, 1}, {0.2, 0.3, 1}};
  s.triangles = t.triangles = {{0, 1, 2}};
  const auto crossing = geometry::surface_contacts({&s, &t}, {{0, 1}});
  EXPECT_EQ(crossing.meet[0], 1);
  EXPECT_EQ(crossing.near[0][0] + crossing.near[1][0], 2);
}

// The first error's message ("no error" if none) and the warnings of meshing `bodies`.
struct Reported {
  std::string error = "no error";
  std::vector<std::string> warnings;
};
Reported reported(const std::vector<Body>& bodies, int threads, bool union_bodies) {
  Reported r;
  Reporter rep{[&](const std::string& w) { r.warnings.push_back(w); }, nullptr};
  MeshSettings s;
  s.grid = cells_grid(1000);
  s.threads = threads;
  s.union_bodies = union_bodies;
  try {
    mesh_bodies(bodies, s, rep);
  } catch (const Error& e) {
    r.error = e.what();
  }
  return r;
}

// The bodies' topology is checked side by side, but warnings and the error come as if each body
// were checked in turn: the first body's flipped facet is reported, then its self-intersection,
// not the open surface of a later body (found first when the bodies run side by side).
TEST(Validation, BodiesAreReportedInTheirOrder) {
  auto flipped_and_crossing = merged(box({0, 0, 0}, {1, 1, 1}), box({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5}));
  std::swap(flipped_and_crossing.triangles[3][1], flipped_and_crossing.triangles[3][2]);
  auto open = box({3, 0, 0}, {4, 1, 1});
  open.triangles.pop_back();
  for (int threads : {1, 2, 3}) {
    const auto r = reported({make_body(flipped_and_crossing, 1, "first.stl"), make_body(open, 2, "second.stl"), make_body(open, 3, "third.stl")},
                            threads, false);
    EXPECT_NE(r.error.find("first.stl: the surface intersects itself"), std::string::npos) << r.error;
    ASSERT_EQ(r.warnings.size(), 1u) << threads << " threads";
    EXPECT_NE(r.warnings[0].find("first.stl: re-oriented 1 facet"), std::string::npos) << r.warnings[0];
  }
}

// One body's topology check and self-intersection test run side by side on two threads or more
// (the test on a copy, see check_body_beside): what is reported is what one thread reports. The
// check may drop a zero-area facet (here facet 1, on a vertex of its own that goes too), and then
// the numbers of the crossing facets come from the checked mesh; an open surface is reported
// before the crossing.
TEST(Validation, OneBodyIsReportedTheSameOnAnyThreadCount) {
  auto crossing = merged(box({0, 0, 0}, {1, 1, 1}), box({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5}));
  std::swap(crossing.triangles[3][1], crossing.triangles[3][2]);
  auto with_flat_facet = crossing;
  with_flat_facet.vertices.push_back({0.5, 0, 0});  // on the edge from vertex 0 to vertex 1
  with_flat_facet.triangles.insert(with_flat_facet.triangles.begin(), {0, 1, std::uint32_t(with_flat_facet.vertices.size() - 1)});
  auto open = crossing;
  open.triangles.pop_back();
  const std::vector<std::pair<TriangleMesh, std::string>> cases{{crossing, "facets 3 and 17 cross"}, {with_flat_facet, "facets 4 and 18 cross"},
                                                                 {open, "surface is not closed"}, {box({0, 0, 0}, {1, 1, 1}), "no error"}};
  for (const auto& [mesh, error] : cases) {
    const auto one = reported({make_body(mesh, 1, "one.stl")}, 1, true);
    EXPECT_NE(one.error.find(error), std::string::npos) << one.error;
    for (const int threads : {2, 3}) {
      const auto r = reported({make_body(mesh, 1, "one.stl")}, threads, true);
      EXPECT_EQ(r.error, one.error) << threads << " threads";
      EXPECT_EQ(r.warnings, one.warnings) << threads << " threads";
    }
  }
}

// With bodies to unite, the self-intersection tests run beside the union (two threads or more),
// but the inputs' warnings and first error still come before anything of the union's: its
// warning for the pair it did unite, its error for the pinched body it found at once.
TEST(Validation, InputsAreReportedBeforeTheUnion) {
  auto flipped = box({0, 0, 0}, {1, 1, 1});
  std::swap(flipped.triangles[3][1], flipped.triangles[3][2]);
  // Crosses itself (the second box's sides through the first's end at x = 1.5); e.stl's sides cut
  // both there, so CGAL's corefinement finds the crossing too, and the union waits for the tests
  // before it falls back to Nef polyhedra.
  const auto crossing = merged(box({0.5, 0.1, 0.1}, {1.5, 0.9, 0.9}), box({0.8, 0.3, 0.3}, {2, 0.7, 0.7}));
  const auto bowtie = welded(merged(box({5, 0, 0}, {6, 1, 1}), box({6, 1, 1}, {7, 2, 2})));
  const auto far_crossing = merged(box({0, 5, 0}, {1, 6, 1}), box({0.5, 5.5, 0.5}, {1.5, 6.5, 1.5}));
  const std::vector<std::pair<std::vector<Body>, std::string>> cases{
      {{make_body(box({0, 0, 5}, {1, 1, 6}), 1, "a.stl"), make_body(box({0.5, 0.5, 5.5}, {1.5, 1.5, 6.5}), 2, "b.stl"),
        make_body(flipped, 3, "c.stl"), make_body(crossing, 4, "d.stl"), make_body(box({1.3, 0.25, 0.4}, {1.7, 0.35, 1.2}), 5, "e.stl")},
       "d.stl: the surface intersects itself"},
      {{make_body(flipped, 1, "c.stl"), make_body(bowtie, 2, "bowtie.stl"), make_body(box({5.75, 0.75, 0.75}, {6.25, 1.25, 1.25}), 3, "cover.stl"),
        make_body(far_crossing, 4, "e.stl")},
       "e.stl: the surface intersects itself"}};
  for (const auto& [bodies, error] : cases)
    for (int threads : {1, 2, 3}) {
      const auto r = reported(bodies, threads, true);
      EXPECT_NE(r.error.find(error), std::string::npos) << threads << " threads: " << r.error;
      ASSERT_EQ(r.warnings.size(), 1u) << threads << " threads: " << (r.warnings.empty() ? "" : r.warnings.back());
      EXPECT_NE(r.warnings[0].find("c.stl: re-oriented 1 facet"), std::string::npos) << r.warnings[0];
    }
}

// A union's body that fails a check was broken by the union, not drawn so: no advice to repair a
// model (the mesher says what to do about the union instead).
TEST(Validation, AUnionsBodyGetsNoAdviceToRepairAModel) {
  auto open = box({0, 0, 0}, {1, 1, 1});
  open.triangles.pop_back();
  const auto crossing = merged(box({0, 0, 0}, {1, 1, 1}), box({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5}));
  for (const bool is_union : {false, true}) {
    Body a = make_body(open, 1, "a.stl"), b = make_body(crossing, 2, "b.stl");
    a.is_union = b.is_union = is_union;
    const std::string hole = error_message([&] { geometry::check_topology(a, nullptr); });
    const std::string cross = error_message([&] { geometry::check_self_intersections(b); });
    EXPECT_NE(hole.find("a.stl: surface is not closed"), std::string::npos) << hole;
    EXPECT_NE(cross.find("b.stl: the surface intersects itself"), std::string::npos) << cross;
    EXPECT_EQ(hole.find("close it") == std::string::npos, is_union) << hole;
    EXPECT_EQ(cross.find("repair the model") == std::string::npos, is_union) << cross;
  }
}

// Two bytes a cell hold a type and a body id up to kMaxBody; a body id beyond it is refused, not
// folded into the type bits.
TEST(CellStates, KeepTypeAndBodyApartUpToTheLargestBodyId) {
  CellStates s(5);
  for (std::size_t c = 0; c < s.size(); ++c) EXPECT_TRUE(s.type(c) == CellType::Outer && s.body(c) == 0) << c;
  s.set(0, CellType::Cut, CellStates::kMaxBody);
  s.set(1, CellType::Inner, 1);
  s.fill(2, 4, CellType::Inner, CellStates::kMaxBody - 1);
  EXPECT_TRUE(s.type(0) == CellType::Cut && s.body(0) == CellStates::kMaxBody);
  EXPECT_TRUE(s.type(1) == CellType::Inner && s.body(1) == 1);
  for (std::size_t c : {2u, 3u}) EXPECT_TRUE(s.type(c) == CellType::Inner && s.body(c) == CellStates::kMaxBody - 1) << c;
  EXPECT_TRUE(s.type(4) == CellType::Outer && s.body(4) == 0);
  Body far = make_body(box({0, 0, 0}, {1, 1, 1}), CellStates::kMaxBody + 1, "far.stl");
  const std::string message = error_message([&] { mesh_one(far, cells_grid(1000)); });
  EXPECT_NE(message.find("far.stl: body id 16384 outside 1-16383"), std::string::npos) << message;
  far.id = CellStates::kMaxBody;
  const auto r = mesh_one(far, cells_grid(1000));
  EXPECT_GT(r.inner, 0);
  for (std::size_t c = 0; c < r.state.size(); ++c)
    if (r.state.type(c) != CellType::Outer) ASSERT_EQ(r.state.body(c), CellStates::kMaxBody) << c;
}

TEST(Validation, NestedShellsWithSameOrientationAreAnError) {
  auto m = merged(box({0, 0, 0}, {1, 1, 1}), box({0.3, 0.3, 0.3}, {0.6, 0.6, 0.6}));  // cavity not inverted
  EXPECT_THROW(mesh_one(make_body(m), cells_grid(2000)), Error);
}

}  // namespace
}  // namespace cutcell::test

namespace cutcell::test {
namespace {

TEST(Threads, ParallelSortSortsAndKeepsEqualsInTheSameOrderForAnyCount) {
  for (std::size_t n : {0u, 1u, 65536u, 65537u, 300001u}) {
    std::vector<std::pair<int, std::uint32_t>> base(n);
    std::mt19937 random{static_cast<unsigned>(n)};
    for (std::uint32_t k = 0; k < n; ++k) base[k] = {int(random() % 1000), k};  // many equal keys
    std::vector<std::vector<std::pair<int, std::uint32_t>>> runs;
    for (int threads : {1, 2, 5}) {
      auto v = base;
      parallel_sort(v, [](const auto& a, const auto& b) { return a.first < b.first; }, threads);
      ASSERT_TRUE(std::is_sorted(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first < b.first; }));
      runs.push_back(std::move(v));
    }
    EXPECT_EQ(runs[0], runs[1]) << n;
    EXPECT_EQ(runs[0], runs[2]) << n;
    auto want = base;
    std::sort(want.begin(), want.end());
    auto got = runs[0];
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, want) << "a permutation of the input, n = " << n;
  }
}

// The beside task runs whether or not it is given a thread, its error is rethrown, and when both
// fail the main task's error comes first.
TEST(Threads, RunBesideRunsBothAndRethrowsTheirErrors) {
  for (int threads : {1, 2}) {
    bool main_ran = false, beside_ran = false;
    run_beside(threads, [&] { main_ran = true; }, [&] { beside_ran = true; });
    EXPECT_TRUE(main_ran && beside_ran) << threads;
    main_ran = beside_ran = false;
    EXPECT_THROW(run_beside(threads, [&] { main_ran = true; }, [&] { beside_ran = true, throw std::runtime_error("beside"); }),
                 std::runtime_error);
    EXPECT_TRUE(main_ran && beside_ran) << threads;
    try {
      run_beside(threads, [] { throw std::logic_error("main"); }, [] { throw std::runtime_error("beside"); });
      ADD_FAILURE() << "no exception";
    } catch (const std::logic_error&) {
    } catch (...) {
      ADD_FAILURE() << "not the main task's error, " << threads << " thread(s)";
    }
  }
}

// Whether `count` threads are in here at once: each waits for the others (up to 10 s, so that a
// pool that made a task wait behind another fails instead of hanging).
class Meeting {
 public:
  explicit Meeting(int count) : count_(count) {}
  bool attend() {
    ++arrived_;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (arrived_ < count_)
      if (std::chrono::steady_clock::now() > deadline) return false;
    return true;
  }

 private:
  const int count_;
  std::atomic<int> arrived_{0};
};

TEST(Threads, APoolRunsHelpersAtOnceAndKeepsThemForTheNextLoop) {
  ThreadPool pool;
  for (int loop = 0; loop < 5; ++loop) {
    Meeting all(3);
    std::atomic<int> met{0};
    parallel_for(3, Threads(3, pool), [&](std::size_t) { met += all.attend(); });
    EXPECT_EQ(met, 3) << "the three chunks did not run side by side, loop " << loop;
    EXPECT_EQ(pool.size(), 2u) << "helpers started again, loop " << loop;
  }
  std::vector<int> squares(1000);
  parallel_for(squares.size(), Threads(4, pool), [&](std::size_t k) { squares[k] = int(k * k); });
  for (std::size_t k = 0; k < squares.size(); ++k) ASSERT_EQ(squares[k], int(k * k));
  EXPECT_EQ(pool.size(), 3u);
}

// A command's pool starts its helpers before the first stage (ready_helpers: one fewer than the
// threads asked for, no more than the cores can run), and a loop then uses them, starting none.
TEST(Threads, APoolStartedWithHelpersUsesThemAndStartsNoMore) {
  ThreadPool pool(2);
  EXPECT_EQ(pool.size(), 2u);
  Meeting all(3);
  std::atomic<int> met{0};
  parallel_for(3, Threads(3, pool), [&](std::size_t) { met += all.attend(); });
  EXPECT_EQ(met, 3);
  EXPECT_EQ(pool.size(), 2u);
  EXPECT_EQ(ready_helpers(1), 0u);
  EXPECT_EQ(ready_helpers(0), std::size_t(resolve_threads(0) - 1));
  EXPECT_EQ(ready_helpers(1000), std::size_t(resolve_threads(0) - 1));
  EXPECT_EQ(ThreadPool(0).size(), 0u);
}

// A task that runs tasks on its own pool (the union beside the self-intersection tests, with a
// parallel loop inside it) gets new threads when every one is busy, never waits for one.
TEST(Threads, ATaskOfAPoolRunsTasksOnItWithoutWaiting) {
  ThreadPool pool;
  Meeting all(4);
  std::atomic<int> met{0};
  run_beside(
      Threads(2, pool), [&] { parallel_for(2, Threads(2, pool), [&](std::size_t) { met += all.attend(); }); },
      [&] { parallel_for(2, Threads(2, pool), [&](std::size_t) { met += all.attend(); }); });
  EXPECT_EQ(met, 4);
  EXPECT_EQ(pool.size(), 3u);
}

// Work beside waits while every core is claimed (the union's corefinements side by side), and goes
// on once one is released; a claim of no CoreClaims is none.
TEST(Threads, WorkBesideWaitsWhileEveryCoreIsClaimed) {
  CoreClaims claims(2);
  claims.wait_for_a_core();  // nothing claimed
  std::optional<CoreClaims::Claim> first(&claims);
  claims.wait_for_a_core();  // one core of two
  std::optional<CoreClaims::Claim> second(&claims);
  { const CoreClaims::Claim none(nullptr); }
  std::atomic<bool> went_on{false};
  std::thread beside([&] {
    claims.wait_for_a_core();
    went_on = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_FALSE(went_on) << "went on with both cores claimed";
  second.reset();
  beside.join();
  EXPECT_TRUE(went_on);
}

// A self-intersection test calls its hook before each part it tries to claim (the last try finds
// none left): where work beside a union waits for a core.
TEST(Threads, ASelfIntersectionTestCallsItsHookBeforeEachPart) {
  const TriangleMesh sphere = uv_sphere({0, 0, 0}, 1, 16, 32);
  geometry::SelfIntersectionTest test(sphere, nullptr, 1, 5);
  int calls = 0;
  test.work([&] { ++calls; });
  EXPECT_EQ(calls, 6);
  EXPECT_TRUE(test.pairs().empty());
}

TEST(Threads, AnErrorInAPoolsLoopIsRethrownAndThePoolWorksOn) {
  ThreadPool pool;
  for (int loop = 0; loop < 3; ++loop) {
    try {
      parallel_for(64, Threads(3, pool), [&](std::size_t k) {
        if (k == 20 || k == 40) throw std::runtime_error("chunk " + std::to_string(k));
      });
      ADD_FAILURE() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "chunk 20");
    }
    EXPECT_EQ(pool.size(), 2u);
  }
}

TEST(Threads, ResultsAreBitIdenticalForAnyThreadCount) {
  const auto m = transformed(torus({0, 0, 0}, 1.0, 0.35, 24, 48), rotation({1, 2, 0}, 0.4), {0.01, 0.02, 0.03});
  std::vector<std::vector<io::CellFractions>> runs;
  std::vector<std::vector<Vec3>> points;  // of the body faces, in face order
  for (int threads : {1, 2, 3, 7}) {
    MeshSettings s;
    s.grid = cells_grid(60000);
    s.threads = threads;
    const auto r = mesh_bodies({make_body(m)}, s, silent());
    runs.push_back(io::merged_fractions(r));
    auto& p = points.emplace_back();
    for (const auto& f : r.cells[0].faces) p.insert(p.end(), r.cells[0].points.begin() + std::ptrdiff_t(f.first_point),
                                                    r.cells[0].points.begin() + std::ptrdiff_t(f.first_point + f.point_count));
  }
  for (std::size_t k = 1; k < runs.size(); ++k) {
    ASSERT_EQ(runs[k].size(), runs[0].size());
    EXPECT_EQ(0, std::memcmp(runs[k].data(), runs[0].data(), runs[0].size() * sizeof(io::CellFractions)));
    EXPECT_EQ(points[k], points[0]);
  }
}

}  // namespace
}  // namespace cutcell::test
