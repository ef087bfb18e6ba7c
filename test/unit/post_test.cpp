// Post-processor: exact level fills, fill sequences and actual shape mapping on analytic shapes.
#include <cutcell/asm.hpp>
#include <cutcell/error.hpp>
#include <cutcell/fill.hpp>

#include "checks.hpp"
#include "shapes.hpp"

#include <filesystem>
#include <map>

namespace cutcell::test {
namespace {
namespace fs = std::filesystem;

struct Meshed {
  fs::path dir;
  io::CcmMesh ccm;
  TriangleMesh surface;
};

Meshed mesh_to_ccm(const TriangleMesh& m, std::int64_t cells, const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("cutcell-post-" + name + "-" + std::to_string(cells));
  const auto r = mesh_one(make_body(m), cells_grid(cells));
  io::write_outputs(r, {dir.string(), 6, 0});
  return {dir, io::read_ccm((dir / "mesh.ccm").string()), r.bodies.front().mesh};
}

// The part of triangle t below z = level.
std::vector<Vec3> part_below(const TriangleMesh& m, const Tri& t, double level) {
  std::vector<Vec3> poly;
  for (int k = 0; k < 3; ++k) {
    const Vec3& p = m.vertices[t[k]];
    const Vec3& q = m.vertices[t[(k + 1) % 3]];
    if (p[2] <= level) poly.push_back(p);
    if ((p[2] <= level) != (q[2] <= level)) poly.push_back(p + ((level - p[2]) / (q[2] - p[2])) * (q - p));
  }
  return poly;
}

// Volume of the polyhedron below z = level, straight from its triangles (no grid involved):
// divergence theorem with F = (0, 0, z - level) over the triangles clipped at the level.
double volume_below(const TriangleMesh& m, double level) {
  double v = 0;
  for (const auto& t : m.triangles) {
    const auto poly = part_below(m, t, level);
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
      const Vec3 s = 0.5 * cross(poly[k] - poly[0], poly[k + 1] - poly[0]);
      v += s[2] * ((poly[0][2] + poly[k][2] + poly[k + 1][2]) / 3 - level);
    }
  }
  return v;
}

// Area of the surface below z = level, likewise.
double area_below(const TriangleMesh& m, double level) {
  double a = 0;
  for (const auto& t : m.triangles) {
    const auto poly = part_below(m, t, level);
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) a += 0.5 * norm(cross(poly[k] - poly[0], poly[k + 1] - poly[0]));
  }
  return a;
}

struct PostCase {
  std::string name;
  TriangleMesh mesh;
  double level;
};

std::vector<PostCase> post_cases() {
  return {{"sphere", uv_sphere({0.01, 0.02, 0.03}, 1.0, 24, 48), 0.137},
          {"torus", transformed(torus({0, 0, 0}, 1.0, 0.35, 24, 48), rotation({1, 0, 0}, 0.4), {0, 0, 0}), -0.05},
          {"rotated_cube", transformed(box({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}), rotation({1, 2, 3}, 0.7), {0.1, 0.2, 0.3}), 0.41},
          {"hollow_box", merged(box({0, 0, 0}, {1, 1, 1}), box({0.3, 0.25, 0.35}, {0.7, 0.8, 0.6}), true), 0.5}};
}

class Post : public ::testing::TestWithParam<int> {};

TEST_P(Post, LevelFillIsExact) {
  const auto c = post_cases()[GetParam()];
  const auto m = mesh_to_ccm(c.mesh, 129500, c.name);
  const post::LevelFiller filler(m.ccm, 2);
  const double want = volume_below(m.surface, c.level);
  const auto step = filler.at_level(c.level);
  EXPECT_NEAR(step.fluid_volume, want, 1e-10 * std::abs(geometry::enclosed_volume(m.surface)));
  // ... and the level that holds a given volume is found again.
  EXPECT_NEAR(filler.level_for_volume(want), c.level, 1e-9);
}

