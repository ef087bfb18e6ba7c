#pragma once
// The uniform Cartesian grid: origin, spacing, dims and the plane tables every stage reads.
#include <cutcell/notation.hpp>

#include <optional>
#include <vector>

namespace cutcell {

struct Grid {
  Vec3 origin{};
  Vec3 spacing{};
  std::array<std::int64_t, 3> dims{};
  // plane[a][i] = origin[a] + i*spacing[a], i = 0..dims[a]; computed once so that every stage
  // agrees on where a plane is.
  std::array<std::vector<double>, 3> plane;

  std::int64_t cell_count() const { return dims[0] * dims[1] * dims[2]; }
  CellId cell_id(std::int64_t i, std::int64_t j, std::int64_t k) const { return i + dims[0] * (j + dims[1] * k); }
  std::array<std::int64_t, 3> cell_index(CellId id) const {
    return {id % dims[0], (id / dims[0]) % dims[1], id / (dims[0] * dims[1])};
  }
  double cell_volume() const { return spacing[0] * spacing[1] * spacing[2]; }
  // The cell's own size from the plane table (equal to spacing unless planes were rounded).
  double width(int a, std::int64_t i) const { return plane[a][i + 1] - plane[a][i]; }
  double cell_volume(const std::array<std::int64_t, 3>& idx) const { return width(0, idx[0]) * width(1, idx[1]) * width(2, idx[2]); }
  // 1 / spacing, for cell_of's guesses (grid_from sets it; zero would leave every guess at the first
  // plane, right but slow).
  Vec3 inverse_spacing{};
  // Largest i with plane[a][i] <= x (the perturbation puts a point on a plane on its + side);
  // -1 below the grid, dims[a] at or above its last plane. A guess from the spacing, corrected
  // against the plane table, which is what decides (a binary search was 4% of a run; the guess by
  // a division was 14% of the candidate scan, so it multiplies: its last bit does not matter). The
  // conversion truncates, which is floor for the guesses it takes (>= 0): std::floor without
  // SSE4.1 (x86-64's baseline) is a dozen instructions, a fifth of the candidate scan.
  std::int64_t cell_of(int a, double x) const {
    const auto& p = plane[a];
    const auto last = std::int64_t(p.size()) - 1;
    const double guess = (x - origin[a]) * inverse_spacing[a];
    std::int64_t i = guess >= double(last) ? last : guess >= 0 ? std::int64_t(guess) : -1;  // NaN: -1
    while (i < last && p[std::size_t(i + 1)] <= x) ++i;
    while (i >= 0 && p[std::size_t(i)] > x) --i;
    return i;
  }
  // The first plane index with plane > x, and the first with plane >= x (the nodes of the lines a
  // triangle may pierce), from cell_of: binary searches of the table took a third of the line walk.
  std::int64_t first_plane_above(int a, double x) const { return cell_of(a, x) + 1; }
  std::int64_t first_plane_at_or_above(int a, double x) const {
    const std::int64_t i = cell_of(a, x);
    return i >= 0 && plane[a][std::size_t(i)] == x ? i : i + 1;
  }
  // Node lines along axis d are indexed by their nodes on the other two axes d+1, d+2.
  std::int64_t line_count(int d) const { return (dims[next_axis(d)] + 1) * (dims[next_axis(next_axis(d))] + 1); }
  std::int64_t line_id(int d, std::int64_t n1, std::int64_t n2) const { return n1 + (dims[next_axis(d)] + 1) * n2; }
};

struct GridRequest {
  std::optional<std::int64_t> cells;  // --cells N: cubic cells, about N of them
  std::optional<double> dx;           // --dx H: cubic cells of size H
  std::optional<Vec3> origin;         // --origin X,Y,Z (with --dx)
  std::optional<std::array<std::int64_t, 3>> dims;  // --dims NX,NY,NZ (with --dx)
};

// Builds the grid around the model's bounding box [lo, hi] as DESIGN.md says: with --cells the box
// is padded by at least one cell on every side; an explicit grid must contain the model.
Grid make_grid(const GridRequest& request, const Vec3& lo, const Vec3& hi);
Grid grid_from(const Vec3& origin, const Vec3& spacing, const std::array<std::int64_t, 3>& dims);

}  // namespace cutcell
