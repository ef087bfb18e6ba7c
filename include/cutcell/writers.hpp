#pragma once
// Output files of `cutcell mesh` (formats documented in README.md "Output files"). All files are
// written to temporary names first and renamed only when every one of them is complete, so a
// failed run never replaces an earlier good file with a partial one.
#include <cutcell/mesher.hpp>

#include <string>

namespace cutcell::io {

struct OutputOptions {
  std::string dir;
  int precision = 6;  // digits after the decimal point in cells.txt
  double total_seconds = 0;
  int threads = 0;  // files written side by side (0: all cores)
  ThreadPool* pool = nullptr;  // the command's, not owned; none: the call starts its own
  // Which files to write (--format); summary.json is always written.
  bool cells_txt = true, grid_vti = true, surface_vtp = true, mesh_ccm = true;
};

// One line per cell that holds a cut-cell record, fractions summed over the bodies in it.
struct CellFractions {
  CellId cell;
  double vf;
  std::array<double, 6> af;
};
std::vector<CellFractions> merged_fractions(const MeshResult& result);

void write_outputs(const MeshResult& result, const OutputOptions& options);

}  // namespace cutcell::io