TEST_P(Post, ShapeMappingBoundsTheFluidWithinOnePercent) {
  const auto c = post_cases()[GetParam()];
  const auto m = mesh_to_ccm(c.mesh, 129500, c.name);
  const post::LevelFiller filler(m.ccm, 2);
  const auto step = filler.at_level(c.level);
  const post::ShapeMapper mapper(m.ccm, {});
  auto s = mapper.map(step.fill);
  post::measure_quality(s, m.ccm.grid.origin);
  const double want = volume_below(m.surface, c.level);
  EXPECT_NEAR(s.enclosed_volume, want, 0.01 * want) << "enclosed volume of the free surface and wetted wall";
  EXPECT_LT(s.max_outside, 1e-9) << "free surface outside the part";
  std::size_t free = 0, wall = 0;
  for (const auto& p : s.polygons) (p.part == post::SurfacePart::FreeSurface ? free : wall)++;
  EXPECT_GT(free, 0u);
  EXPECT_GT(wall, 0u);
}

double wetted_area(const post::AsmSurface& s) {
  double wet = 0;
  for (const auto& p : s.polygons) {
    if (p.part != post::SurfacePart::WettedWall) continue;
    for (std::uint32_t k = 1; k + 1 < p.count; ++k)
      wet += 0.5 * norm(cross(s.corner(p, k) - s.corner(p, 0), s.corner(p, k + 1) - s.corner(p, 0)));
  }
  return wet;
}

// The wetted wall of a level fill is the part's surface below the level, up to the band of cells
// the free surface crosses. A field above the iso value everywhere wets the whole surface, one
// below it nothing: there no cell has a free surface, and every body face is wet or dry whole.
TEST_P(Post, WettedWallIsTheSurfaceBelowTheFreeSurface) {
  const auto c = post_cases()[GetParam()];
  const auto m = mesh_to_ccm(c.mesh, 129500, c.name);
  const post::LevelFiller filler(m.ccm, 2);
  const post::ShapeMapper mapper(m.ccm, {});
  const double want = area_below(m.surface, c.level);
  EXPECT_NEAR(wetted_area(mapper.map(filler.at_level(c.level).fill)), want, 0.03 * want) << "level fill";
  const double all = area_below(m.surface, INFINITY);
  const std::size_t n = std::size_t(m.ccm.grid.cell_count());
  const auto wet = mapper.map(std::vector<float>(n, 0.7f));
  EXPECT_NEAR(wetted_area(wet), all, 1e-9 * all) << "fill 0.7 everywhere";
  const auto dry = mapper.map(std::vector<float>(n, 0.3f));
  EXPECT_EQ(dry.polygons.size(), 0u) << "fill 0.3 everywhere";
}

TEST_P(Post, ShapeMappingIsTheSameForAnyThreadCount) {
  const auto c = post_cases()[GetParam()];
  const auto m = mesh_to_ccm(c.mesh, 129500, c.name);
  const auto fill = post::LevelFiller(m.ccm, 2).at_level(c.level).fill;
  for (const auto average : {post::NodeAverage::Cells, post::NodeAverage::Volume}) {
    auto mapped = [&](int threads) {
      post::AsmOptions options;
      options.average = average;
      options.threads = threads;
      return post::ShapeMapper(m.ccm, options).map(fill).flattened();
    };
    const auto one = mapped(1);
    ASSERT_GT(one.polygons.size(), 0u);
    for (int threads : {2, 3}) {
      const auto many = mapped(threads);
      ASSERT_EQ(many.polygons.size(), one.polygons.size()) << threads << " threads";
      ASSERT_EQ(many.points.size(), one.points.size()) << threads << " threads";
      EXPECT_TRUE(many.points == one.points) << threads << " threads: the points differ";
      for (std::size_t k = 0; k < one.polygons.size(); ++k) {
        ASSERT_EQ(many.polygons[k].part, one.polygons[k].part) << k;
        ASSERT_EQ(many.polygons[k].count, one.polygons[k].count) << k;
      }
    }
  }
}

