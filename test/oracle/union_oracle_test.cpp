// The union step against CGAL's Nef polyhedra on random bodies placed on a lattice of quarters:
// boxes, octahedra and coarse spheres whose faces, edges and corners there often lie in one
// another's faces and edges (coplanar overlaps, bodies touching along an edge or at a corner,
// equators in faces: the cases that broke the union). Whatever the union step does (one union,
// bodies that only touch meshed side by side, a split of a union that is not a manifold), the
// meshed volume is the exact volume of the union; the one error allowed is "not a manifold", and
// only where the exact union is not one (a union pinched at a corner is meshed as one body).
#include "checks.hpp"
#include "shapes.hpp"

#include <cutcell/error.hpp>
#include <cutcell/geometry.hpp>

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Nef_polyhedron_3.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/convert_nef_polyhedron_to_polygon_mesh.h>

#include <bit>
#include <random>

namespace cutcell::test {
namespace {

using EK = CGAL::Exact_predicates_exact_constructions_kernel;
using SM = CGAL::Surface_mesh<EK::Point_3>;
using Nef = CGAL::Nef_polyhedron_3<EK>;

struct ExactUnion {
  bool manifold;
  double volume;
};

Nef nef_of(const Body& b) {
  SM sm;
  for (const auto& v : b.mesh.vertices) sm.add_vertex(EK::Point_3(v[0], v[1], v[2]));
  for (const auto& t : b.mesh.triangles) sm.add_face(SM::Vertex_index(t[0]), SM::Vertex_index(t[1]), SM::Vertex_index(t[2]));
  return Nef(sm);
}

EK::FT volume_of(const Nef& n) {
  if (n.is_empty()) return 0;
  SM sm;
  CGAL::convert_nef_polyhedron_to_polygon_mesh(n, sm, true);
  return CGAL::Polygon_mesh_processing::volume(sm);
}

// Whether the union is a manifold (Nef's own test), and its volume by inclusion and exclusion:
// the bodies are convex, so every intersection is a convex polyhedron (regularised: a shared
// face or edge has none) whose mesh has no holes, which a union's has where it is not a manifold
// (CGAL's conversion to a polygon soup crashes there).
ExactUnion nef_union(const std::vector<Body>& bodies) {
  std::vector<Nef> nefs;
  Nef u;
  for (const auto& b : bodies) nefs.push_back(nef_of(b)), u += nefs.back();
  EK::FT volume = 0;
  for (unsigned subset = 1; subset < (1u << bodies.size()); ++subset) {
    Nef common;
    bool first = true;
    for (std::size_t i = 0; i < bodies.size(); ++i)
      if (subset >> i & 1) common = first ? nefs[i] : (common * nefs[i]).regularization(), first = false;
    const EK::FT v = volume_of(common);
    volume += std::popcount(subset) % 2 ? v : -v;
  }
  return {u.is_simple(), CGAL::to_double(volume)};
}

double quarter(std::mt19937& rng, int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng) * 0.25; }

TriangleMesh random_body(std::mt19937& rng) {
  const Vec3 c{quarter(rng, -4, 4), quarter(rng, -4, 4), quarter(rng, -4, 4)};
  switch (std::uniform_int_distribution<int>(0, 3)(rng)) {
    case 0:
    case 1: {
      const Vec3 size{quarter(rng, 1, 8), quarter(rng, 1, 8), quarter(rng, 1, 8)};
      return box(c, c + size);
    }
    case 2:
      return octahedron(c, quarter(rng, 1, 6));
    default:
      return uv_sphere(c, quarter(rng, 2, 6), 4, 8);  // poles and equator on the lattice
  }
}

TEST(UnionOracle, RandomLatticeBodiesGiveTheExactUnionsVolume) {
  std::mt19937 rng(20261217);
  int unions = 0, split_or_separate = 0, errors = 0;
  for (int round = 0; round < 150; ++round) {
    const int n = std::uniform_int_distribution<int>(2, 4)(rng);
    std::vector<Body> bodies;
    for (int i = 0; i < n; ++i) bodies.push_back(make_body(random_body(rng), i + 1, "body " + std::to_string(i + 1)));
    const ExactUnion exact = nef_union(bodies);
    try {
      const auto r = mesh_bodies(bodies, cells_grid(3000), silent());
      EXPECT_NEAR(r.mesh_volume, exact.volume, 1e-12 * exact.volume) << "round " << round;
      expect_consistent(r);
      r.unions.groups.empty() || r.bodies.size() > 1 ? ++split_or_separate : ++unions;
    } catch (const Error& e) {
      ++errors;
      EXPECT_FALSE(exact.manifold) << "round " << round << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find("not a manifold"), std::string::npos) << "round " << round << ": " << e.what();
    }
  }
  // The lattice must make both outcomes common, or the test tests little (errors are rare: see
  // Union.AUnionThatIsNotAManifoldIsAnError).
  EXPECT_GT(unions, 20);
  EXPECT_GT(split_or_separate, 20);
  std::printf("unions %d, split or separate %d, errors %d\n", unions, split_or_separate, errors);
}

// Moves a body as scripts' random placements do: new[a] = flip[a] * (v[perm[a]] * scale - centre[perm[a]]) + shift[a].
void place(Body& b, double scale, std::array<int, 3> perm, Vec3 flip, Vec3 centre, Vec3 shift) {
  for (auto& v : b.mesh.vertices) {
    const Vec3 o = v;
    for (int a = 0; a < 3; ++a) v[a] = flip[a] * (o[perm[a]] * scale - centre[perm[a]]) + shift[a];
  }
  if (flip[0] * flip[1] * flip[2] * (perm == std::array<int, 3>{0, 1, 2} || perm == std::array<int, 3>{1, 2, 0} || perm == std::array<int, 3>{2, 0, 1} ? 1 : -1) < 0)
    for (auto& t : b.mesh.triangles) std::swap(t[1], t[2]);
}

// The fandisk and the anchor placed so that faces of the two lie 1.7e-14 apart: the rounded union
// has a strip of exactly collinear triangles along one line there (each flip met another flat
// triangle), which failed as "a T-junction patched by a sliver" until CGAL's repair of degenerate
// faces took what the mends left.
TEST(UnionOracle, AStripOfCollinearTrianglesIsRepaired) {
  auto bodies = read_bodies({std::string(CUTCELL_CGAL_DATA) + "/fandisk_large.off", std::string(CUTCELL_CGAL_DATA) + "/anchor.off"}, silent());
  ASSERT_EQ(bodies.size(), 2u);
  place(bodies[0], 0.5, {1, 2, 0}, {1, -1, 1}, {1.25, 7.625, -0.625}, {0.625, 0.0, -0.125});
  place(bodies[1], 2.0, {0, 1, 2}, {-1, 1, -1}, {0, 0, 0}, {-1.0, -0.125, 0.0});
  const auto r = mesh_bodies(bodies, cells_grid(20000), silent());
  ASSERT_EQ(r.unions.groups.size(), 1u);
  const auto& g = r.unions.groups[0];
  EXPECT_GT(g.mended.removed, 0u);
  EXPECT_NEAR(r.mesh_volume, g.exact_volume, 1e-12 * g.exact_volume);
  expect_consistent(r);
}

}  // namespace
}  // namespace cutcell::test
