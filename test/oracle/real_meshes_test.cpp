// Real closed meshes nobody here wrote (Debian's libcgal-demo data), on grids with arbitrary
// origins: sampled cut cells against the exact oracle, sampled non-cut cells against CGAL's
// exact inside test, and the sum over cells against the mesh volume.
#include "checks.hpp"
#include "exact_oracle.hpp"

#include <cutcell/error.hpp>

#include <gtest/gtest-spi.h>

#include <filesystem>
#include <map>
#include <random>

namespace cutcell::test {
namespace {

std::string data_dir() { return CUTCELL_CGAL_DATA; }

struct RealCase {
  const char* file;
  double h_fraction;  // cell size as a fraction of the largest bounding-box side
};

void PrintTo(const RealCase& c, std::ostream* os) { *os << c.file << " h=" << c.h_fraction; }

class RealMeshes : public ::testing::TestWithParam<RealCase> {};

TEST_P(RealMeshes, MatchTheExactOracle) {
  const std::string path = data_dir() + "/" + GetParam().file;
  ASSERT_TRUE(std::filesystem::exists(path)) << path << " missing: install libcgal-demo (scripts/setup does)";
  auto bodies = read_bodies({path}, silent());
  const Body& body = bodies.front();
  Vec3 lo = body.mesh.vertices[0], hi = lo;
  for (const auto& v : body.mesh.vertices)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], v[a]), hi[a] = std::max(hi[a], v[a]);
  const double h = GetParam().h_fraction * std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  std::mt19937_64 rng(std::hash<std::string>{}(GetParam().file));
  std::uniform_real_distribution<double> u(0, 1);
  GridRequest req;
  req.dx = h;
  req.origin = Vec3{lo[0] - h * (1 + u(rng)), lo[1] - h * (1 + u(rng)), lo[2] - h * (1 + u(rng))};
  const auto r = mesh_bodies(std::move(bodies), req, silent());
  expect_consistent(r, 1e-11);
  const ExactOracle oracle(r.bodies.front().mesh);
  auto merged = io::merged_fractions(r);
  std::vector<io::CellFractions> cut;
  for (const auto& f : merged)
    if (r.state.type(std::size_t(f.cell)) == CellType::Cut) cut.push_back(f);
  ASSERT_FALSE(cut.empty());
  std::shuffle(cut.begin(), cut.end(), rng);
  double worst = 0;
  for (std::size_t s = 0; s < std::min<std::size_t>(25, cut.size()); ++s) {
    const auto want = oracle.cell(r.grid, cut[s].cell);
    EXPECT_NEAR(cut[s].vf, want.vf, 1e-9) << "cell " << cut[s].cell;
    worst = std::max(worst, std::abs(cut[s].vf - want.vf));
    for (int d = 0; d < 6; ++d) {
      EXPECT_NEAR(cut[s].af[d], want.af[d], 1e-9) << "cell " << cut[s].cell << " face " << d;
      worst = std::max(worst, std::abs(cut[s].af[d] - want.af[d]));
    }
  }
  RecordProperty("worst_deviation", std::to_string(worst));
  // Non-cut cells: their centre is inside the solid exactly when they are inner.
  std::uniform_int_distribution<CellId> pick(0, r.grid.cell_count() - 1);
  int checked = 0;
  for (int s = 0; s < 20000 && checked < 1500; ++s) {
    const CellId c = pick(rng);
    if (r.state.type(std::size_t(c)) == CellType::Cut) continue;
    const auto idx = r.grid.cell_index(c);
    Vec3 centre;
    for (int a = 0; a < 3; ++a) centre[a] = r.grid.origin[a] + (double(idx[a]) + 0.5) * r.grid.spacing[a];
    EXPECT_EQ(r.state.type(std::size_t(c)) == CellType::Inner, oracle.inside(centre)) << "cell " << c;
    ++checked;
  }
}

INSTANTIATE_TEST_SUITE_P(LibCgalDemo, RealMeshes,
                         ::testing::Values(RealCase{"elephant.off", 0.021}, RealCase{"knot1.off", 0.017},
                                           RealCase{"rotor.off", 0.019}, RealCase{"anchor.off", 0.023},
                                           RealCase{"femur.off", 0.013}, RealCase{"spool.off", 0.029},
                                           RealCase{"handle.off", 0.031}, RealCase{"fandisk_large.off", 0.027},
                                           RealCase{"turbine.off", 0.015}),
                         [](const auto& info) {
                           std::string n = info.param.file;
                           return n.substr(0, n.find('.'));
                         });

// The comparison above must notice a fraction that is off by 1e-9: perturb one and watch it fail.
TEST(RealMeshes, ComparisonCatchesAValueOffBy1e9) {
  auto bodies = read_bodies({data_dir() + "/rotor.off"}, silent());
  const auto r = mesh_bodies(std::move(bodies), cells_grid(20000), silent());
  const ExactOracle oracle(r.bodies.front().mesh);
  for (const auto& f : io::merged_fractions(r)) {
    if (r.state.type(std::size_t(f.cell)) != CellType::Cut || f.vf < 0.1) continue;
    const auto want = oracle.cell(r.grid, f.cell);
    EXPECT_NEAR(f.vf, want.vf, 1e-9);
    EXPECT_NONFATAL_FAILURE(EXPECT_NEAR(f.vf + 2e-9, want.vf, 1e-9), "");
    EXPECT_NONFATAL_FAILURE(EXPECT_NEAR(f.af[3] - 2e-9, want.af[3], 1e-9), "");
    break;
  }
}

TEST(RealMeshes, OpenAndSelfIntersectingMeshesAreClearErrors) {
  for (const char* f : {"pig.stl", "mushroom.off", "ChineseDragon-10kv.off", "camel.off", "bull.off"}) {
    const std::string path = data_dir() + "/" + f;
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    try {
      mesh_bodies(read_bodies({path}, silent()), cells_grid(20000), silent());
      ADD_FAILURE() << f << ": no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("facet"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace cutcell::test
