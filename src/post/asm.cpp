#include <cutcell/asm.hpp>
#include <cutcell/error.hpp>
#include <cutcell/parallel.hpp>

#include "io/atomic_file.hpp"
#include "io/sink.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <stdexcept>

namespace cutcell::post {
namespace {

using Poly = std::vector<Vec3>;

struct Plane {
  Vec3 n;  // not normalised
  double d;
  double at(const Vec3& p) const { return dot(n, p) - d; }
};

Vec3 vector_area(const Poly& p) {
  Vec3 s{0, 0, 0};
  for (std::size_t k = 1; k + 1 < p.size(); ++k) s = s + 0.5 * cross(p[k] - p[0], p[k + 1] - p[0]);
  return s;
}

Vec3 centroid(const Poly& p) {
  Vec3 c{0, 0, 0};
  for (const auto& q : p) c = c + q;
  return (1.0 / double(p.size())) * c;
}

Plane plane_of(const Poly& p) {
  const Vec3 n = vector_area(p);
  return {n, dot(n, p[0])};
}

// Keeps the part of a convex polygon with plane.at(p) <= 0.
void clip(const Poly& in, const Plane& plane, Poly& out) {
  out.clear();
  for (std::size_t k = 0; k < in.size(); ++k) {
    const Vec3& p = in[k];
    const Vec3& q = in[k + 1 == in.size() ? 0 : k + 1];
    const double dp = plane.at(p), dq = plane.at(q);
    if (dp <= 0) out.push_back(p);
    if ((dp <= 0) != (dq <= 0)) out.push_back(p + (dp / (dp - dq)) * (q - p));
  }
  if (out.size() < 3) out.clear();
}

// The interval a convex polygon covers on the line of direction `dir` where it meets `plane`.
bool interval_on_line(const Poly& p, const Plane& plane, const Vec3& dir, double& lo, double& hi) {
  lo = INFINITY, hi = -INFINITY;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const Vec3& a = p[k];
    const Vec3& b = p[(k + 1) % p.size()];
    const double da = plane.at(a), db = plane.at(b);
    if (da == 0) lo = std::min(lo, dot(dir, a)), hi = std::max(hi, dot(dir, a));
    if (db == 0) lo = std::min(lo, dot(dir, b)), hi = std::max(hi, dot(dir, b));
    if ((da < 0 && db > 0) || (da > 0 && db < 0)) {
      const double t = dot(dir, a + (da / (da - db)) * (b - a));
      lo = std::min(lo, t), hi = std::max(hi, t);
    }
  }
  return lo <= hi;
}

// Möller's interval test for two convex polygons: each crosses the other's plane and the two
// crossing segments overlap on the planes' common line.
bool polygons_intersect(const Poly& a, const Plane& pa, const Poly& b, const Plane& pb) {
  // Touching counts: a free surface lying exactly in the plane where a body face ends (a cell
  // face) must still be clipped by it.
  auto straddles = [](const Poly& p, const Plane& pl) {
    bool neg = false, pos = false, zero = false;
    for (const auto& q : p) {
      const double d = pl.at(q);
      neg |= d < 0, pos |= d > 0, zero |= d == 0;
    }
    return (neg && pos) || (zero && (neg || pos));
  };
  if (!straddles(a, pb) || !straddles(b, pa)) return false;
  const Vec3 dir = cross(pa.n, pb.n);
  if (dot(dir, dir) == 0) return false;
  double alo, ahi, blo, bhi;
  if (!interval_on_line(a, pb, dir, alo, ahi) || !interval_on_line(b, pa, dir, blo, bhi)) return false;
  return alo <= bhi && blo <= ahi;
}

double distance_to_polygon(const Vec3& p, const Poly& poly, const Plane& plane) {
  const double len = norm(plane.n);
  const Vec3 u = (1.0 / len) * plane.n;
  const double h = plane.at(p) / len;
  const Vec3 q = p - h * u;
  bool inside = true;
  double edge = INFINITY;
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const Vec3& a = poly[k];
    const Vec3& b = poly[(k + 1) % poly.size()];
    if (dot(cross(b - a, q - a), u) < 0) inside = false;
    const Vec3 ab = b - a;
    const double t = std::clamp(dot(p - a, ab) / std::max(dot(ab, ab), 1e-300), 0.0, 1.0);
    edge = std::min(edge, norm(p - (a + t * ab)));
  }
  return inside ? std::abs(h) : edge;
}

