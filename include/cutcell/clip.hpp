#pragma once
// Exact clipping of one triangle by one cell box (Sutherland-Hodgman). Every vertex of the result
// remembers how it was made (a triangle corner, an edge cut by one plane, the triangle cut by two
// planes), so which side of a plane it lies on is decided by an exact predicate on input
// coordinates, never on rounded constructed points. Coordinates are constructed from the input
// in a canonical way, so a point shared by neighbouring cells gets bit-identical coordinates.
#include <cutcell/grid.hpp>
#include <cutcell/io.hpp>
#include <cutcell/threads.hpp>

#include <algorithm>
#include <array>
#include <stdexcept>
#include <vector>

namespace cutcell::mesh {

// The line a polygon edge lies on: a triangle edge (corners e, e+1) or a grid plane.
struct EdgeSupport {
  std::int8_t plane_axis = -1;  // -1: triangle edge `index`; else the plane axis
  std::int8_t index = 0;        // triangle edge 0..2
  double value = 0;             // plane coordinate when plane_axis >= 0
};

struct ClipVertex {
  enum Kind : std::uint8_t { kCorner, kEdge, kLine };
  Vec3 p{};
  Kind kind = kCorner;
  std::int8_t index = 0;          // corner or triangle edge
  std::int8_t axis1 = 0, axis2 = 0;  // plane axes (kEdge: axis1; kLine: axis1 < axis2)
  double value1 = 0, value2 = 0;
};

// At most N elements, held in place: the kernel builds two polygons a pass, millions of times,
// and a std::vector's bookkeeping was a measurable part of it.
template <class T, std::size_t N>
class InlineVector {
 public:
  InlineVector() = default;
  InlineVector(const InlineVector& o) : size_(o.size_) { std::copy(o.begin(), o.end(), data_.begin()); }
  InlineVector& operator=(const InlineVector& o) {
    size_ = o.size_;
    std::copy(o.begin(), o.end(), data_.begin());
    return *this;
  }
  void clear() { size_ = 0; }
  void resize(std::size_t n) {
    if (n > N) throw std::logic_error("InlineVector: more than its capacity");
    size_ = n;
  }
  void push_back(const T& v) {
    if (size_ == N) throw std::logic_error("InlineVector: more than its capacity");
    data_[size_++] = v;
  }
  // The next element, as it was, for the caller to write in place.
  T& push_back_slot() {
    if (size_ == N) throw std::logic_error("InlineVector: more than its capacity");
    return data_[size_++];
  }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  T* begin() { return data_.data(); }
  T* end() { return data_.data() + size_; }
  const T* begin() const { return data_.data(); }
  const T* end() const { return data_.data() + size_; }

 private:
  std::array<T, N> data_{};
  std::size_t size_ = 0;
};

// A triangle clipped by a cell: three corners and at most one more a pass by one of the six
// planes (most_clipped_corners).
struct ClippedPolygon {
  InlineVector<ClipVertex, 9> vertices;
  InlineVector<EdgeSupport, 9> supports;  // supports[i]: the edge from vertex i to vertex i+1
};

// A triangle of a mesh with its corners, ready for clipping.
struct TriangleView {
  std::array<const Vec3*, 3> corner;
  std::array<std::uint32_t, 3> vertex_id;
  std::array<std::int8_t, 3> normal_sign;
  // The mesh must have its normal signs (prepare_normal_signs).
  static TriangleView of(const TriangleMesh& mesh, std::uint32_t t) {
    const Tri& tri = mesh.triangles[t];
    return {{&mesh.vertices[tri[0]], &mesh.vertices[tri[1]], &mesh.vertices[tri[2]]}, {tri[0], tri[1], tri[2]}, mesh.normal_sign[t]};
  }
};

// Fills mesh.normal_sign (after any re-orientation of the mesh).
void prepare_normal_signs(TriangleMesh& mesh, Threads threads);

// Constructions shared by clipping and the line walk (one function, so one value per point).
Vec3 edge_point(const TriangleView& t, int edge, int a, double A);
double line_point_coordinate(const TriangleView& t, int a, double A, int b, double B);

// The side (+1, -1) of plane q = Q of the point of edge e0-e1 whose coordinate q edge_point()
// computed as `value`, when the value settles it; 0 when only the exact predicate can.
int edge_point_side_by_value(const Vec3& e0, const Vec3& e1, double value, int q, double Q);

// Clips the triangle by the half-open cell (i,j,k) of the perturbed grid. `scratch` is reused
// between calls. Returns false when the triangle has no part in the cell.
bool clip_triangle_to_cell(const Grid& grid, const TriangleView& t, const std::array<std::int64_t, 3>& cell,
                           ClippedPolygon& out, ClippedPolygon& scratch);

// The most corners clip_triangle_to_cell can give for this triangle in any cell: 3, and on each
// axis one more for every grid plane that cuts it, two at most. Never more than 9.
std::uint8_t most_clipped_corners(const Grid& grid, const TriangleView& t);

}  // namespace cutcell::mesh
