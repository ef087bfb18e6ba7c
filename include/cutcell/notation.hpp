#pragma once
// Notation used across cutcell (read once, used everywhere):
//   axis a in {0,1,2} = {x,y,z}; for a face normal to a, (b, c) = ((a+1)%3, (a+2)%3) is the
//   right-handed pair spanning it, so Green's theorem on a face reads 1/2 * (u dv - v du), u=b, v=c.
//   cell (i,j,k) spans [o + (i,j,k)*h, o + (i+1,j+1,k+1)*h); linear id = i + nx*(j + ny*k).
//   Face directions d = 2*a + side: 0 x-, 1 x+, 2 y-, 3 y+, 4 z-, 5 z+ (the cells.txt order).
//   vf: volume fraction of a cell; af[d]: area fraction of its face d.
//   Perturbation: the grid is shifted by (-e, -e^2, -e^3), so a point on a plane lies on its + side.
#include <array>
#include <cstdint>
#include <cmath>

namespace cutcell {

using Vec3 = std::array<double, 3>;
using Tri = std::array<std::uint32_t, 3>;
using CellId = std::int64_t;

inline constexpr int next_axis(int a) { return a == 2 ? 0 : a + 1; }
inline constexpr int prev_axis(int a) { return a == 0 ? 2 : a - 1; }

inline Vec3 operator-(const Vec3& p, const Vec3& q) { return {p[0] - q[0], p[1] - q[1], p[2] - q[2]}; }
inline Vec3 operator+(const Vec3& p, const Vec3& q) { return {p[0] + q[0], p[1] + q[1], p[2] + q[2]}; }
inline Vec3 operator*(double s, const Vec3& p) { return {s * p[0], s * p[1], s * p[2]}; }
inline double dot(const Vec3& p, const Vec3& q) { return p[0] * q[0] + p[1] * q[1] + p[2] * q[2]; }
inline Vec3 cross(const Vec3& p, const Vec3& q) {
  return {p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]};
}
inline double norm(const Vec3& p) { return std::sqrt(dot(p, p)); }

// Neumaier's compensated sum: adding millions of cell volumes naively loses more digits than
// the fractions carry, which would hide them in the volume check.
class CompensatedSum {
 public:
  void add(double x) {
    const double t = sum_ + x;
    comp_ += std::abs(sum_) >= std::abs(x) ? (sum_ - t) + x : (x - t) + sum_;
    sum_ = t;
  }
  double value() const { return sum_ + comp_; }

 private:
  double sum_ = 0, comp_ = 0;
};

}  // namespace cutcell