// The Kuhn decomposition of a cube into six tetrahedra around the diagonal 0-7 (corner bits
// x=1, y=2, z=4): neighbouring cubes split their common face along the same diagonal, so the
// surface has no cracks and no ambiguous cases.
constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 3, 2, 7}, {0, 2, 6, 7}, {0, 6, 4, 7}, {0, 4, 5, 7}, {0, 5, 1, 7}};

// A polygon's bounding box. Two polygons whose boxes are apart by more than a margin far above
// the round-off of polygons_intersect() cannot meet, and 86% of a cut cell's (free-surface
// triangle, body face) pairs are such (casting set, 129,500 cells): their plane tests are skipped.
struct Box {
  Vec3 lo, hi;
  static Box of(const Poly& p) {
    Box b{p.front(), p.front()};
    for (const auto& q : p)
      for (int a = 0; a < 3; ++a) b.lo[a] = std::min(b.lo[a], q[a]), b.hi[a] = std::max(b.hi[a], q[a]);
    return b;
  }
  bool apart(const Box& o, double margin) const {
    for (int a = 0; a < 3; ++a)
      if (hi[a] + margin < o.lo[a] || o.hi[a] + margin < lo[a]) return true;
    return false;
  }
};

struct CellSurface {
  std::vector<Poly> free;  // free-surface triangles of the cell, oriented from fluid to gas
};

}  // namespace

ShapeMapper::ShapeMapper(const io::CcmMesh& mesh, AsmOptions options) : mesh_(mesh), options_(options) {
  open_ = mesh.open_fraction();
  const Grid& g = mesh.grid;
  layer_start_.assign(std::size_t(g.dims[2]) + 1, 0);
  for (CellId c = 0; c < g.cell_count(); ++c)
    if (open_[c] > 0) open_cells_.push_back(c);
  for (std::int64_t k = 0, e = 0; k <= g.dims[2]; ++k) {
    const CellId layer_end = g.cell_id(0, 0, k);
    while (e < std::int64_t(open_cells_.size()) && open_cells_[e] < layer_end) ++e;
    layer_start_[k] = std::size_t(e);
  }
  faces_of_.assign(mesh.grid.cell_count(), -1);
  for (const auto& r : mesh.records) {
    if (r.face_count == 0) continue;
    if (faces_of_[r.cell] < 0) {
      faces_of_[r.cell] = std::int32_t(cell_faces_.size());
      cell_faces_.push_back({std::uint32_t(faces_.size()), 0});
    }
    auto& cf = cell_faces_[faces_of_[r.cell]];
    for (std::uint32_t f = 0; f < r.face_count; ++f) {
      const auto& face = mesh.faces[r.first_face + f];
      if (norm(face.vector_area) == 0) continue;
      faces_.push_back(std::uint32_t(r.first_face + f));
      ++cf.count;
      Vec3 c{0, 0, 0};
      for (std::uint32_t k = 0; k < face.point_count; ++k) c = c + mesh.points[face.first_point + k];
      face_centroid_.push_back((1.0 / face.point_count) * c);
    }
  }
}

void ShapeMapper::node_field(const std::vector<float>& fill, std::vector<float>& nodes) const {
  const Grid& g = mesh_.grid;
  const std::int64_t nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  const std::size_t layer = std::size_t((nx + 1) * (ny + 1));
  nodes.assign(layer * std::size_t(nz + 1), 0.0f);
  std::vector<float> weights(nodes.size(), 0.0f);
  const bool by_volume = options_.average == NodeAverage::Volume;
  // Only cells of the part speak for a node. Each node layer k takes the part's cells of layers
  // k - 1 and k in id order, so every node adds its up to eight cells in the same order for any
  // thread count; only the part's cells are visited.
  parallel_for(std::size_t(nz + 1), threads_from(options_.threads, options_.pool), [&](std::size_t k) {
    float* sum = nodes.data() + k * layer;
    float* weight = weights.data() + k * layer;
    for (std::size_t cl = k > 0 ? k - 1 : 0; cl <= std::min(k, std::size_t(nz - 1)); ++cl)
      for (std::size_t e = layer_start_[cl]; e < layer_start_[cl + 1]; ++e) {
        const CellId c = open_cells_[e];
        const std::int64_t i = c % nx, j = (c / nx) % ny;
        const float w = by_volume ? float(open_[c]) : 1.0f;
        const float v = w * fill[c];
        for (std::int64_t dj = 0; dj < 2; ++dj)
          for (std::int64_t di = 0; di < 2; ++di) {
            const std::size_t n = std::size_t(i + di + (nx + 1) * (j + dj));
            sum[n] += v;
            weight[n] += w;
          }
      }
    for (std::size_t n = 0; n < layer; ++n) sum[n] = weight[n] > 0 ? sum[n] / weight[n] : 0.0f;
  });
}

