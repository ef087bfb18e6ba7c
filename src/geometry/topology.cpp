#include "geometry/predicates.hpp"

#include <cutcell/error.hpp>
#include <cutcell/geometry.hpp>

#include <gmpxx.h>

#include <algorithm>
#include <bit>
#include <stdexcept>
#include <limits>
#include <cmath>
#include <numbers>
#include <numeric>
#if defined(__x86_64__)
#include <immintrin.h>
#endif
#include <span>
#include <sstream>

namespace cutcell::geometry {
namespace {

struct DirectedEdge {
  std::uint32_t lo, hi;  // vertex ids, lo < hi
  std::uint32_t tri;
  bool forward;  // the triangle traverses lo -> hi
  auto key() const { return std::pair(lo, hi); }
};

std::string describe_edge(const TriangleMesh& m, std::uint32_t a, std::uint32_t b) {
  std::ostringstream s;
  s.precision(17);
  auto p = m.vertices[a], q = m.vertices[b];
  s << "(" << p[0] << " " << p[1] << " " << p[2] << ")-(" << q[0] << " " << q[1] << " " << q[2] << ")";
  return s.str();
}

// Every facet's edges sorted by their vertices, each edge's facets in facet order: counted into
// buckets by the lower vertex, then each bucket sorted by insertion (stable_sort for a fan's
// centre), which keeps equal edges in the order they came. One std::stable_sort of all of them
// took 3.7 of the pulley's 23 ms; one per bucket would take a buffer from the heap each time.
std::vector<DirectedEdge> sorted_edges(const TriangleMesh& m) {
  std::vector<std::uint32_t> start(m.vertices.size() + 1, 0);
  for (const Tri& t : m.triangles)
    for (int c = 0; c < 3; ++c) ++start[std::min(t[c], t[(c + 1) % 3]) + 1];
  for (std::size_t v = 0; v < m.vertices.size(); ++v) start[v + 1] += start[v];
  std::vector<DirectedEdge> edges(m.triangles.size() * 3);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::uint32_t t = 0; t < m.triangles.size(); ++t)
      for (int c = 0; c < 3; ++c) {
        const std::uint32_t a = m.triangles[t][c], b = m.triangles[t][(c + 1) % 3];
        edges[fill[std::min(a, b)]++] = {std::min(a, b), std::max(a, b), t, a < b};
      }
  }
  for (std::size_t v = 0; v < m.vertices.size(); ++v) {
    if (start[v + 1] - start[v] > 32) {  // the centre of a large fan: no quadratic sort
      std::stable_sort(edges.begin() + start[v], edges.begin() + start[v + 1], [](const DirectedEdge& x, const DirectedEdge& y) { return x.hi < y.hi; });
      continue;
    }
    for (std::uint32_t i = start[v] + 1; i < start[v + 1]; ++i) {
      const DirectedEdge e = edges[i];
      std::uint32_t j = i;
      for (; j > start[v] && edges[j - 1].hi > e.hi; --j) edges[j] = edges[j - 1];
      edges[j] = e;
    }
  }
  return edges;
}

