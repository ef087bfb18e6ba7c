#pragma once
// The pre-processor as one call: read -> validate -> grid -> crossings -> scan -> clip ->
// fractions -> classify. Writing the files is separate (writers.hpp) so tests can check results
// in memory and a failed run never touches the output folder.
#include <cutcell/exact.hpp>
#include <cutcell/fractions.hpp>
#include <cutcell/geometry.hpp>
#include <cutcell/grid.hpp>
#include <cutcell/io.hpp>
#include <cutcell/threads.hpp>

#include <algorithm>
#include <functional>
#include <string>
#include <vector>

namespace cutcell {

enum class Verify { None, Exact, Nef };

// How the bodies are meshed (everything but the inputs).
struct MeshSettings {
  GridRequest grid;
  int threads = 0;             // 0: all cores; results are bit-identical for any count
  ThreadPool* pool = nullptr;  // the command's, not owned; none: the call starts its own
  bool union_bodies = true;    // false: --no-union, each body meshed on its own
  bool exact_recompute = true; // recompute the cells the fast path flags on the exact path
  Verify verify = Verify::None;
  double tolerance = 1e-9;     // for --verify-exact
  // Where the files go and the bytes per cell of the dense ones (grid.vti 59, mesh.ccm 3): a grid
  // whose files cannot fit on that disk is refused before meshing, not after. Empty: no check.
  std::string output_dir;
  int file_bytes_per_cell = 0;
};

struct MeshOptions {
  std::vector<std::string> inputs;
  MeshSettings settings;
};

struct Reporter {
  std::function<void(const std::string&)> warning;   // always shown
  std::function<void(const std::string&)> progress;  // stage names, silenced by -q
};

// Outer is 0: a grid's cells start as zeros (outer, no body).
enum class CellType : std::uint8_t { Outer = 0, Cut = 1, Inner = 2 };

// The dense state of the grid, two bytes a cell: its type (bits 0-1) and its body id (bits 2-15),
// so 16,383 bodies at most. Kept apart (a byte and two), they took 3 GB of a 10^9-cell run's 5.1.
class CellStates {
 public:
  static constexpr std::uint16_t kMaxBody = (1u << 14) - 1;
  CellStates() = default;
  explicit CellStates(std::size_t cells) : bits_(cells) {}  // all outer, body 0
  std::size_t size() const { return bits_.size(); }
  CellType type(std::size_t c) const { return CellType(bits_[c] & 3u); }
  std::uint16_t body(std::size_t c) const { return std::uint16_t(bits_[c] >> 2); }
  void set(std::size_t c, CellType t, std::uint16_t body) { bits_[c] = packed(t, body); }
  void fill(std::size_t begin, std::size_t end, CellType t, std::uint16_t body) {
    std::fill(bits_.begin() + begin, bits_.begin() + end, packed(t, body));
  }

 private:
  static std::uint16_t packed(CellType t, std::uint16_t body) { return std::uint16_t(body << 2 | std::uint16_t(t)); }
  ZeroedArray<std::uint16_t> bits_;
};

struct StageTime {
  std::string stage;
  double seconds;
};

struct MeshResult {
  Grid grid;
  std::vector<Body> bodies;
  std::vector<geometry::BodyCheck> checks;
  geometry::UnionReport unions;
  std::vector<mesh::BodyCells> cells;  // per body, cut-cell records sorted by cell
  CellStates state;                    // per cell: type and body id (0 outside)
  std::int64_t cut = 0, inner = 0, outer = 0;
  std::uint64_t candidates = 0, body_faces = 0;
  double mesh_volume = 0;      // enclosed by the input surfaces
  double fraction_volume = 0;  // sum of volume fractions x cell volume
  double max_closure = 0;      // largest |sum A n + sum S| / h^2 over cut cells
  std::uint64_t exact_predicates = 0, filtered_predicates = 0;
  std::vector<StageTime> timings;
  int threads = 1;
  std::size_t flagged = 0, recomputed = 0;  // cells flagged by the fast path, recomputed exactly
  std::size_t exact_decision_cells = 0;      // cut cells whose topology needed exact predicates
  std::optional<exact::VerifyReport> verify;
  // The mesher works in a local frame, shifted by `frame` from the input coordinates (exactly:
  // see local_frame in mesher.cpp); grid and body coordinates above are local, writers add it back.
  Vec3 frame{0, 0, 0};
};

// Reads and validates the inputs (one body per file, or per solid block of an ASCII STL), on up to
// `threads` threads (0: all cores); warnings and errors as if read one after another.
std::vector<Body> read_bodies(const std::vector<std::string>& inputs, const Reporter& reporter, int threads = 1);
// Meshes bodies that are already read and validated.
// Bodies that intersect are unioned first unless settings.union_bodies is false.
MeshResult mesh_bodies(std::vector<Body> bodies, const MeshSettings& settings, const Reporter& reporter);
inline MeshResult mesh_bodies(std::vector<Body> bodies, const GridRequest& grid, const Reporter& reporter) {
  MeshSettings s;
  s.grid = grid;
  return mesh_bodies(std::move(bodies), s, reporter);
}
// Both, with the validation (topology, self-intersections, bodies disjoint).
MeshResult run_mesher(const MeshOptions& options, const Reporter& reporter);

}  // namespace cutcell
