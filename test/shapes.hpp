#pragma once
// Analytic test shapes as closed, outward-oriented triangle meshes, with their exact volumes.
#include <cutcell/io.hpp>

#include <cmath>
#include <numbers>

namespace cutcell::test {

inline Body make_body(TriangleMesh mesh, int id = 1, std::string source = "shape") {
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) mesh.facet.push_back(std::uint32_t(t + 1));
  Body b;
  b.id = id;
  b.source = std::move(source);
  b.mesh = std::move(mesh);
  return b;
}

inline TriangleMesh box(const Vec3& lo, const Vec3& hi) {
  TriangleMesh m;
  for (int k = 0; k < 8; ++k) m.vertices.push_back({k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]});
  // Quads of the six faces, counter-clockwise seen from outside.
  const int quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (auto& q : quads) {
    m.triangles.push_back({std::uint32_t(q[0]), std::uint32_t(q[1]), std::uint32_t(q[2])});
    m.triangles.push_back({std::uint32_t(q[0]), std::uint32_t(q[2]), std::uint32_t(q[3])});
  }
  return m;
}

inline TriangleMesh transformed(TriangleMesh m, const std::array<Vec3, 3>& rot, const Vec3& shift) {
  for (auto& v : m.vertices) {
    Vec3 w{dot(rot[0], v), dot(rot[1], v), dot(rot[2], v)};
    v = w + shift;
  }
  return m;
}

// Rotation by angle about a unit axis (Rodrigues).
inline std::array<Vec3, 3> rotation(Vec3 axis, double angle) {
  const double n = norm(axis);
  for (double& x : axis) x /= n;
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  const double x = axis[0], y = axis[1], z = axis[2];
  return {Vec3{t * x * x + c, t * x * y - s * z, t * x * z + s * y}, Vec3{t * x * y + s * z, t * y * y + c, t * y * z - s * x},
          Vec3{t * x * z - s * y, t * y * z + s * x, t * z * z + c}};
}

inline TriangleMesh tetrahedron(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  TriangleMesh m;
  m.vertices = {a, b, c, d};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  // Make it outward whatever the corner order.
  if (dot(cross(b - a, c - a), d - a) < 0) m.triangles = {{0, 1, 2}, {0, 3, 1}, {1, 3, 2}, {0, 2, 3}};
  return m;
}

inline TriangleMesh octahedron(const Vec3& c, double r) {
  TriangleMesh m;
  m.vertices = {c + Vec3{r, 0, 0}, c + Vec3{-r, 0, 0}, c + Vec3{0, r, 0}, c + Vec3{0, -r, 0}, c + Vec3{0, 0, r}, c + Vec3{0, 0, -r}};
  m.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  return m;
}

// Surface of revolution around z from a profile (r, z) running from the bottom pole to the top pole,
// or a closed profile loop (torus) when `closed` is true.
inline TriangleMesh revolve(const std::vector<std::array<double, 2>>& profile, int segments, const Vec3& c, bool closed) {
  TriangleMesh m;
  const int n = int(profile.size());
  auto ring = [&](int i, int s) -> std::uint32_t {
    const double phi = 2 * std::numbers::pi * s / segments;
    const auto [r, z] = profile[i];
    m.vertices.push_back(c + Vec3{r * std::cos(phi), r * std::sin(phi), z});
    return std::uint32_t(m.vertices.size() - 1);
  };
  std::vector<std::vector<std::uint32_t>> id(n);
  for (int i = 0; i < n; ++i) {
    const bool pole = !closed && profile[i][0] == 0;
    if (pole) {
      id[i].assign(segments, ring(i, 0));
    } else {
      for (int s = 0; s < segments; ++s) id[i].push_back(ring(i, s));
    }
  }
  const int rows = closed ? n : n - 1;
  for (int i = 0; i < rows; ++i) {
    const int i2 = (i + 1) % n;
    for (int s = 0; s < segments; ++s) {
      const int s2 = (s + 1) % segments;
      const std::uint32_t a = id[i][s], b = id[i][s2], cc = id[i2][s2], d = id[i2][s];
      if (a != b) m.triangles.push_back({a, b, cc});
      if (cc != d) m.triangles.push_back({a, cc, d});
    }
  }
  return m;
}

inline TriangleMesh uv_sphere(const Vec3& c, double r, int rings, int segments) {
  std::vector<std::array<double, 2>> p;
  for (int i = 0; i <= rings; ++i) {
    const double th = std::numbers::pi * (1.0 - double(i) / rings);
    p.push_back({i == 0 || i == rings ? 0.0 : r * std::sin(th), r * std::cos(th)});
  }
  return revolve(p, segments, c, false);
}

inline TriangleMesh torus(const Vec3& c, double R, double r, int rings, int segments) {
  std::vector<std::array<double, 2>> p;
  for (int i = 0; i < rings; ++i) {
    const double th = 2 * std::numbers::pi * i / rings;
    p.push_back({R + r * std::cos(th), r * std::sin(th)});
  }
  return revolve(p, segments, c, true);
}

inline TriangleMesh cone(const Vec3& base_centre, double r, double height, int segments) {
  return revolve({{0, 0}, {r, 0}, {0, height}}, segments, base_centre, false);
}

inline TriangleMesh merged(TriangleMesh a, const TriangleMesh& b, bool flip_b = false) {
  const auto off = std::uint32_t(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto t : b.triangles) {
    if (flip_b) std::swap(t[1], t[2]);
    a.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
  }
  return a;
}

// Vertices at the same place merged, as the readers do (merged() keeps both copies).
inline TriangleMesh welded(const TriangleMesh& m) {
  TriangleSoup soup;
  soup.source = "shape";
  for (const auto& t : m.triangles)
    for (auto v : t) soup.corners.push_back(m.vertices[v]);
  return io::weld(soup, nullptr);
}

}  // namespace cutcell::test