// Six times the signed volume of a set of facets, exactly. Thin parts make a floating-point sum
// cancel badly, and this value is what the volume check compares against and whose sign says how a
// shell is oriented. Every coordinate is a 53-bit integer times a power of two, so each of a
// facet's six triple products is an integer of at most 159 bits times a power of two: they are
// summed into a fixed-point number of 64-bit limbs as wide as the model's exponents need. By hand
// because GMP's multi-limb products (coordinates scaled to one exponent, 70 bits and more) took 13 of
// the 23 ms of the pulley's check; Boost's fixed-width int256/int512 were slower still.
class ExactVolume {
 public:
  explicit ExactVolume(const TriangleMesh& m) : m_(m), coordinates_(m.vertices.size()) {
    int lowest = std::numeric_limits<int>::max(), highest = std::numeric_limits<int>::min();
    for (std::size_t i = 0; i < m.vertices.size(); ++i)
      for (int a = 0; a < 3; ++a) {
        Coordinate& c = coordinates_[i][a];
        decompose(m.vertices[i][a], c);
        if (c.mantissa) lowest = std::min(lowest, c.exponent), highest = std::max(highest, c.exponent);
      }
    lowest_ = lowest > highest ? 0 : lowest;
    // A product's exponent is at most 3 (highest - lowest) above 3 lowest, its integer 159 bits,
    // the sum of up to 6 * 2^32 of them 36 bits more.
    limbs_ = lowest > highest ? 1 : std::size_t(3 * (highest - lowest) + 159 + 36) / 64 + 2;
  }
  mpz_class six_volume(const std::vector<std::uint32_t>& facets) const {
    std::vector<std::uint64_t> plus(limbs_ + 3, 0), minus(limbs_ + 3, 0);  // 3 limbs of slack for a product's top
    for (auto t : facets) {
      const auto &a = coordinates_[m_.triangles[t][0]], &b = coordinates_[m_.triangles[t][1]], &c = coordinates_[m_.triangles[t][2]];
      for (int k = 0; k < 3; ++k) {
        const int i = (k + 1) % 3, j = (k + 2) % 3;  // a_k (b_i c_j - b_j c_i)
        add_product(a[k], b[i], c[j], false, plus, minus);
        add_product(a[k], b[j], c[i], true, plus, minus);
      }
    }
    return to_mpz(plus) - to_mpz(minus);
  }
  // The value of an integer sum of triple products, rounded once.
  double to_double(const mpz_class& six_v) const {
    long e = 0;
    const double d = mpz_get_d_2exp(&e, six_v.get_mpz_t());
    return std::ldexp(d, int(e) + 3 * lowest_) / 6;
  }

 private:
  __extension__ using u128_t = unsigned __int128;  // GCC and Clang; __extension__: no -Wpedantic warning
  struct Coordinate {
    std::uint64_t mantissa = 0;
    int exponent = 0;
    bool negative = false;
  };
  // Written in place: a Coordinate built on the stack and copied whole stalled the copy on store
  // forwarding (most of the constructor's time).
  static void decompose(double x, Coordinate& c) {
    if (!std::isfinite(x)) throw std::invalid_argument("ExactVolume: a coordinate that is not finite");
    const auto bits = std::bit_cast<std::uint64_t>(x);
    const int field = int((bits >> 52) & 0x7ff);
    const std::uint64_t fraction = bits & ((std::uint64_t(1) << 52) - 1);
    c.negative = bits >> 63;
    c.mantissa = field ? fraction | (std::uint64_t(1) << 52) : fraction;  // subnormals have no hidden bit
    c.exponent = (field ? field : 1) - 1075;
  }
  // Adds the product x y z (negated if `subtract`) into plus or minus by its sign.
  void add_product(const Coordinate& x, const Coordinate& y, const Coordinate& z, bool subtract, std::vector<std::uint64_t>& plus,
                   std::vector<std::uint64_t>& minus) const {
    if (!x.mantissa || !y.mantissa || !z.mantissa) return;
    const u128_t xy = u128_t(x.mantissa) * y.mantissa;  // below 2^106
    const u128_t low = u128_t(std::uint64_t(xy)) * z.mantissa, high = u128_t(std::uint64_t(xy >> 64)) * z.mantissa;
    std::uint64_t p[4];
    p[0] = std::uint64_t(low);
    const u128_t middle = (low >> 64) + std::uint64_t(high);
    p[1] = std::uint64_t(middle);
    p[2] = std::uint64_t((high >> 64) + (middle >> 64));
    p[3] = 0;
    const int shift = x.exponent + y.exponent + z.exponent - 3 * lowest_;
    const int limb = shift / 64, bit = shift % 64;
    if (bit) {
      p[3] = p[2] >> (64 - bit);
      p[2] = (p[2] << bit) | (p[1] >> (64 - bit));
      p[1] = (p[1] << bit) | (p[0] >> (64 - bit));
      p[0] <<= bit;
    }
    auto& sum = (x.negative != y.negative) != (z.negative != subtract) ? minus : plus;
    unsigned char carry = 0;
    std::size_t w = std::size_t(limb);
#pragma GCC unroll 4
    for (int k = 0; k < 4; ++k, ++w) carry = add_with_carry(sum[w], p[k], carry);
    for (; carry; ++w) carry = add_with_carry(sum[w], 0, carry);
  }
  // Not through a 128-bit sum: GCC kept that in memory, written as two words and read back as one,
  // which stalled on store forwarding (a third of the sum's time). On x86-64 the words' additions
  // chain their carries as the instruction set does.
  static unsigned char add_with_carry(std::uint64_t& into, std::uint64_t value, unsigned char carry) {
#if defined(__x86_64__)
    unsigned long long total;
    carry = _addcarry_u64(carry, into, value, &total);
    into = total;
    return carry;
#else
    const std::uint64_t partial = into + value, total = partial + carry;
    into = total;
    return static_cast<unsigned char>((partial < value) | (total < partial));
#endif
  }
  static mpz_class to_mpz(const std::vector<std::uint64_t>& limbs) {
    mpz_class z;
    mpz_import(z.get_mpz_t(), limbs.size(), -1, sizeof(std::uint64_t), 0, 0, limbs.data());  // least significant limb first
    return z;
  }
  const TriangleMesh& m_;
  std::vector<std::array<Coordinate, 3>> coordinates_;
  int lowest_ = 0;
  std::size_t limbs_ = 1;
};

}  // namespace

