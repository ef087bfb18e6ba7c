#include <cutcell/clip.hpp>
#include <cutcell/crossings.hpp>
#include <cutcell/error.hpp>
#include <cutcell/parallel.hpp>

#include "geometry/predicates.hpp"

#include <algorithm>

namespace cutcell::mesh {
namespace g = cutcell::geometry;
namespace {

struct RawCrossing {
  std::int64_t line;
  Crossing c;
};

// The edge of the line that holds the crossing, decided exactly: the node at plane m lies before
// the crossing iff the crossing is on the + side of the perturbed plane m.
std::int64_t crossing_interval(const Grid& grid, const TriangleView& t, int d, double B, double C, double guess) {
  const int u = next_axis(d), v = next_axis(u);
  const auto& plane = grid.plane[d];
  const std::int64_t last = std::int64_t(plane.size()) - 2;
  std::int64_t m = std::clamp<std::int64_t>(grid.cell_of(d, guess), 0, last);
  auto after = [&](std::int64_t node) {  // crossing is on the + side of plane `node`
    int a = u, b = v;
    double A = B, Bv = C;
    if (b < a) std::swap(a, b), std::swap(A, Bv);
    return g::line_point_side(*t.corner[0], *t.corner[1], *t.corner[2], t.normal_sign, a, A, b, Bv, plane[node]) > 0;
  };
  while (m > 0 && !after(m)) --m;
  while (m < last && after(m + 1)) ++m;
  return m;
}

void collect_axis(const Grid& grid, const Body& body, int d, std::size_t t_begin, std::size_t t_end, std::vector<RawCrossing>& out) {
  const int u = next_axis(d), v = next_axis(u);
  const auto& mesh = body.mesh;
  for (std::uint32_t ti = std::uint32_t(t_begin); ti < t_end; ++ti) {
    const TriangleView t = TriangleView::of(mesh, ti);
    double ulo = (*t.corner[0])[u], uhi = ulo, vlo = (*t.corner[0])[v], vhi = vlo;
    for (int c = 1; c < 3; ++c) {
      ulo = std::min(ulo, (*t.corner[c])[u]), uhi = std::max(uhi, (*t.corner[c])[u]);
      vlo = std::min(vlo, (*t.corner[c])[v]), vhi = std::max(vhi, (*t.corner[c])[v]);
    }
    // A perturbed line at B - e pierces only if lo < B <= hi on both axes (nodes at a coordinate
    // belong to the + side of the perturbation).
    const std::int64_t j0 = grid.first_plane_above(u, ulo), j1 = grid.first_plane_at_or_above(u, uhi);
    const std::int64_t k0 = grid.first_plane_above(v, vlo), k1 = grid.first_plane_at_or_above(v, vhi);
    for (std::int64_t k = k0; k <= k1 && k <= grid.dims[v]; ++k)
      for (std::int64_t j = j0; j <= j1 && j <= grid.dims[u]; ++j) {
        const double B = grid.plane[u][j], C = grid.plane[v][k];
        const int s = g::line_pierces_triangle(*t.corner[0], *t.corner[1], *t.corner[2], t.normal_sign, d, B, C);
        if (s == 0) continue;
        int a = u, b = v;
        double A = B, Bv = C;
        if (b < a) std::swap(a, b), std::swap(A, Bv);
        const double x = line_point_coordinate(t, a, A, b, Bv);
        const std::int64_t m = crossing_interval(grid, t, d, B, C, x);
        const double tc = std::clamp(x, grid.plane[d][m], grid.plane[d][m + 1]);
        // Normal component along d positive: moving +d leaves the solid.
        out.push_back({grid.line_id(d, j, k), Crossing{m, tc, std::int8_t(-s), 0, ti}});
      }
  }
}

LineCrossings build_axis(const Grid& grid, const Body& body, int d, Threads threads) {
  // Small chunks: a few large triangles pierced by many lines (a flat face across the lines) can
  // make one chunk several times the work of the others.
  const auto bounds = chunk_bounds(body.mesh.triangles.size(), 1024);
  std::vector<std::vector<RawCrossing>> parts(bounds.size() - 1);
  parallel_fill(parts, threads, [&](std::size_t c, std::vector<RawCrossing>& part) { collect_axis(grid, body, d, bounds[c], bounds[c + 1], part); });
  // Counting sort by line into CSR, then each line's few crossings by (interval, t).
  LineCrossings lc;
  lc.axis = d;
  lc.offset.assign(grid.line_count(d) + 1, 0);
  std::size_t total = 0;
  for (const auto& part : parts) {
    total += part.size();
    for (const auto& r : part) ++lc.offset[r.line + 1];
  }
  for (std::size_t l = 1; l < lc.offset.size(); ++l) lc.offset[l] += lc.offset[l - 1];
  lc.crossings.resize(total);
  {
    std::vector<std::int64_t> fill(lc.offset.begin(), lc.offset.end() - 1);
    for (const auto& part : parts)
      for (const auto& r : part) lc.crossings[fill[r.line]++] = r.c;
  }
  parts.clear();
  const auto line_bounds = chunk_bounds(lc.offset.size() - 1, 1 << 14);
  parallel_for(line_bounds.size() - 1, threads, [&](std::size_t c) {
    for (std::size_t l = line_bounds[c]; l < line_bounds[c + 1]; ++l)
      std::sort(lc.crossings.begin() + lc.offset[l], lc.crossings.begin() + lc.offset[l + 1], [](const Crossing& x, const Crossing& y) {
        return std::tie(x.interval, x.t, x.sign) < std::tie(y.interval, y.t, y.sign);
      });
  });
  // Walk each line: the inside state at every node must be 0 or 1, and the line ends outside.
  // Within one edge the order of crossings changes nothing (lengths are sums), so rounded t that
  // tie or cross at a degenerate spot cannot break the walk.
  for (std::int64_t l = 0; l + 1 < std::int64_t(lc.offset.size()); ++l) {
    int w = 0;
    for (std::int64_t c = lc.offset[l]; c < lc.offset[l + 1];) {
      std::int64_t e = c;
      int change = 0;
      for (; e < lc.offset[l + 1] && lc.crossings[e].interval == lc.crossings[c].interval; ++e) {
        lc.crossings[e].winding_before = std::int8_t(w);
        change += lc.crossings[e].sign;
      }
      w += change;
      if (w < 0 || w > 1) {
        const std::int64_t n1 = l % (grid.dims[next_axis(d)] + 1), n2 = l / (grid.dims[next_axis(d)] + 1);
        fail(ErrorKind::Geometry, body.source + ": shells of the body overlap or are nested with the same orientation "
                                  "(inside count " + std::to_string(w) + " on the grid line along " + std::string(1, "xyz"[d]) +
                                  " at nodes " + std::to_string(n1) + "," + std::to_string(n2) +
                                  "); a cavity must be oriented inward, overlapping parts must be separate bodies");
      }
      c = e;
    }
    if (w != 0) fail(ErrorKind::Internal, body.source + ": a grid line ends inside the solid; please report this model");
  }
  return lc;
}

}  // namespace

Crossings compute_crossings(const Grid& grid, const Body& body, Threads threads) {
  Crossings c;
  for (int d = 0; d < 3; ++d) c.lines[d] = build_axis(grid, body, d, threads);
  return c;
}

int Crossings::node_state(int d, std::int64_t line, std::int64_t node) const {
  const auto& lc = lines[d];
  auto b = lc.crossings.begin() + lc.offset[line], e = lc.crossings.begin() + lc.offset[line + 1];
  auto it = std::lower_bound(b, e, node, [](const Crossing& c, std::int64_t n) { return c.interval < n; });
  return it == e ? 0 : it->winding_before;
}

double Crossings::edge_length(const Grid& grid, int d, std::int64_t n1, std::int64_t n2, std::int64_t interval) const {
  const auto& lc = lines[d];
  const std::int64_t line = grid.line_id(d, n1, n2);
  auto b = lc.crossings.begin() + lc.offset[line], e = lc.crossings.begin() + lc.offset[line + 1];
  auto it = std::lower_bound(b, e, interval, [](const Crossing& c, std::int64_t n) { return c.interval < n; });
  const double lo = grid.plane[d][interval], h = grid.plane[d][interval + 1] - lo;
  if (it == e) return 0;
  double length = it->winding_before * h;
  for (; it != e && it->interval == interval; ++it) length += it->sign * (h - (it->t - lo));
  return length;
}

}  // namespace cutcell::mesh
