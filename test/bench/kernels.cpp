// Google Benchmark for the hot kernels: clipping one triangle by one cell, the scan conversion of
// one body, the line walk, actual shape mapping of one step, the self-intersection test and the topology check. Figures are for comparison
// between runs on the same machine (scripts/bench prints ratios, not absolute claims).
#include <cutcell/asm.hpp>
#include <cutcell/candidates.hpp>
#include <cutcell/clip.hpp>
#include <cutcell/fill.hpp>
#include <cutcell/geometry.hpp>
#include <cutcell/mesher.hpp>
#include <cutcell/writers.hpp>

#include <benchmark/benchmark.h>
#include <malloc.h>

#include <algorithm>
#include <filesystem>

namespace {
using namespace cutcell;

Body reference_body(const std::string& file) {
  Reporter quiet{[](const std::string&) {}, nullptr};
  auto bodies = read_bodies({std::string(CUTCELL_SOURCE_DIR) + "/reference_models/" + file}, quiet);
  mesh::prepare_normal_signs(bodies[0].mesh, 1);
  return bodies[0];
}

const Body& pulley() {
  static const Body body = reference_body("casting_pulley.stl");
  return body;
}

Grid grid_for(const Body& b, std::int64_t cells) {
  const auto [lo, hi] = geometry::vertex_bounds(b.mesh);
  GridRequest r;
  r.cells = cells;
  return make_grid(r, lo, hi);
}

void BM_ClipTriangleByCell(benchmark::State& state) {
  const Body& b = pulley();
  const Grid g = grid_for(b, 3496500);
  const auto cand = mesh::find_candidates(g, b.mesh, 1);
  mesh::ClippedPolygon poly, scratch;
  std::size_t k = 0;
  for (auto _ : state) {
    const auto& c = cand[k++ % cand.size()];
    benchmark::DoNotOptimize(mesh::clip_triangle_to_cell(g, mesh::TriangleView::of(b.mesh, c.triangle), g.cell_index(c.cell), poly, scratch));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ClipTriangleByCell);

void BM_ScanConversion(benchmark::State& state) {
  const Body& b = pulley();
  const Grid g = grid_for(b, state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(mesh::find_candidates(g, b.mesh, 1).size());
  state.SetItemsProcessed(state.iterations() * b.mesh.triangles.size());
}
BENCHMARK(BM_ScanConversion)->Arg(129500)->Arg(3496500)->Unit(benchmark::kMillisecond);

void BM_LineCrossings(benchmark::State& state) {
  const Body& b = pulley();
  const Grid g = grid_for(b, state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(mesh::compute_crossings(g, b, 1).lines[0].crossings.size());
}
BENCHMARK(BM_LineCrossings)->Arg(129500)->Arg(3496500)->Unit(benchmark::kMillisecond);

void BM_ShapeMappingStep(benchmark::State& state) {
  static std::map<std::int64_t, io::CcmMesh> meshes;
  auto& m = meshes[state.range(0)];
  if (m.records.empty()) {
    Reporter quiet{[](const std::string&) {}, nullptr};
    MeshSettings s;
    s.grid.cells = state.range(0);
    const auto r = mesh_bodies({pulley()}, s, quiet);
    const auto dir = std::filesystem::temp_directory_path() / ("cutcell-bench-" + std::to_string(state.range(0)));
    io::write_outputs(r, {dir.string(), 6, 0});
    m = io::read_ccm((dir / "mesh.ccm").string());
  }
  // As `cutcell asm` does (src/cli/large_pages.cpp): freed blocks stay in the heap for the next
  // step. Without it every step faulted in fresh pages, which after a run that wrote gigabytes of
  // files (the page cache full) took 189-274 ms a step at 3.5 million cells instead of 51-53.
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);
  ::mallopt(M_TRIM_THRESHOLD, 1 << 30);
  const auto fill = post::LevelFiller(m, 2).at_level(0.0).fill;
  post::AsmOptions options;
  options.check_containment = false;
  const post::ShapeMapper mapper(m, options);
  for (auto _ : state) benchmark::DoNotOptimize(mapper.map(fill).polygons.size());
}
BENCHMARK(BM_ShapeMappingStep)->Arg(129500)->Arg(3496500)->Unit(benchmark::kMillisecond);

// The validation's pair tests on one thread: the pulley (49,920 triangles), and the casting set's
// sprue, whose two caps are fans of 800 triangles around a centre (every pair of a fan's boxes
// overlaps there).
void BM_SelfIntersections(benchmark::State& state, const char* file) {
  const Body b = reference_body(file);
  for (auto _ : state) benchmark::DoNotOptimize(geometry::self_intersections(b.mesh, nullptr, 1, 1).size());
  state.SetItemsProcessed(state.iterations() * b.mesh.triangles.size());
}
BENCHMARK_CAPTURE(BM_SelfIntersections, pulley, "casting_pulley.stl")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SelfIntersections, sprue, "casting/sprue.stl")->Unit(benchmark::kMillisecond);

// The topology check (edges, orientation, the exact volume) of one body, on a fresh copy each time.
void BM_TopologyCheck(benchmark::State& state, const char* file) {
  const Body b = reference_body(file);
  for (auto _ : state) {
    state.PauseTiming();
    Body copy = b;
    state.ResumeTiming();
    benchmark::DoNotOptimize(geometry::check_topology(copy, {}).volume);
  }
  state.SetItemsProcessed(state.iterations() * b.mesh.triangles.size());
}
BENCHMARK_CAPTURE(BM_TopologyCheck, pulley, "casting_pulley.stl")->Unit(benchmark::kMillisecond);

// The union of the casting set's 14 bodies (checked once before), on one thread, on a fresh copy
// each time: the meets, the corefinement and the rounding.
void BM_CastingUnion(benchmark::State& state) {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(std::string(CUTCELL_SOURCE_DIR) + "/reference_models/casting")) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  Reporter quiet{[](const std::string&) {}, nullptr};
  auto bodies = read_bodies(files, quiet);
  for (auto& b : bodies) geometry::check_topology(b, {});
  for (auto _ : state) {
    state.PauseTiming();
    auto copy = bodies;
    state.ResumeTiming();
    benchmark::DoNotOptimize(geometry::union_intersecting_bodies(copy, {}, 1).groups.size());
  }
}
BENCHMARK(BM_CastingUnion)->Unit(benchmark::kMillisecond);

}  // namespace

// The CLI's heap policy (src/cli/large_pages.cpp): freed blocks stay for reuse. Without it every
// iteration's large blocks were fresh pages from the kernel, whose first touch on the virtual
// machines this runs on costs up to 1.5 ms a MB: the self-intersection kernel measured 25-46 ms
// for the same work, as the host's state went.
int main(int argc, char** argv) {
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);
  ::mallopt(M_TRIM_THRESHOLD, 1 << 30);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