double enclosed_volume(const TriangleMesh& m) {
  const ExactVolume exact(m);
  std::vector<std::uint32_t> all(m.triangles.size());
  std::iota(all.begin(), all.end(), 0u);
  return exact.to_double(exact.six_volume(all));
}

std::pair<Vec3, Vec3> vertex_bounds(const TriangleMesh& m) {
  Vec3 lo = m.vertices.front(), hi = lo;
  for (const auto& v : m.vertices)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], v[a]), hi[a] = std::max(hi[a], v[a]);
  return {lo, hi};
}

double surface_area(const TriangleMesh& m) {
  double a = 0;
  for (const auto& t : m.triangles)
    a += norm(cross(m.vertices[t[1]] - m.vertices[t[0]], m.vertices[t[2]] - m.vertices[t[0]]));
  return a / 2;
}

namespace {
void check_duplicates(const TriangleMesh& m, const Body& body) {
  const std::string& where = body.source;
  std::vector<std::pair<Tri, std::uint32_t>> sorted;
  sorted.reserve(m.triangles.size());
  for (std::uint32_t t = 0; t < m.triangles.size(); ++t) {
    Tri k = m.triangles[t];
    std::sort(k.begin(), k.end());
    sorted.push_back({k, t});
  }
  // Stable, by the corners alone (made in facet order): std::sort fell back to heapsort on
  // meshes written strip by strip, 16% of this check on the pulley.
  std::stable_sort(sorted.begin(), sorted.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  auto same_turn = [&](std::uint32_t a, std::uint32_t b) {
    const Tri &x = m.triangles[a], &y = m.triangles[b];
    for (int r = 0; r < 3; ++r)
      if (x[0] == y[r] && x[1] == y[(r + 1) % 3]) return true;
    return false;
  };
  for (std::size_t k = 1; k < sorted.size(); ++k)
    if (sorted[k].first == sorted[k - 1].first) {
      const std::string pair = std::to_string(m.facet[sorted[k - 1].second]) + " and " + std::to_string(m.facet[sorted[k].second]);
      if (same_turn(sorted[k - 1].second, sorted[k].second))
        fail(ErrorKind::BadInput, where + ": duplicate facets " + pair + " have the same three corners" + repair_advice(body, "remove one"));
      fail(ErrorKind::BadInput, where + ": facets " + pair + " are the same triangle facing both ways (a sheet of zero thickness "
                                        "or an internal wall)" + repair_advice(body, "remove both"));
    }
}
// All three projections of the normal zero, asked one at a time: the first non-zero one settles
// it (the signs as one array of bytes were built in memory and read back in a stall).
bool collinear(const Vec3& p0, const Vec3& p1, const Vec3& p2) {
  return orient2d(p0[0], p0[1], p1[0], p1[1], p2[0], p2[1]) == 0 && orient2d(p0[1], p0[2], p1[1], p1[2], p2[1], p2[2]) == 0 &&
         orient2d(p0[2], p0[0], p1[2], p1[0], p2[2], p2[0]) == 0;
}

// Removes the facets whose corners are exactly collinear (they bound nothing) and returns their
// facet numbers. Whether the surface is closed without them is decided by the edge check after.
std::vector<std::uint32_t> drop_zero_area_facets(TriangleMesh& m) {
  std::vector<std::uint32_t> dropped;
  std::size_t kept = 0;
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    const auto& tri = m.triangles[t];
    if (collinear(m.vertices[tri[0]], m.vertices[tri[1]], m.vertices[tri[2]])) {
      dropped.push_back(m.facet[t]);
      continue;
    }
    m.triangles[kept] = tri;
    m.facet[kept++] = m.facet[t];
  }
  m.triangles.resize(kept);
  m.facet.resize(kept);
  return dropped;
}
// Vertices no facet uses (left by dropped facets) would widen the grid around the model.
void remove_unused_vertices(TriangleMesh& m) {
  std::vector<std::uint32_t> index(m.vertices.size(), 0);
  for (const auto& t : m.triangles)
    for (auto v : t) index[v] = 1;
  std::uint32_t kept = 0;
  for (std::size_t v = 0; v < m.vertices.size(); ++v)
    if (index[v]) {
      m.vertices[kept] = m.vertices[v];
      index[v] = kept++;
    }
  if (kept == m.vertices.size()) return;
  m.vertices.resize(kept);
  for (auto& t : m.triangles)
    for (auto& v : t) v = index[v];
}
// Winding number of a closed shell around p (solid angles by Van Oosterom and Strackee), rounded:
// 1 inside an outward shell, -1 inside an inward one, 0 outside. p is never on the shell here
// (it is a facet centroid of another shell, and shells meet at most at vertices).
int winding_number(const TriangleMesh& m, const std::vector<std::uint32_t>& facets, const Vec3& p) {
  double omega = 0;
  for (auto t : facets) {
    const Vec3 a = m.vertices[m.triangles[t][0]] - p, b = m.vertices[m.triangles[t][1]] - p, c = m.vertices[m.triangles[t][2]] - p;
    const double la = norm(a), lb = norm(b), lc = norm(c);
    omega += 2 * std::atan2(dot(a, cross(b, c)), la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la);
  }
  return int(std::lround(omega / (4 * std::numbers::pi)));
}

// Orientation of each shell from its nesting: a shell inside an even number of others bounds
// material (outward), one inside an odd number a cavity (inward). A body whose every shell is the
// other way round is flipped as a whole; an inward shell that no other shell holds is flipped on
// its own (it can only be an inverted part). Other mismatches, such as a shell nested with the same
// orientation, are ambiguous (a cavity or an overlapping part?) and the classification refuses them.
// Returns six times the enclosed volume after the flips (exact).
mpz_class orient_shells(const ExactVolume& exact, TriangleMesh& m, const std::vector<std::uint32_t>& shell_of, std::uint32_t shell_count,
                        const std::string& where, const WarningSink& warn, BodyCheck& check) {
  std::vector<std::vector<std::uint32_t>> shells(shell_count);
  for (std::uint32_t t = 0; t < shell_of.size(); ++t) shells[shell_of[t]].push_back(t);
  check.shells = shells.size();
  std::vector<const std::vector<std::uint32_t>*> facets;
  std::vector<int> sign;
  std::vector<mpz_class> volume;
  for (const auto& f : shells) {
    facets.push_back(&f);
    volume.push_back(exact.six_volume(f));
    sign.push_back(sgn(volume.back()));
  }
  auto total = [&] {
    mpz_class v = 0;
    for (const auto& x : volume) v += x;
    return v;
  };
  auto flip = [&](std::size_t s) {
    for (auto t : *facets[s]) std::swap(m.triangles[t][1], m.triangles[t][2]);
    volume[s] = -volume[s];
  };
  if (std::all_of(sign.begin(), sign.end(), [](int s) { return s > 0; })) return total();
  std::vector<int> depth(facets.size(), 0);
  if (facets.size() > 1)
    for (std::size_t a = 0; a < facets.size(); ++a) {
      const auto& t = m.triangles[facets[a]->front()];
      const Vec3 centroid = (1.0 / 3.0) * (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]);
      for (std::size_t b = 0; b < facets.size(); ++b)
        if (b != a && winding_number(m, *facets[b], centroid) != 0) ++depth[a];
    }
  const auto expected = [&](std::size_t s) { return depth[s] % 2 ? -1 : 1; };
  bool all_inverted = true;
  for (std::size_t s = 0; s < facets.size(); ++s) all_inverted = all_inverted && sign[s] == -expected(s);
  if (all_inverted) {
    for (std::size_t s = 0; s < facets.size(); ++s) flip(s);
    check.flipped = true;
    if (warn) warn(where + ": surface is oriented inward; flipped it");
    return total();
  }
  for (std::size_t s = 0; s < facets.size(); ++s)
    if (depth[s] == 0 && sign[s] < 0) {
      flip(s);
      if (warn)
        warn(where + ": the shell of facet " + std::to_string(m.facet[facets[s]->front()]) +
             " is oriented inward but lies inside no other shell (an inverted part, not a cavity); flipped it");
    }
  return total();
}
}  // namespace

