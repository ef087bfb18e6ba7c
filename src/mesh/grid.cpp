#include <cutcell/error.hpp>
#include <cutcell/grid.hpp>

#include <algorithm>
#include <sstream>

namespace cutcell {
namespace {

// Cells along one axis, computed in double and capped before the conversion: a tiny --dx would
// otherwise overflow the integer (the cap is far above any grid the 2^31-cell limit allows).
std::int64_t axis_count(double n) { return n < 4e9 ? std::int64_t(n) : std::int64_t(4e9); }

std::int64_t padded_count(double length, double h) { return axis_count(std::ceil(length / h)) + 2; }

double padded_cells(const Vec3& size, double h) {
  double n = 1;
  for (double L : size) n *= double(padded_count(L, h));
  return n;
}

// Cubic spacing whose padded cell count is closest to `target` (the count is a decreasing step
// function of h, so bisect for the step that crosses the target and compare both sides of it).
double spacing_for_cell_count(const Vec3& size, std::int64_t target) {
  double lo = 0, hi = std::max({size[0], size[1], size[2]}) * 2;  // at hi: 3 cells an axis at most
  if (padded_cells(size, hi) > double(target)) return hi;
  lo = hi;
  while (padded_cells(size, lo) <= double(target)) lo /= 2;
  for (int it = 0; it < 200; ++it) {  // invariant: count(lo) > target >= count(hi)
    double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    (padded_cells(size, mid) > double(target) ? lo : hi) = mid;
  }
  return std::abs(padded_cells(size, lo) - double(target)) < std::abs(padded_cells(size, hi) - double(target)) ? lo : hi;
}

// A spacing with 20 significant bits and an origin on multiples of its last bit make every
// plane o + i*h exact, so all cells of a --cells grid have exactly the same size.
double dyadic_spacing(double h) {
  const double unit = std::exp2(std::floor(std::log2(h)) - 19);
  return std::round(h / unit) * unit;
}

double snap_to_spacing(double x, double h) {
  const double unit = std::exp2(std::floor(std::log2(h)) - 19);
  return std::round(x / unit) * unit;
}

std::string describe(const Vec3& v) {
  std::ostringstream s;
  s.precision(10);
  s << v[0] << "," << v[1] << "," << v[2];
  return s.str();
}

}  // namespace

Grid grid_from(const Vec3& origin, const Vec3& spacing, const std::array<std::int64_t, 3>& dims) {
  Grid g;
  g.origin = origin;
  g.spacing = spacing;
  g.dims = dims;
  for (int a = 0; a < 3; ++a) {
    g.inverse_spacing[a] = spacing[a] > 0 ? 1 / spacing[a] : 0;
    g.plane[a].resize(dims[a] + 1);
    for (std::int64_t i = 0; i <= dims[a]; ++i) g.plane[a][i] = origin[a] + double(i) * spacing[a];
  }
  return g;
}

Grid make_grid(const GridRequest& req, const Vec3& lo, const Vec3& hi) {
  const Vec3 size = hi - lo;
  if (req.cells && req.dx) fail(ErrorKind::Usage, "give either --cells or --dx, not both");
  if (!req.cells && !req.dx) fail(ErrorKind::Usage, "give the grid size: --cells N or --dx H");
  if ((req.origin || req.dims) && !req.dx) fail(ErrorKind::Usage, "--origin and --dims go with --dx");
  double h = 0;
  if (req.cells) {
    if (*req.cells < 27) fail(ErrorKind::Usage, "--cells must be at least 27 (3 x 3 x 3 with padding), got " + std::to_string(*req.cells));
    h = dyadic_spacing(spacing_for_cell_count(size, *req.cells));
  } else {
    h = *req.dx;
    if (!(h > 0) || !std::isfinite(h)) fail(ErrorKind::Usage, "--dx must be a positive number");
  }
  std::array<std::int64_t, 3> dims{};
  Vec3 origin{};
  for (int a = 0; a < 3; ++a) {
    if (req.dims) {
      dims[a] = (*req.dims)[a];
      if (dims[a] < 1) fail(ErrorKind::Usage, "--dims must be positive integers");
    } else if (req.origin) {
      if (!((*req.origin)[a] <= lo[a])) fail(ErrorKind::Usage, "--origin " + describe(*req.origin) + " is above the model's lower corner " + describe(lo));
      dims[a] = axis_count(std::floor((hi[a] - (*req.origin)[a]) / h)) + 2;
    } else {
      dims[a] = padded_count(size[a], h);
    }
    origin[a] = req.origin ? (*req.origin)[a] : snap_to_spacing(0.5 * (lo[a] + hi[a]) - 0.5 * double(dims[a]) * h, h);
  }
  // Cell ids are packed with a triangle index into 64 bits in the scan conversion: 2^31 cells.
  if (double(dims[0]) * double(dims[1]) * double(dims[2]) >= 2147483648.0)
    fail(ErrorKind::Usage, "grid of " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" + std::to_string(dims[2]) +
                               " cells is too large (at most 2^31 cells); use a larger --dx or fewer --cells");
  Grid g = grid_from(origin, {h, h, h}, dims);
  // Centring rounds: where the padding came out a hair under one cell, add a cell.
  if (!req.dims && !req.origin)
    for (int a = 0; a < 3; ++a)
      while (!(g.plane[a][1] <= lo[a] && hi[a] < g.plane[a][dims[a] - 1])) {
        ++dims[a];
        origin[a] = snap_to_spacing(0.5 * (lo[a] + hi[a]) - 0.5 * double(dims[a]) * h, h);
        g = grid_from(origin, {h, h, h}, dims);
      }
  for (int a = 0; a < 3; ++a)
    if (!(g.plane[a].front() <= lo[a] && hi[a] < g.plane[a].back()))
      fail(ErrorKind::Usage, std::string("the grid does not contain the model along ") + "xyz"[a] + ": grid [" +
                                 std::to_string(g.plane[a].front()) + ", " + std::to_string(g.plane[a].back()) + "), model [" +
                                 std::to_string(lo[a]) + ", " + std::to_string(hi[a]) + "]; change --origin/--dims");
  return g;
}

}  // namespace cutcell