// The weld the asm command uses (the mesh's points entered once) against the weld from scratch:
// the same figures, and corner ids that are equal exactly where the positions are.
TEST_P(Post, QualityWithTheMeshWeldIsTheQualityFromScratch) {
  const auto c = post_cases()[GetParam()];
  const auto m = mesh_to_ccm(c.mesh, 129500, c.name);
  const post::ShapeMapper mapper(m.ccm, {});
  const post::PointWeld weld(m.ccm.points);
  const post::LevelFiller filler(m.ccm, 2);
  for (const double level : {c.level - 0.3, c.level, c.level + 0.3}) {
    auto scratch = mapper.map(filler.at_level(level).fill);
    auto welded = scratch;
    post::measure_quality(scratch, m.ccm.grid.origin);
    post::measure_quality(welded, m.ccm.grid.origin, weld);
    EXPECT_EQ(welded.open_edges, scratch.open_edges) << level;
    EXPECT_EQ(welded.enclosed_volume, scratch.enclosed_volume) << level;
    const auto ids = weld.corner_ids(welded);
    std::map<Vec3, std::uint32_t> id_at;
    std::map<std::uint32_t, Vec3> at_id;
    std::size_t k = 0, in_mesh = 0;
    for (const auto& poly : welded.polygons) {
      in_mesh += poly.in_mesh;
      for (std::uint32_t j = 0; j < poly.count; ++j, ++k) {
        const Vec3 p = welded.corner(poly, j);
        EXPECT_EQ(id_at.try_emplace(p, ids[k]).first->second, ids[k]) << "one position, two ids";
        EXPECT_EQ(at_id.try_emplace(ids[k], p).first->second, p) << "one id, two positions";
      }
    }
    EXPECT_EQ(k, ids.size());
    EXPECT_GT(in_mesh, 0u) << "no polygon took its corners from the mesh: the test would not test the weld";
  }
}

INSTANTIATE_TEST_SUITE_P(Shapes, Post, ::testing::Range(0, int(post_cases().size())),
                         [](const auto& info) { return post_cases()[info.param].name; });

TEST(Post, ShapeMappingConvergesWithRefinement) {
  const auto sphere = uv_sphere({0.01, 0.02, 0.03}, 1.0, 32, 64);
  const double level = 0.3;
  const double want = volume_below(sphere, level);
  std::vector<double> err;
  for (std::int64_t cells : {8000, 64000, 512000}) {
    const auto m = mesh_to_ccm(sphere, cells, "converge");
    auto s = post::ShapeMapper(m.ccm, {}).map(post::LevelFiller(m.ccm, 2).at_level(level).fill);
    post::measure_quality(s, m.ccm.grid.origin);
    err.push_back(std::abs(s.enclosed_volume - want) / want);
  }
  // Refining eightfold twice: the error falls (it levels off near 2e-4 here; see the issue note).
  EXPECT_LT(err[2], err[0]);
  EXPECT_LT(std::min(err[1], err[2]), 0.5 * err[0]);
  EXPECT_LT(err[2], 0.005);
}