std::string repair_advice(const Body& body, const std::string& advice) { return body.is_union ? std::string() : "; " + advice; }

BodyCheck check_topology(Body& body, const WarningSink& warn) {
  TriangleMesh& m = body.mesh;
  const std::string where = body.source;
  if (m.triangles.empty())
    fail(ErrorKind::BadInput, where + ": no usable facets: every facet has coincident corners (in a binary STL, float32 rounding "
                                      "merges the corners of features that are small for their distance from the origin)");
  auto facet = [&](std::uint32_t t) { return "facet " + std::to_string(m.facet[t]); };
  const auto zero_area = drop_zero_area_facets(m);
  if (m.triangles.empty()) fail(ErrorKind::BadInput, where + ": no usable facets: every facet has zero area (collinear corners)");
  remove_unused_vertices(m);
  check_duplicates(m, body);
  auto edges = sorted_edges(m);
  // Neighbours across each edge, and whether they traverse it the same way (then one is flipped).
  struct Link {
    std::uint32_t other;
    bool same_direction;
  };
  // At most one neighbour per edge of a facet (an edge used more than twice is an error below).
  struct Links {
    std::array<Link, 3> link;
    std::uint8_t count = 0;
    void add(Link l) {
      if (count == 3) fail(ErrorKind::Internal, "a facet with more than three neighbours");
      link[count++] = l;
    }
    std::span<const Link> all() const { return {link.data(), count}; }
  };
  std::vector<Links> links(m.triangles.size());
  std::size_t open_edges = 0;
  const DirectedEdge* first_open = nullptr;
  for (std::size_t b = 0; b < edges.size();) {
    std::size_t e = b;
    while (e < edges.size() && edges[e].key() == edges[b].key()) ++e;
    const auto& first = edges[b];
    const std::size_t uses = e - b;
    if (uses == 1) {
      if (!first_open) first_open = &first;
      ++open_edges;
      b = e;
      continue;
    }
    if (uses > 2)
      fail(ErrorKind::BadInput, where + ": non-manifold edge " + describe_edge(m, first.lo, first.hi) + " shared by " +
                                    std::to_string(uses) + " facets (" + facet(first.tri) + ", " + facet(edges[b + 1].tri) +
                                    ", ...); " +
                                    (body.is_union
                                         ? std::string("the union of these bodies touches itself along this edge: move a body off the contact or merge them in CAD")
                                         : std::string("split the touching solids into separate files")));
    const bool same = first.forward == edges[b + 1].forward;
    links[first.tri].add({edges[b + 1].tri, same});
    links[edges[b + 1].tri].add({first.tri, same});
    b = e;
  }
  if (open_edges && !zero_area.empty())
    // A sliver whose long edge is matched by two short ones on the other side (a T-junction):
    // the surface is closed only through a facet that encloses nothing, which cannot be meshed.
    fail(ErrorKind::BadInput, where + ": facet " + std::to_string(zero_area.front()) + " has zero area (collinear corners) and the surface "
                                  "is not closed without it (" + std::to_string(open_edges) + " open edge(s), first " +
                                  describe_edge(m, first_open->lo, first_open->hi) + "): a T-junction patched by a sliver" +
                                  repair_advice(body, "repair the model"));
  if (open_edges)
    fail(ErrorKind::BadInput, where + ": surface is not closed: " + std::to_string(open_edges) + " edge(s) without a neighbour, first " +
                                  describe_edge(m, first_open->lo, first_open->hi) + " of " + facet(first_open->tri) +
                                  " (a hole in the surface)" + repair_advice(body, "close it before meshing"));
  // Orientation: walk each shell, giving every facet its parity relative to the shell's first;
  // the minority is re-oriented (single flipped facets), a contradiction means no orientation.
  // The walk numbers the shells too, in the order of their first facets.
  std::vector<std::int8_t> parity(m.triangles.size(), -1);
  std::vector<std::uint32_t> shell_of(m.triangles.size());
  std::uint32_t shell_count = 0;
  std::size_t reoriented = 0;
  std::uint32_t first_reoriented = 0;
  for (std::uint32_t seed = 0; seed < m.triangles.size(); ++seed) {
    if (parity[seed] >= 0) continue;
    std::vector<std::uint32_t> shell{seed}, stack{seed};
    parity[seed] = 0;
    while (!stack.empty()) {
      const std::uint32_t t = stack.back();
      stack.pop_back();
      for (const auto& l : links[t].all()) {
        const std::int8_t want = std::int8_t(parity[t] ^ (l.same_direction ? 1 : 0));
        if (parity[l.other] < 0) {
          parity[l.other] = want;
          shell.push_back(l.other);
          stack.push_back(l.other);
        } else if (parity[l.other] != want) {
          fail(ErrorKind::BadInput, where + ": the surface cannot be oriented consistently (a Moebius-like shell through " + facet(t) +
                                        " and " + facet(l.other) + ")");
        }
      }
    }
    for (auto t : shell) shell_of[t] = shell_count;
    ++shell_count;
    std::size_t odd = 0;
    for (auto t : shell) odd += parity[t];
    const std::int8_t minority = odd * 2 > shell.size() ? 0 : 1;
    for (auto t : shell)
      if (parity[t] == minority) {
        std::swap(m.triangles[t][1], m.triangles[t][2]);
        if (reoriented++ == 0) first_reoriented = t;
      }
  }
  if (!zero_area.empty() && warn)
    warn(where + ": dropped " + std::to_string(zero_area.size()) + " zero-area facet(s) with collinear corners (first: facet " +
         std::to_string(zero_area.front()) + "); the surface stays closed without them");
  if (reoriented && warn)
    warn(where + ": re-oriented " + std::to_string(reoriented) + " facet(s) to match their neighbours (first: " + facet(first_reoriented) + ")");
  BodyCheck check;
  const ExactVolume exact(m);
  check.volume = exact.to_double(orient_shells(exact, m, shell_of, shell_count, where, warn, check));
  check.area = surface_area(m);
  if (!(check.volume > 0))
    fail(ErrorKind::BadInput, where + ": the closed surface encloses zero volume");
  return check;
}

}  // namespace cutcell::geometry
