// The degenerate catalogue (issue 3): each case is meshed with --verify-exact semantics, so the
// fast path is compared with the exact path cell by cell, and the volume with the exact one.
#include "checks.hpp"
#include "shapes.hpp"

#include <cutcell/exact.hpp>

namespace cutcell::test {
namespace {

MeshResult verified(std::vector<Body> bodies, GridRequest grid, Verify how = Verify::Exact) {
  MeshSettings s;
  s.grid = grid;
  s.verify = how;
  return mesh_bodies(std::move(bodies), s, silent());
}

void expect_exact(const MeshResult& r, double tol = 1e-12) {
  ASSERT_TRUE(r.verify);
  EXPECT_GT(r.verify->cells, 0u);
  EXPECT_LE(r.verify->max_vf, tol);
  EXPECT_LE(r.verify->max_af, tol);
  EXPECT_TRUE(r.verify->over_tolerance.empty());
  EXPECT_EQ(r.verify->classification_mismatches, 0u);
  expect_consistent(r, 1e-12);
}

struct Degenerate {
  std::string name;
  std::vector<TriangleMesh> bodies;
  GridRequest grid;
  bool nef = false;  // also check against the Nef oracle (small cases)
};

std::vector<Degenerate> catalogue() {
  std::vector<Degenerate> c;
  // Vertices on grid nodes: an octahedron centred on a node, its corners on nodes too.
  c.push_back({"vertices_on_nodes", {octahedron({1, 1, 1}, 0.5)}, dx_grid(0.25, {0, 0, 0}, {8, 8, 8}), true});
  // Edges along grid lines: a box whose x and y faces sit on planes, z faces off them.
  c.push_back({"edges_on_grid_lines", {box({0.25, 0.5, 0.3}, {1.0, 1.25, 1.1})}, dx_grid(0.25, {0, 0, 0}, {6, 7, 6}), true});
  // A tetrahedron with an edge along a grid line and a vertex on a node.
  c.push_back({"tetrahedron_edge_on_line", {tetrahedron({0.5, 0.5, 0.25}, {0.5, 0.5, 1.25}, {1.3, 0.6, 0.7}, {0.6, 1.4, 0.9})},
               dx_grid(0.25, {0, 0, 0}, {7, 7, 7}), true});
  // Faces in grid planes, rotated about z so the other faces are oblique.
  c.push_back({"faces_in_planes", {transformed(box({-0.4, -0.3, 0.5}, {0.4, 0.3, 1.0}), rotation({0, 0, 1}, 0.6), {1, 1, 0})},
               dx_grid(0.25, {0, 0, 0}, {8, 8, 6}), true});
  // A face holding a whole section loop: a thin pin crossing a z face (fig. 6d, type 4) ...
  c.push_back({"loop_inside_face", {uv_sphere({0.55, 0.6, 0.5}, 0.05, 8, 16)}, dx_grid(0.5, {0, 0, 0}, {3, 3, 3})});
  // ... several loops in one face ...
  c.push_back({"loops_in_one_face",
               {merged(uv_sphere({0.6, 0.6, 0.5}, 0.05, 8, 16), uv_sphere({0.85, 0.8, 0.5}, 0.06, 8, 16))},
               dx_grid(0.5, {0, 0, 0}, {3, 3, 3})});
  // ... and a hole: a tube whose bore makes a loop that is a hole in the face's solid part.
  c.push_back({"hole_in_face", {revolve({{0.04, -0.3}, {0.45, -0.3}, {0.45, 0.3}, {0.04, 0.3}}, 24, {0.74, 0.76, 0.5}, true)},
               dx_grid(0.5, {0, 0, 0}, {3, 3, 3})});
  // A sliver far thinner than a cell.
  c.push_back({"sliver", {transformed(box({-0.6, -0.6, -1e-7}, {0.6, 0.6, 1e-7}), rotation({0.3, 0.2, 1}, 0.2), {1, 1, 1})},
               cells_grid(4000)});
  // Two shells of one body touching at a vertex, which lies on a grid node (a non-manifold vertex:
  // the edges are fine, the crossings meet at the node).
  c.push_back({"shells_touching_at_a_vertex", {welded(merged(box({0.25, 0.25, 0.25}, {0.75, 0.75, 0.75}), box({0.75, 0.75, 0.75}, {1.3, 1.2, 1.1})))},
               dx_grid(0.25, {0, 0, 0}, {7, 7, 7}), true});
  // Coordinates offset by 1e6, and a model scaled to 1e-4.
  c.push_back({"offset_1e6", {transformed(uv_sphere({0, 0, 0}, 1.0, 12, 24), rotation({1, 1, 1}, 0.3), {1e6, -1e6, 1e6})}, cells_grid(8000)});
  c.push_back({"scaled_1em4", {transformed(torus({0, 0, 0}, 1e-4, 3e-5, 12, 24), rotation({1, 0, 0}, 0.5), {0, 0, 0})}, cells_grid(8000)});
  return c;
}

class DegenerateCatalogue : public ::testing::TestWithParam<int> {};

TEST_P(DegenerateCatalogue, FastPathMatchesExactPath) {
  const auto c = catalogue()[GetParam()];
  std::vector<Body> bodies;
  for (const auto& m : c.bodies) bodies.push_back(make_body(m, int(bodies.size()) + 1));
  const auto r = verified(bodies, c.grid);
  expect_exact(r);
  if (c.nef) {
    const auto n = verified(bodies, c.grid, Verify::Nef);
    ASSERT_TRUE(n.verify);
    EXPECT_LE(n.verify->max_vf, 1e-12);
    EXPECT_LE(n.verify->max_af, 1e-12) << "(walls: the Nef oracle applies the strict-inside rule)";
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, DegenerateCatalogue, ::testing::Range(0, int(catalogue().size())),
                         [](const auto& info) { return catalogue()[info.param].name; });

TEST(Exact, LoopInsideAFaceGivesTheLoopArea) {
  // The sphere's section on plane z = 0.5 is a small polygon inside face (1,1) of that plane.
  const auto sphere = uv_sphere({0.55, 0.6, 0.5}, 0.05, 8, 16);
  const auto r = verified({make_body(sphere)}, dx_grid(0.5, {0, 0, 0}, {3, 3, 3}));
  double section = 0;  // area of the equator polygon of the UV sphere (16 segments, radius 0.05)
  section = 0.5 * 16 * 0.05 * 0.05 * std::sin(2 * std::numbers::pi / 16);
  for (const auto& f : io::merged_fractions(r))
    if (f.cell == r.grid.cell_id(1, 1, 1)) {
      EXPECT_NEAR(f.af[4] * 0.25, section, 1e-15);
    }
}

TEST(Exact, UnionCasesVerify) {
  std::vector<Body> spheres{make_body(uv_sphere({0, 0, 0}, 1.0, 16, 32), 1), make_body(uv_sphere({0.9, 0.3, 0.2}, 0.8, 16, 32), 2)};
  const auto r = verified(spheres, cells_grid(20000));
  expect_exact(r);
  // The sum over cells is the exact volume of the union (before its rounding to doubles) to 1e-12.
  ASSERT_EQ(r.unions.groups.size(), 1u);
  EXPECT_NEAR(r.fraction_volume, r.unions.groups[0].exact_volume, 1e-12 * r.unions.groups[0].exact_volume);
  // A part with an overlapping sprue and gate.
  std::vector<Body> part{make_body(box({0, 0, 0}, {2, 1, 0.3}), 1), make_body(cone({1.7, 0.5, 0.1}, 0.2, 1.5, 24), 2),
                         make_body(box({1.55, 0.4, 0.05}, {2.2, 0.6, 0.2}), 3)};
  expect_exact(verified(part, cells_grid(20000)));
}

TEST(Exact, DegeneratePositionsAreDecidedExactly) {
  // A sphere whose equator vertices lie on grid planes: the filters cannot decide, GMP does.
  MeshSettings s;
  s.grid = dx_grid(0.2, {-1.3, -1.3, -1.3}, {13, 13, 13});
  const auto r = mesh_bodies({make_body(uv_sphere({-0.1, -0.1, -0.1}, 1.0, 16, 32))}, s, silent());
  EXPECT_GT(r.exact_decision_cells, 0u);
  EXPECT_GT(r.exact_predicates, 0u);
  expect_consistent(r);
}

TEST(Exact, SliverCellsAreFlaggedAndRecomputed) {
  const auto plate = transformed(box({-0.6, -0.6, -1e-7}, {0.6, 0.6, 1e-7}), rotation({0.3, 0.2, 1}, 0.2), {1, 1, 1});
  MeshSettings s;
  s.grid = cells_grid(4000);
  const auto r = mesh_bodies({make_body(plate)}, s, silent());
  EXPECT_GT(r.flagged, 0u);
  EXPECT_EQ(r.recomputed, r.flagged);
  expect_consistent(r, 1e-12);
  // Without the exact recomputation the volume check of this sliver is visibly worse.
  s.exact_recompute = false;
  const auto fast = mesh_bodies({make_body(plate)}, s, silent());
  EXPECT_EQ(fast.recomputed, 0u);
  EXPECT_GT(std::abs(fast.fraction_volume - fast.mesh_volume), std::abs(r.fraction_volume - r.mesh_volume));
}

// The exact path clips each cell a window of cells needs once and hands the pieces to the cell and
// its lower neighbours: a batch of cells in two windows (over 4,096 cells) gets the values each
// cell gets alone (whose pieces are only its own and its upper neighbours'), on any thread count.
TEST(Exact, ABatchOfCellsGetsTheValuesEachCellGetsAlone) {
  const auto m = transformed(torus({0, 0, 0}, 1.0, 0.35, 24, 48), rotation({1, 2, 0}, 0.4), {0.01, 0.02, 0.03});
  MeshSettings s;
  s.grid = cells_grid(100000);
  const auto r = mesh_bodies({make_body(m)}, s, silent());
  const auto crossings = mesh::compute_crossings(r.grid, r.bodies[0], 1);
  std::vector<CellId> cut;
  for (const auto& c : r.cells[0].cells)
    if (c.cut) cut.push_back(c.cell);
  ASSERT_GT(cut.size(), 4096u * 3 / 2) << cut.size();
  const exact::ExactCells ex(r.grid, r.bodies[0], crossings, r.cells[0].candidates);
  const auto batch = ex.compute(cut, 2);
  ASSERT_EQ(batch.size(), cut.size());
  const auto same = [](const exact::CellValues& a, const exact::CellValues& b) { return a.vf == b.vf && a.af == b.af; };
  const auto one_thread = ex.compute(cut, 1);
  for (std::size_t k = 0; k < cut.size(); ++k) ASSERT_TRUE(same(batch[k], one_thread[k])) << "cell " << cut[k];
  for (std::size_t k = 0; k < cut.size(); k += 37) {
    const auto alone = ex.compute({cut[k]}, 1);
    ASSERT_TRUE(same(batch[k], alone.front())) << "cell " << cut[k] << ": vf " << batch[k].vf << " alone " << alone.front().vf;
  }
  EXPECT_THROW(ex.compute({cut[1], cut[0]}, 1), std::logic_error);
}

}  // namespace
}  // namespace cutcell::test