// A unit cube's six faces as separate polygons (corners repeated face by face, as in mesh.ccm):
// closed, so no open edge; without its top face, the top face's four edges are open; with the top
// face twice, those edges are used three times (odd: open); the figures are the same with the
// faces' corners taken from mesh points through the weld. Volumes about the origin: a face at
// x, y or z = 1 adds a third, the others nothing.
TEST(Post, OpenEdgesAndEnclosedVolumeOfACube) {
  const std::vector<std::array<Vec3, 4>> faces{{{{0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}}}, {{{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}},
                                               {{{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}}}, {{{0, 1, 0}, {0, 1, 1}, {1, 1, 1}, {1, 1, 0}}},
                                               {{{0, 0, 0}, {0, 0, 1}, {0, 1, 1}, {0, 1, 0}}}, {{{1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {1, 0, 1}}}};
  std::vector<Vec3> mesh_points;
  for (const auto& f : faces) mesh_points.insert(mesh_points.end(), f.begin(), f.end());
  const post::PointWeld weld(mesh_points);
  auto surface = [&](const std::vector<int>& which, bool in_mesh) {
    post::AsmSurface s;
    s.mesh_points = &mesh_points;
    for (int f : which) {
      const std::uint32_t first = in_mesh ? std::uint32_t(4 * f) : std::uint32_t(s.points.size());
      if (!in_mesh) s.points.insert(s.points.end(), faces[f].begin(), faces[f].end());
      s.polygons.push_back({post::SurfacePart::WettedWall, first, 4, in_mesh});
    }
    return s;
  };
  struct Case {
    std::vector<int> faces;
    std::size_t open;
    double volume;
  };
  for (const Case& c : {Case{{0, 1, 2, 3, 4, 5}, 0, 1.0}, Case{{0, 2, 3, 4, 5}, 4, 2.0 / 3}, Case{{0, 1, 1, 2, 3, 4, 5}, 4, 4.0 / 3}, Case{{2}, 4, 0.0}}) {
    for (const bool in_mesh : {false, true}) {
      auto s = surface(c.faces, in_mesh);
      if (in_mesh) post::measure_quality(s, {0, 0, 0}, weld);
      else post::measure_quality(s, {0, 0, 0});
      EXPECT_EQ(s.open_edges, c.open) << c.faces.size() << " faces, in_mesh " << in_mesh;
      EXPECT_NEAR(s.enclosed_volume, c.volume, 1e-15) << c.faces.size() << " faces, in_mesh " << in_mesh;
    }
  }
}

TEST(Post, PositionTableNumbersDistinctPositionsInTheOrderFirstSeen) {
  PositionTable table(4);  // grows many times
  std::map<Vec3, std::uint32_t> want;
  std::uint64_t state = 12345;
  auto next = [&] { return (state = state * 6364136223846793005ull + 1442695040888963407ull) >> 40; };
  for (int i = 0; i < 100000; ++i) {
    const Vec3 p{double(next() % 50), double(next() % 50) * 0.1, double(next() % 20) - 10.0};
    const std::uint32_t id = table.insert(p);
    EXPECT_EQ(want.try_emplace(p, std::uint32_t(want.size())).first->second, id) << i;
  }
  EXPECT_EQ(table.size(), want.size());
  for (const auto& [p, id] : want) EXPECT_EQ(table.find(p), id);
  EXPECT_EQ(table.find({0.5, 0.25, 100}), PositionTable::kNone);
  EXPECT_EQ(table.insert({-0.0, 0.0, -0.0}), table.insert({0.0, -0.0, 0.0})) << "-0.0 and 0.0 are one position";
}

TEST(Post, SequenceFillsAtConstantVolumeRate) {
  const auto m = mesh_to_ccm(uv_sphere({0, 0, 0}, 1.0, 16, 32), 20000, "sequence");
  const auto steps = post::sequence_fill(m.ccm, 2, 4);
  ASSERT_EQ(steps.size(), 4u);
  const double total = post::LevelFiller(m.ccm, 2).open_volume();
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(steps[k].fluid_volume, total * (k + 1) / 4, 1e-9 * total);
  EXPECT_LT(steps[0].level, steps[1].level);
}

TEST(Post, FillFilesRoundTripAndWrongSizesAreErrors) {
  const auto m = mesh_to_ccm(uv_sphere({0, 0, 0}, 1.0, 16, 32), 8000, "io");
  const auto steps = post::sequence_fill(m.ccm, 2, 2);
  post::write_fill((m.dir / "fill").string(), m.ccm, 2, steps);
  const auto back = post::read_fill((m.dir / "fill" / "fill_0001.raw").string(), m.ccm.grid, "");
  EXPECT_EQ(back, steps[0].fill);
  const auto other = grid_from({0, 0, 0}, {1, 1, 1}, {3, 3, 3});
  EXPECT_THROW(post::read_fill((m.dir / "fill" / "fill_0001.raw").string(), other, ""), Error);
}

}  // namespace
}  // namespace cutcell::test
