// The reference-volume suite (ctest label `reference`): every model of reference_models/ at
// several resolutions, random grid offsets and rigid rotations, against its exact volume, plus
// analytic per-cell values where they are known.
#include "checks.hpp"
#include "shapes.hpp"

#include <cutcell/exact.hpp>

#include <gmpxx.h>
#include <gtest/gtest-spi.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>

namespace cutcell::test {
namespace {

struct Entry {
  std::string name, file;
  mpq_class volume;  // exact, from the manifest
};

std::vector<Entry> manifest() {
  std::ifstream in(std::string(CUTCELL_SOURCE_DIR) + "/reference_models/manifest.json");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  std::vector<Entry> out;
  const std::regex entry(R"re("name": "([^"]+)",\s*"file": "([^"]+)",[^{}]*?"volume_exact": "(\d+)/(\d+)")re");
  for (std::sregex_iterator it(text.begin(), text.end(), entry), end; it != end; ++it)
    out.push_back({(*it)[1], (*it)[2], mpq_class((*it)[3].str() + "/" + (*it)[4].str())});
  return out;
}

struct Case {
  std::size_t model;
  std::int64_t cells;
  bool rotate;
  std::string name;
};

std::vector<Case> cases() {
  std::vector<Case> c;
  const auto m = manifest();
  for (std::size_t k = 0; k < m.size(); ++k)
    for (std::int64_t cells : {3000, 40000, 250000})
      for (bool rotate : {false, true}) {
        if (m[k].name == "casting_pulley" && cells > 40000) continue;  // the benchmark covers it
        c.push_back({k, cells, rotate, m[k].name + "_" + std::to_string(cells) + (rotate ? "_rotated" : "")});
      }
  return c;
}

class Reference : public ::testing::TestWithParam<Case> {};

TEST_P(Reference, VolumeClosureAndSharedFaces) {
  const auto& c = GetParam();
  const auto entry = manifest()[c.model];
  auto bodies = read_bodies({std::string(CUTCELL_SOURCE_DIR) + "/reference_models/" + entry.file}, silent());
  ASSERT_GE(bodies.size(), 1u);
  // The file holds exactly the manifest's polyhedra (several solid blocks: several bodies).
  double file_volume = 0;
  for (const auto& b : bodies) file_volume += geometry::enclosed_volume(b.mesh);
  EXPECT_NEAR(file_volume, entry.volume.get_d(), 1e-15 * file_volume);
  std::mt19937_64 rng(std::hash<std::string>{}(c.name));
  std::uniform_real_distribution<double> u(-1, 1);
  const auto rot = rotation({u(rng), u(rng), u(rng) + 2}, 3 * u(rng));
  const Vec3 shift{u(rng), u(rng), u(rng)};
  double exact = 0;
  Vec3 lo = bodies[0].mesh.vertices[0], hi = lo;
  for (auto& b : bodies) {
    if (c.rotate) b.mesh = transformed(b.mesh, rot, shift);
    exact += geometry::enclosed_volume(b.mesh);  // exact for the rotated copy too
    for (const auto& v : b.mesh.vertices)
      for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], v[a]), hi[a] = std::max(hi[a], v[a]);
  }
  // A grid at a random offset: --dx from the cell count, origin shifted by a random fraction.
  const double h = std::cbrt((hi[0] - lo[0] + 0.1) * (hi[1] - lo[1] + 0.1) * (hi[2] - lo[2] + 0.1) / double(c.cells));
  GridRequest req;
  req.dx = h;
  req.origin = Vec3{lo[0] - h * (1.5 + 0.5 * u(rng)), lo[1] - h * (1.5 + 0.5 * u(rng)), lo[2] - h * (1.5 + 0.5 * u(rng))};
  const auto r = mesh_bodies(std::move(bodies), req, silent());
  EXPECT_NEAR(r.fraction_volume, exact, 1e-10 * exact);
  expect_consistent(r, 1e-10);
}

INSTANTIATE_TEST_SUITE_P(Models, Reference, ::testing::ValuesIn(cases()), [](const auto& info) { return info.param.name; });

// Volume of {x in [0,1]^3 : n.x <= d}, by inclusion-exclusion over the corners (n_i != 0).
double cube_below_plane(Vec3 n, double d) {
  for (int a = 0; a < 3; ++a)
    if (n[a] < 0) d -= n[a], n[a] = -n[a];  // flip the axis: x -> 1 - x
  double v = 0;
  for (int corner = 0; corner < 8; ++corner) {
    double s = d;
    int bits = 0;
    for (int a = 0; a < 3; ++a)
      if (corner >> a & 1) s -= n[a], ++bits;
    if (s > 0) v += (bits % 2 ? -1 : 1) * s * s * s;
  }
  return v / (6 * n[0] * n[1] * n[2]);
}

