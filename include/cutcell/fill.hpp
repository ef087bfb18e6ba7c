#pragma once
// Fill fields without a solver (`cutcell fill`): fluid below a level, computed exactly from the
// cut-cell geometry, and hydrostatic bottom-up filling at a constant volume rate.
#include <cutcell/ccm.hpp>

#include <string>
#include <vector>

namespace cutcell::post {

struct FillStep {
  double level = 0;         // height of the free surface along the gravity axis
  double fluid_volume = 0;  // sum over cells of fluid fraction x open volume
  std::vector<float> fill;  // per cell: fraction of the cell's open volume holding fluid
};

class LevelFiller {
 public:
  LevelFiller(const io::CcmMesh& mesh, int axis);
  // Fluid below `level` (exact: divergence theorem over the body faces clipped at the level).
  FillStep at_level(double level) const;
  // Level whose fluid volume is `volume` (bisection inside the one slab of cells that holds it).
  double level_for_volume(double volume) const;
  double open_volume() const { return total_; }

 private:
  double cell_volume_below(CellId c, double level) const;
  double slab_volume_below(std::int64_t slab, double level) const;
  const io::CcmMesh& mesh_;
  int axis_;
  std::vector<double> open_;             // open volume per cell
  std::vector<std::int32_t> record_of_;  // first record of the cell, or -1
  std::vector<double> cumulative_;       // open volume below each plane of the axis
  double total_ = 0;
};

// Steps k = 1..n with fluid volume k/n of the open volume.
std::vector<FillStep> sequence_fill(const io::CcmMesh& mesh, int axis, int steps);

// DIR/fill_NNNN.raw (float32, i fastest, numbered from 0001) and DIR/fill.json.
void write_fill(const std::string& dir, const io::CcmMesh& mesh, int axis, const std::vector<FillStep>& steps);

// A fill field read back: raw float32/float64 (by size), a .vti cell array, or text rows "i j k value".
std::vector<float> read_fill(const std::string& path, const Grid& grid, const std::string& vti_array);

}  // namespace cutcell::post