AsmSurface ShapeMapper::map(const std::vector<float>& fill) const {
  const auto t0 = std::chrono::steady_clock::now();
  const Grid& g = mesh_.grid;
  if (std::int64_t(fill.size()) != g.cell_count()) fail(ErrorKind::BadInput, "fill field size does not match the mesh");
  std::vector<float> nodes;
  node_field(fill, nodes);
  const std::int64_t nx = g.dims[0], ny = g.dims[1];
  const float iso = float(options_.iso);
  const double h_min = std::min({g.spacing[0], g.spacing[1], g.spacing[2]});
  const double box_margin = 1e-9 * h_min;
  auto node_id = [&](std::int64_t i, std::int64_t j, std::int64_t k) { return i + (nx + 1) * (j + (ny + 1) * k); };
  // The part's cells in chunks, each chunk with its own output, merged in chunk order: the
  // surface is the same for any number of threads. Small chunks: the free surface lives in a few
  // layers of cells, so big chunks would leave one thread with all the work.
  const auto bounds = chunk_bounds(open_cells_.size(), 256);
  std::vector<AsmSurface> parts(bounds.size() - 1);
  parallel_fill(parts, threads_from(options_.threads, options_.pool), [&](std::size_t chunk, AsmSurface& out) {
  auto emit = [&](const Poly& p, SurfacePart part) {
    out.polygons.push_back({part, std::uint32_t(out.points.size()), std::uint32_t(p.size())});
    out.points.insert(out.points.end(), p.begin(), p.end());
  };
  // Buffers reused from cell to cell: allocation was a large part of a step's time.
  Poly tmp, tmp2;
  std::vector<Poly> faces;
  std::vector<Plane> face_planes, free_planes;
  std::vector<Box> face_boxes, free_boxes;
  std::vector<double> face_distance;
  CellSurface cs;
  for (std::size_t e = bounds[chunk]; e < bounds[chunk + 1]; ++e) {
    const CellId c = open_cells_[e];
    const auto idx = g.cell_index(c);
    std::int64_t nid[8];
    float val[8];
    int fluid = 0;
    for (int corner = 0; corner < 8; ++corner) {
      nid[corner] = node_id(idx[0] + (corner & 1), idx[1] + (corner >> 1 & 1), idx[2] + (corner >> 2 & 1));
      val[corner] = nodes[nid[corner]];
      fluid += val[corner] >= iso;
    }
    const std::int32_t fi = faces_of_[c];
    if (fluid == 0 && fill[c] <= 0) continue;
    auto node_pos = [&](int corner) {
      return Vec3{g.plane[0][idx[0] + (corner & 1)], g.plane[1][idx[1] + (corner >> 1 & 1)], g.plane[2][idx[2] + (corner >> 2 & 1)]};
    };
    // (node field) -> (free-surface triangles of this cell), marching tetrahedra
    std::size_t free_count = 0;
    if (fluid > 0 && fluid < 8) {
      for (const auto& tet : kTets) {
        int in[4], nin = 0, outv[4], nout = 0;
        for (int v : tet) (val[v] >= iso ? in[nin++] : outv[nout++]) = v;
        if (nin == 0 || nout == 0) continue;
        auto edge = [&](int a, int b) {
          // Canonical order (lower node id first) gives neighbours bit-identical points.
          if (nid[b] < nid[a]) std::swap(a, b);
          const double t = (double(iso) - val[a]) / (double(val[b]) - val[a]);
          const Vec3 pa = node_pos(a), pb = node_pos(b);
          return pa + t * (pb - pa);
        };
        Vec3 fluid_c{0, 0, 0}, gas_c{0, 0, 0};
        for (int k = 0; k < nin; ++k) fluid_c = fluid_c + node_pos(in[k]);
        for (int k = 0; k < nout; ++k) gas_c = gas_c + node_pos(outv[k]);
        const Vec3 toward_gas = (1.0 / nout) * gas_c - (1.0 / nin) * fluid_c;
        auto add = [&](Vec3 a, Vec3 b, Vec3 d) {
          const double orient = dot(cross(b - a, d - a), toward_gas);
          if (orient == 0) return;  // zero area (iso value exactly at nodes): nothing to draw
          if (orient < 0) std::swap(b, d);
          if (free_count == cs.free.size()) cs.free.emplace_back();
          cs.free[free_count++].assign({a, b, d});
        };
        if (nin == 1) add(edge(in[0], outv[0]), edge(in[0], outv[1]), edge(in[0], outv[2]));
        else if (nout == 1) add(edge(outv[0], in[0]), edge(outv[0], in[1]), edge(outv[0], in[2]));
        else {
          const Vec3 p0 = edge(in[0], outv[0]), p1 = edge(in[1], outv[0]), p2 = edge(in[1], outv[1]), p3 = edge(in[0], outv[1]);
          add(p0, p1, p2);
          add(p0, p2, p3);
        }
      }
    }
    if (fi < 0) {
      // A plain voxel: its free surface as it is.
      for (std::size_t t = 0; t < free_count; ++t) emit(cs.free[t], SurfacePart::FreeSurface);
      continue;
    }
    const auto& cf = cell_faces_[fi];
    auto fluid_at = [&](const Vec3& p) {
      double t[3];
      for (int a = 0; a < 3; ++a) t[a] = (p[a] - g.plane[a][idx[a]]) / g.spacing[a];
      double v = 0;
      for (int corner = 0; corner < 8; ++corner) {
        double w = 1;
        for (int a = 0; a < 3; ++a) w *= (corner >> a & 1) ? t[a] : 1 - t[a];
        v += w * val[corner];
      }
      return v >= iso;
    };
    if (free_count == 0) {
      // No free surface in the cell: its body faces are wet or dry whole. A face's centroid lies in
      // the cell, where the node field is a convex combination of the corner values: when all of
      // them are clear of the iso value (by far more than the interpolation's round-off), so is
      // every centroid, and the interpolation (a third of a step's time) is skipped.
      const auto [low, high] = std::minmax_element(val, val + 8);
      const double clear = 1e-9 * std::max(1.0, std::abs(double(iso)));
      if (double(*high) < double(iso) - clear) continue;
      const bool all_wet = double(*low) > double(iso) + clear;
      for (std::uint32_t f = 0; f < cf.count; ++f) {
        if (!all_wet && !fluid_at(face_centroid_[cf.first + f])) continue;
        const auto& face = mesh_.faces[faces_[cf.first + f]];
        if (mesh_.points.size() < (std::uint64_t(1) << 32)) {
          out.polygons.push_back({SurfacePart::WettedWall, std::uint32_t(face.first_point), face.point_count, true});
          continue;
        }
        out.polygons.push_back({SurfacePart::WettedWall, std::uint32_t(out.points.size()), face.point_count});
        out.points.insert(out.points.end(), mesh_.points.begin() + std::ptrdiff_t(face.first_point),
                          mesh_.points.begin() + std::ptrdiff_t(face.first_point + face.point_count));
      }
      continue;
    }
    if (faces.size() < cf.count) faces.resize(cf.count);
    face_planes.clear();
    face_boxes.clear();
    for (std::uint32_t f = 0; f < cf.count; ++f) {
      const auto& face = mesh_.faces[faces_[cf.first + f]];
      faces[f].assign(mesh_.points.begin() + std::ptrdiff_t(face.first_point),
                      mesh_.points.begin() + std::ptrdiff_t(face.first_point + face.point_count));
      face_planes.push_back({face.vector_area, dot(face.vector_area, faces[f][0])});
      face_boxes.push_back(Box::of(faces[f]));
    }
    const std::size_t face_count = cf.count;
    // Inside test by the nearest body face; where the nearest point is an edge shared by faces
    // (near-ties), the face the point is farthest from in plane distance decides, as a
    // pseudo-normal would.
    auto nearest = [&](const Vec3& p, double& dist) {
      auto& d = face_distance;
      d.resize(face_count);
      dist = INFINITY;
      for (std::size_t f = 0; f < face_count; ++f) dist = std::min(dist, d[f] = distance_to_polygon(p, faces[f], face_planes[f]));
      std::size_t best = 0;
      double best_plane = -1;
      for (std::size_t f = 0; f < face_count; ++f)
        if (d[f] <= dist * (1 + 1e-9) + 1e-300) {
          const double pd = std::abs(face_planes[f].at(p)) / norm(face_planes[f].n);
          if (pd > best_plane) best_plane = pd, best = f;
        }
      return best;
    };
    auto inside_solid = [&](const Vec3& p) {
      // The answer is the side of one face's plane: where all faces agree, no search is needed.
      bool behind = false, in_front = false;
      for (std::size_t f = 0; f < face_count; ++f) (face_planes[f].at(p) <= 0 ? behind : in_front) = true;
      if (behind != in_front) return behind;
      double dist;
      return face_planes[nearest(p, dist)].at(p) <= 0;
    };
    // (free surface, body faces) -> free surface on the solid side (paper fig. 9)
    free_planes.clear();
    free_boxes.clear();
    for (std::size_t k = 0; k < free_count; ++k) {
      const Poly& t = cs.free[k];
      tmp = t;
      free_planes.push_back(plane_of(t));
      free_boxes.push_back(Box::of(t));  // holds tmp as it is clipped
      Plane tmp_plane = free_planes.back();  // of tmp as it is: recomputed only when clipped
      for (std::size_t f = 0; f < face_count && !tmp.empty(); ++f)
        if (!free_boxes[k].apart(face_boxes[f], box_margin) && polygons_intersect(tmp, tmp_plane, faces[f], face_planes[f])) {
          clip(tmp, face_planes[f], tmp2);
          tmp.swap(tmp2);
          if (!tmp.empty()) tmp_plane = plane_of(tmp);
        }
      if (tmp.empty() || !inside_solid(centroid(tmp))) continue;
      for (const auto& q : tmp) {
        if (!options_.check_containment) break;
        // How far outside the part this point is: its distance to the surface when outside.
        double dist;
        if (face_planes[nearest(q, dist)].at(q) > 0) out.max_outside = std::max(out.max_outside, dist / h_min);
      }
      emit(tmp, SurfacePart::FreeSurface);
    }
    // (body faces, free surface) -> wetted wall on the fluid side
    for (std::size_t f = 0; f < face_count; ++f) {
      tmp = faces[f];
      Plane tmp_plane = plane_of(tmp);
      for (std::size_t m = 0; m < free_count && !tmp.empty(); ++m)
        if (!face_boxes[f].apart(free_boxes[m], box_margin) && polygons_intersect(tmp, tmp_plane, cs.free[m], free_planes[m])) {
          clip(tmp, free_planes[m], tmp2);
          tmp.swap(tmp2);
          if (!tmp.empty()) tmp_plane = plane_of(tmp);
        }
      if (!tmp.empty() && fluid_at(centroid(tmp))) emit(tmp, SurfacePart::WettedWall);
    }
  }
  });
  AsmSurface out;
  out.mesh_points = &mesh_.points;
  std::vector<std::size_t> point_at(parts.size() + 1, 0), poly_at(parts.size() + 1, 0);
  for (std::size_t k = 0; k < parts.size(); ++k) {
    point_at[k + 1] = point_at[k] + parts[k].points.size();
    poly_at[k + 1] = poly_at[k] + parts[k].polygons.size();
    out.max_outside = std::max(out.max_outside, parts[k].max_outside);
  }
  out.points.resize(point_at.back());
  out.polygons.resize(poly_at.back());
  parallel_for(parts.size(), threads_from(options_.threads, options_.pool), [&](std::size_t k) {
    std::copy(parts[k].points.begin(), parts[k].points.end(), out.points.begin() + std::ptrdiff_t(point_at[k]));
    for (std::size_t p = 0; p < parts[k].polygons.size(); ++p) {
      auto poly = parts[k].polygons[p];
      if (!poly.in_mesh) poly.first += std::uint32_t(point_at[k]);
      out.polygons[poly_at[k] + p] = poly;
    }
  });
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

AsmSurface AsmSurface::flattened() const {
  AsmSurface flat;
  flat.enclosed_volume = enclosed_volume, flat.open_edges = open_edges, flat.max_outside = max_outside, flat.seconds = seconds;
  std::size_t n = 0;
  for (const auto& p : polygons) n += p.count;
  flat.points.reserve(n);
  flat.polygons.reserve(polygons.size());
  for (const auto& p : polygons) {
    flat.polygons.push_back({p.part, std::uint32_t(flat.points.size()), p.count});
    for (std::uint32_t k = 0; k < p.count; ++k) flat.points.push_back(corner(p, k));
  }
  return flat;
}

PointWeld::PointWeld(const std::vector<Vec3>& mesh_points) : mesh_points_(&mesh_points), mesh_(mesh_points.size() / 2) {
  id_of_.reserve(mesh_points.size());
  for (const auto& p : mesh_points) id_of_.push_back(mesh_.insert(p));
}

std::vector<std::uint32_t> PointWeld::corner_ids(const AsmSurface& s) const {
  std::size_t corners = 0;
  for (const auto& poly : s.polygons) corners += poly.count;
  std::vector<std::uint32_t> ids(corners);
  PositionTable made(s.points.size() / 2);  // positions the mesh does not have, numbered after its own
  std::uint32_t at = 0;
  for (const auto& poly : s.polygons) {
    if (poly.in_mesh && s.mesh_points != mesh_points_) throw std::logic_error("PointWeld: the surface's mesh points are not the weld's");
    for (std::uint32_t k = 0; k < poly.count; ++k, ++at) {
      if (poly.in_mesh) {
        ids[at] = id_of_[poly.first + k];
      } else {
        const Vec3& p = s.points[poly.first + k];
        const std::uint32_t id = mesh_.find(p);
        ids[at] = id != PositionTable::kNone ? id : mesh_.size() + made.insert(p);
      }
    }
  }
  return ids;
}

namespace {
// Edges used an odd number of times. The edges are bucketed by their lower id (a counting sort)
// and the few in a bucket compared directly: a sort of all of them was a quarter of the asm
// command's time on one thread.
std::size_t count_open_edges(const std::vector<std::pair<std::uint32_t, std::uint32_t>>& edges, std::uint32_t ids) {
  std::vector<std::uint32_t> start(std::size_t(ids) + 1, 0);
  for (const auto& e : edges) ++start[e.first + 1];
  for (std::size_t a = 0; a < ids; ++a) start[a + 1] += start[a];
  std::vector<std::uint32_t> higher(edges.size()), next(start.begin(), start.end() - 1);
  for (const auto& e : edges) higher[next[e.first]++] = e.second;
  std::size_t open = 0;
  for (std::size_t a = 0; a < ids; ++a) {
    const auto b = higher.begin() + start[a], e = higher.begin() + start[a + 1];
    std::sort(b, e);
    for (auto k = b; k != e;) {
      auto run = k;
      while (run != e && *run == *k) ++run;
      open += std::size_t(run - k) % 2;
      k = run;
    }
  }
  return open;
}
}  // namespace

void measure_quality(AsmSurface& s, const Vec3& o, const PointWeld& weld) {
  const std::vector<std::uint32_t> id = weld.corner_ids(s);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;  // (lower id, higher id)
  edges.reserve(id.size());
  double six_v = 0;
  std::uint32_t first = 0, ids = 0;  // the polygon's first corner in id; one past the largest id
  for (const auto& poly : s.polygons) {
    for (std::uint32_t k = 1; k + 1 < poly.count; ++k)
      six_v += dot(s.corner(poly, 0) - o, cross(s.corner(poly, k) - o, s.corner(poly, k + 1) - o));
    for (std::uint32_t k = 0; k < poly.count; ++k) {
      const auto a = id[first + k], b = id[first + (k + 1) % poly.count];
      ids = std::max(ids, a + 1);
      if (a != b) edges.emplace_back(std::min(a, b), std::max(a, b));
    }
    first += poly.count;
  }
  s.enclosed_volume = six_v / 6;
  s.open_edges = count_open_edges(edges, ids);
}

void measure_quality(AsmSurface& s, const Vec3& o) {
  AsmSurface flat = s.flattened();  // every corner in flat.points: no mesh points to weld first
  const std::vector<Vec3> none;
  measure_quality(flat, o, PointWeld(none));
  s.enclosed_volume = flat.enclosed_volume;
  s.open_edges = flat.open_edges;
}

namespace {

using io::put;

void commit_text(const std::string& path, const std::string& text) {
  io::AtomicFile f(path);
  f.write([&](std::ostream& o) { o << text; });
  f.commit();
}

}  // namespace

void write_asm_vtp(const std::string& path, const AsmSurface& surface) {
  const AsmSurface s = surface.flattened();
  io::AtomicFile f(path);
  f.write([&](std::ostream& o) {
    const std::uint64_t np = s.points.size(), nc = s.polygons.size();
    const std::uint64_t sizes[5] = {24 * np, nc, 8 * np, 8 * nc};
    std::uint64_t off[4], acc = 0;
    for (int k = 0; k < 4; ++k) off[k] = acc, acc += 8 + sizes[k];
    o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
      << "  <PolyData>\n    <Piece NumberOfPoints=\"" << np << "\" NumberOfPolys=\"" << nc << "\">\n"
      << "      <Points>\n        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" offset=\"" << off[0] << "\"/>\n      </Points>\n"
      << "      <CellData Scalars=\"part\">\n        <DataArray type=\"UInt8\" Name=\"part\" format=\"appended\" offset=\"" << off[1] << "\"/>\n      </CellData>\n"
      << "      <Polys>\n        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"appended\" offset=\"" << off[2] << "\"/>\n"
      << "        <DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"" << off[3] << "\"/>\n      </Polys>\n"
      << "    </Piece>\n  </PolyData>\n  <AppendedData encoding=\"raw\">\n   _";
    io::Sink out(o);
    put(out, sizes[0]);
    out.bytes(s.points.data(), sizes[0]);
    put(out, sizes[1]);
    for (const auto& p : s.polygons) put(out, std::uint8_t(p.part));
    put(out, sizes[2]);
    for (std::int64_t i = 0; i < std::int64_t(np); ++i) put(out, i);
    put(out, sizes[3]);
    for (const auto& p : s.polygons) put(out, std::int64_t(p.first + p.count));
    out.flush();
    o << "\n  </AppendedData>\n</VTKFile>\n";
  });
  f.commit();
}

void write_asm_ply(const std::string& path, const AsmSurface& surface) {
  const AsmSurface s = surface.flattened();
  io::AtomicFile f(path);
  f.write([&](std::ostream& o) {
    o << "ply\nformat binary_little_endian 1.0\nelement vertex " << s.points.size()
      << "\nproperty double x\nproperty double y\nproperty double z\nelement face " << s.polygons.size()
      << "\nproperty list uchar int vertex_indices\nproperty uchar part\nend_header\n";
    io::Sink out(o);
    for (const auto& p : s.points) put(out, p);
    for (const auto& p : s.polygons) {
      put(out, std::uint8_t(std::min<std::uint32_t>(p.count, 255)));
      for (std::uint32_t k = 0; k < std::min<std::uint32_t>(p.count, 255); ++k) put(out, std::int32_t(p.first + k));
      put(out, std::uint8_t(p.part));
    }
    out.flush();
  });
  f.commit();
}

void write_asm_stl(const std::string& path, const AsmSurface& surface) {
  const AsmSurface s = surface.flattened();
  io::AtomicFile f(path);
  f.write([&](std::ostream& o) {
    std::uint64_t n = 0;
    for (const auto& p : s.polygons) n += p.count - 2;
    char header[80] = "cutcell asm surface";
    io::Sink out(o);
    out.bytes(header, 80);
    put(out, std::uint32_t(n));
    for (const auto& p : s.polygons)
      for (std::uint32_t k = 1; k + 1 < p.count; ++k) {
        const Vec3 a = s.points[p.first], b = s.points[p.first + k], c = s.points[p.first + k + 1];
        Vec3 nrm = cross(b - a, c - a);
        const double l = norm(nrm);
        if (l > 0) nrm = (1 / l) * nrm;
        for (double v : nrm) put(out, float(v));
        for (const Vec3* q : {&a, &b, &c})
          for (double v : *q) put(out, float(v));
        put(out, std::uint16_t(p.part));
      }
    out.flush();
  });
  f.commit();
}

void write_pvd(const std::string& path, const std::vector<std::string>& files) {
  std::string text = "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n";
  for (std::size_t k = 0; k < files.size(); ++k)
    text += "    <DataSet timestep=\"" + std::to_string(k) + "\" part=\"0\" file=\"" + files[k] + "\"/>\n";
  commit_text(path, text + "  </Collection>\n</VTKFile>\n");
}

}  // namespace cutcell::post