TEST(Reference, HalfSpaceCutOfACellMatchesThePlaneCubeVolume) {
  // A big rotated cube; cells cut by one face only (away from its edges) are half-space cuts.
  const auto rot = rotation({0.3, -0.5, 0.8}, 0.9);
  const auto m = transformed(box({-5, -5, -5}, {5, 5, 5}), rot, {0.1, 0.2, 0.3});
  const double h = 0.37;
  const auto r = mesh_one(make_body(m), dx_grid(h, {-9.1, -9.2, -9.3}, {50, 50, 50}));
  // Faces of the cube: outward normals rot * (+-e_a), offset 5 from the centre.
  const Vec3 centre{0.1, 0.2, 0.3};
  int checked = 0;
  for (const auto& f : io::merged_fractions(r)) {
    if (r.state.type(std::size_t(f.cell)) != CellType::Cut) continue;
    const auto idx = r.grid.cell_index(f.cell);
    const Vec3 corner{r.grid.plane[0][idx[0]], r.grid.plane[1][idx[1]], r.grid.plane[2][idx[2]]};
    // Which faces' planes pass through this cell?
    std::vector<std::pair<Vec3, double>> planes;
    for (int a = 0; a < 3; ++a)
      for (double sgn : {-1.0, 1.0}) {
        const Vec3 n{sgn * rot[0][a], sgn * rot[1][a], sgn * rot[2][a]};
        const double d = dot(n, centre) + 5;  // solid: n.x <= d
        double lo = INFINITY, hi = -INFINITY;
        for (int k = 0; k < 8; ++k) {
          const Vec3 p = corner + Vec3{k & 1 ? h : 0, k & 2 ? h : 0, k & 4 ? h : 0};
          lo = std::min(lo, dot(n, p) - d), hi = std::max(hi, dot(n, p) - d);
        }
        if (lo < 0 && hi > 0) planes.push_back({n, d});
      }
    if (planes.size() != 1) continue;
    const auto& [n, d] = planes[0];
    const double want = cube_below_plane(n, (d - dot(n, corner)) / h);
    EXPECT_NEAR(f.vf, want, 1e-10) << "cell " << idx[0] << "," << idx[1] << "," << idx[2];
    ++checked;
  }
  EXPECT_GT(checked, 1000);
}

// The suite must notice a fraction that is wrong by 1e-9: perturb one and watch the checks fail.
TEST(Reference, ChecksFailWhenOneFractionIsOffBy1e9) {
  const auto sphere = uv_sphere({0.01, 0.02, 0.03}, 1.0, 16, 32);
  MeshSettings s;
  s.grid = cells_grid(20000);
  auto r = mesh_bodies({make_body(sphere)}, s, silent());
  auto& cells = r.cells[0].cells;
  const auto it = std::find_if(cells.begin(), cells.end(), [](const mesh::CutCell& c) { return c.cut && c.vf > 0.2; });
  ASSERT_NE(it, cells.end());
  // The volume fraction: the exact comparison sees it.
  it->vf += 1e-9;
  exact::VerifyReport report;
  const auto crossings = mesh::compute_crossings(r.grid, r.bodies[0], 1);
  exact::verify_exact(r.grid, r.bodies[0], crossings, r.cells[0], 1e-10, 1, report);
  EXPECT_EQ(report.over_tolerance.size(), 1u);
  // A face fraction: its neighbour no longer agrees.
  it->vf -= 1e-9;
  it->af[1] += 1e-9;
  ::testing::TestPartResultArray failures;
  {
    ::testing::ScopedFakeTestPartResultReporter catcher(::testing::ScopedFakeTestPartResultReporter::INTERCEPT_ONLY_CURRENT_THREAD, &failures);
    expect_consistent(r);
  }
  ASSERT_GE(failures.size(), 1);
  EXPECT_NE(std::string(failures.GetTestPartResult(0).message()).find("neighbour"), std::string::npos);
}

// Real meshes nobody here wrote: a sample of cells compared with the exact path.
TEST(Reference, RealMeshesAgreeWithTheExactPath) {
  for (const char* f : {"elephant.off", "knot1.off", "femur.off", "anchor.off"}) {
    SCOPED_TRACE(f);
    MeshSettings s;
    s.grid = cells_grid(60000);
    s.verify = Verify::Exact;
    const auto r = mesh_bodies(read_bodies({std::string(CUTCELL_CGAL_DATA) + "/" + f}, silent()), s, silent());
    ASSERT_TRUE(r.verify);
    EXPECT_LE(r.verify->max_vf, 1e-12);
    EXPECT_LE(r.verify->max_af, 1e-12);
    expect_consistent(r, 1e-12);
  }
}

// A real mesh whose vertices and faces lie exactly on grid planes: the plain voxel mesh comes out,
// and a grid through its vertices but not its faces still verifies exactly.
TEST(Reference, LatticeMeshOnGridPlanes) {
  const std::string path = std::string(CUTCELL_CGAL_DATA) + "/cube-meshed.off";
  MeshSettings s;
  s.grid = dx_grid(0.25, {-1.5, -1.5, -1.5}, {12, 12, 12});
  s.verify = Verify::Exact;
  const auto aligned = mesh_bodies(read_bodies({path}, silent()), s, silent());
  EXPECT_EQ(aligned.cut, 0);
  EXPECT_EQ(aligned.inner, 512);
  s.grid = dx_grid(0.125, {-1.3125, -1.25, -1.375}, {22, 22, 22});
  const auto shifted = mesh_bodies(read_bodies({path}, silent()), s, silent());
  ASSERT_TRUE(shifted.verify);
  EXPECT_GT(shifted.exact_decision_cells, 0u) << "vertices on planes";
  EXPECT_LE(shifted.verify->max_vf, 1e-12);
  EXPECT_LE(shifted.verify->max_af, 1e-12);
  expect_consistent(shifted, 1e-12);
}

}  // namespace
}  // namespace cutcell::test
