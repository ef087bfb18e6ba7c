#pragma once
// The pairs of boxes that meet, found in a uniform grid of cubes (the self-intersection test's
// broad phase, see intersections.cpp; no CGAL here).
//
// Each box is entered in every cube it overlaps, and a pair is reported by the cube that holds
// the lower corner of the boxes' common part, so once: both boxes overlap that cube, since the
// cube of a coordinate is monotone in it. Within a cube, the boxes are grouped by the axes along
// which their own lower corner is in the cube: the common part's lower corner (the larger lower
// corner along each axis) is in it along an axis iff one of the two boxes' is, so only groups that
// make all three axes between them are compared, and every two boxes are compared in one cube
// only (comparing them in every cube they share was 3.8 million comparisons for the pulley's
// 520,000 pairs).
// CGAL's box intersection, which this replaces there (but where the grid is not worth_it()), took
// 25 of the pulley's 38 ms of self-intersection test on one thread: its sweeps compare every two
// boxes that overlap along one axis, and a flat part's faces overlap along two.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace cutcell::geometry::detail {

struct FloatBox {
  std::array<float, 3> lo, hi;  // closed: boxes that touch meet
};

class BoxGrid {
 public:
  // The cube's side is the median of the boxes' largest sides, doubled while the boxes would be
  // entered more than this many times each on average (a cap's fan of long triangles), so that a
  // cube holds a few boxes and a box is in a few cubes. 8 against 4: the pulley's test 25 -> 23
  // ms, the sprue's 36 -> 33 (one thread); 16 was slower for the pulley.
  static constexpr double kEntriesPerBox = 8;

  explicit BoxGrid(const std::vector<FloatBox>& boxes) : boxes_(boxes) {
    if (boxes.empty()) return;
    choose_cubes();
    std::vector<std::uint64_t> entries;  // cube << 32 | box, in the boxes' order
    entries.reserve(std::size_t(double(boxes.size()) * kEntriesPerBox) + boxes.size());
    lower_.resize(boxes.size());
    for (std::uint32_t b = 0; b < boxes.size(); ++b) {
      std::array<std::uint32_t, 3> lo{}, hi{};
      for (int a = 0; a < 3; ++a) lo[a] = cube(a, boxes[b].lo[a]), hi[a] = cube(a, boxes[b].hi[a]);
      lower_[b] = lo;
      for (std::uint32_t z = lo[2]; z <= hi[2]; ++z)
        for (std::uint32_t y = lo[1]; y <= hi[1]; ++y)
          for (std::uint32_t x = lo[0]; x <= hi[0]; ++x) entries.push_back(std::uint64_t(key(x, y, z)) << 32 | b);
    }
    sort_by_cube(entries);
    boxes_in_cubes_.resize(entries.size());
    for (std::size_t k = 0; k < entries.size(); ++k) {
      const auto c = std::uint32_t(entries[k] >> 32);
      if (k == 0 || c != std::uint32_t(entries[k - 1] >> 32)) run_start_.push_back(std::uint32_t(k)), run_cube_.push_back(c);
      boxes_in_cubes_[k] = std::uint32_t(entries[k]);
    }
    run_start_.push_back(std::uint32_t(entries.size()));
  }

  // The cubes that hold boxes ("runs"), in the order of their numbers.
  std::size_t runs() const { return run_cube_.size(); }
  std::size_t run_size(std::size_t r) const { return run_start_[r + 1] - run_start_[r]; }

  // Bounds of n parts of the runs for threads to claim one by one, in about equal shares of the
  // work (the pairs a run can compare): parts k covers runs [bounds[k], bounds[k + 1]), every run
  // in one part. Each pair is in one run, so the pairs found are the same for any number of parts;
  // a thread that starts early (the set-up's, beside a topology check) takes more of them.
  std::vector<std::size_t> part_bounds(std::size_t n) const {
    std::vector<double> work(runs() + 1, 0);
    for (std::size_t r = 0; r < runs(); ++r) work[r + 1] = work[r] + double(run_size(r)) * double(run_size(r) + 1);
    std::vector<std::size_t> bounds{0};
    for (std::size_t k = 1; k < n; ++k)
      bounds.push_back(std::min(runs(), std::size_t(std::lower_bound(work.begin(), work.end(), double(k) / double(n) * work.back()) - work.begin())));
    bounds.push_back(runs());
    return bounds;
  }

  // Whether the grid holds the boxes apart enough to be worth its comparisons: at most
  // kComparisonsPerBox a box on average, counting every two boxes of a cube. A uniform grid fails
  // where many small boxes crowd into a few cubes: a fine detail far inside a large model, or
  // beside a few boxes across all of it, which make the cubes large (a dense sphere of 50,000
  // triangles inside a tetrahedron 1,000 times its size: 1.3 s against CGAL's 50 ms). The pulley
  // makes 58 a box, the sprue's fans 355.
  static constexpr double kComparisonsPerBox = 1024;
  bool worth_it() const {
    double comparisons = 0;
    for (std::size_t r = 0; r < runs(); ++r) comparisons += double(run_size(r)) * double(run_size(r) - 1) / 2;
    return comparisons <= kComparisonsPerBox * double(boxes_.size());
  }

  // A box of a run as the comparisons take it: four lanes of its lower corner and four of its
  // upper one negated (the last lane unused), so that two boxes meet iff both lanes' compares hold
  // on the first three (GCC's and Clang's vector types: SSE on x86-64's baseline). Beside it, its
  // tag: its index, its set (below) and, in the top bit, whether it is wanted.
  using Lanes = float __attribute__((vector_size(16)));
  using Mask = std::int32_t __attribute__((vector_size(16)));
  struct Entry {
    Lanes lo, neg_hi;
  };
  struct Tag {
    std::uint32_t index;
    std::uint32_t set_and_wanted;
  };
  static constexpr std::uint32_t kWanted = std::uint32_t(1) << 31;
  // Room for a run's boxes, reused from run to run.
  struct Room {
    std::vector<Entry> entries;            // by group
    std::vector<Tag> tags;                 // likewise
    std::vector<std::uint32_t> met;        // one box's comparisons: the entries its box meets
    std::array<std::uint32_t, 9> start{};  // of each group's entries
    std::vector<std::uint8_t> group;       // per box of the run: bit a, its lower corner is in the cube along axis a
  };

  // Calls f(i, j) for each pair of boxes i < j of run r whose common part's lower corner is in
  // that run's cube: over all runs, each pair of boxes that meet once. With `wanted` (a flag per
  // box), only pairs with a wanted box; with `sets` (per box, below 2^31), not the pairs of two
  // boxes of one set other than 0 (whose pairs the caller knows the answer of).
  template <class F>
  void pairs_in_run(std::size_t r, const std::vector<std::uint8_t>* wanted, Room& room, F&& f, const std::vector<std::uint32_t>* sets = nullptr) const {
    const std::uint32_t* begin = boxes_in_cubes_.data() + run_start_[r];
    const std::size_t n = run_size(r);
    if (n < 2 || (wanted && std::none_of(begin, begin + n, [&](std::uint32_t b) { return (*wanted)[b] != 0; }))) return;
    const std::uint32_t c = run_cube_[r];
    const std::array<std::uint32_t, 3> at{c % n_[0], c / n_[0] % n_[1], c / n_[0] / n_[1]};
    room.group.resize(n);
    room.start.fill(0);
    for (std::size_t i = 0; i < n; ++i) {
      const auto& lower = lower_[begin[i]];
      const auto g = std::uint8_t((lower[0] == at[0]) | (lower[1] == at[1]) << 1 | (lower[2] == at[2]) << 2);
      room.group[i] = g;
      ++room.start[g + 1];
    }
    for (std::size_t g = 1; g < 9; ++g) room.start[g] += room.start[g - 1];
    room.entries.resize(n);
    room.tags.resize(n);
    room.met.resize(n);
    std::array<std::uint32_t, 8> fill{};
    std::copy(room.start.begin(), room.start.end() - 1, fill.begin());
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t b = begin[i];
      const FloatBox& x = boxes_[b];
      const std::uint32_t k = fill[room.group[i]]++;
      room.entries[k] = {Lanes{x.lo[0], x.lo[1], x.lo[2], 0}, Lanes{-x.hi[0], -x.hi[1], -x.hi[2], 0}};
      room.tags[k] = {b, (sets ? (*sets)[b] : 0) | (!wanted || (*wanted)[b] ? kWanted : 0)};
    }
    for (std::uint32_t g = 0; g < 8; ++g)
      for (std::uint32_t h = g; h < 8; ++h)
        if ((g | h) == 7) compare(room, room.start[g], room.start[g + 1], room.start[h], room.start[h + 1], g == h, f);
  }

 private:
  // Each box against the others in lanes and without a branch, the boxes it meets noted as it
  // goes; then those against the sets and the wanted flags. Box by box with a branch on each
  // coordinate it was 4.8 of the pulley's 6.1 ms of broad phase (1.58 million comparisons, a third
  // of them meeting: the branches mispredicted); 4.2 ms so.
  template <class F>
  static void compare(Room& room, std::uint32_t i0, std::uint32_t i1, std::uint32_t j0, std::uint32_t j1, bool same, F& f) {
    std::uint32_t* met = room.met.data();
    for (std::uint32_t i = i0; i < i1; ++i) {
      const Lanes hi = -room.entries[i].neg_hi, neg_lo = -room.entries[i].lo;
      std::uint32_t n = 0;
      for (std::uint32_t j = same ? i + 1 : j0; j < j1; ++j) {
        const Mask m = (room.entries[j].lo <= hi) & (room.entries[j].neg_hi <= neg_lo);
        met[n] = j;
        n += std::uint32_t(m[0] & m[1] & m[2]) & 1;
      }
      const Tag& a = room.tags[i];
      for (std::uint32_t k = 0; k < n; ++k) {
        const Tag& b = room.tags[met[k]];
        if (!((a.set_and_wanted | b.set_and_wanted) & kWanted)) continue;
        if (const std::uint32_t set = a.set_and_wanted & ~kWanted; set != 0 && set == (b.set_and_wanted & ~kWanted)) continue;
        f(std::min(a.index, b.index), std::max(a.index, b.index));
      }
    }
  }

  std::uint32_t cube(int a, float x) const {
    const double u = (double(x) - origin_[a]) * inverse_side_;
    return u <= 0 ? 0 : std::min(std::uint32_t(u), n_[a] - 1);
  }
  std::uint32_t key(std::uint32_t x, std::uint32_t y, std::uint32_t z) const { return x + n_[0] * (y + n_[1] * z); }

  // The grid's origin, side and size.
  void choose_cubes() {
    std::array<double, 3> lo{}, hi{};
    for (int a = 0; a < 3; ++a) lo[a] = boxes_.front().lo[a], hi[a] = boxes_.front().hi[a];
    std::vector<float> largest(boxes_.size());
    for (std::size_t b = 0; b < boxes_.size(); ++b) {
      float side = 0;
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], double(boxes_[b].lo[a])), hi[a] = std::max(hi[a], double(boxes_[b].hi[a]));
        side = std::max(side, boxes_[b].hi[a] - boxes_[b].lo[a]);
      }
      largest[b] = side;
    }
    const auto median = largest.begin() + std::ptrdiff_t(largest.size() / 2);
    std::nth_element(largest.begin(), median, largest.end());
    const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
    // At most kMaxCubes an axis (so that the cubes are numbered in 32 bits), at least one.
    double side = std::max({double(*median), extent / kMaxCubes, std::numeric_limits<double>::min()});
    origin_ = lo;
    for (;; side *= 2) {
      inverse_side_ = 1 / side;
      for (int a = 0; a < 3; ++a) n_[a] = std::uint32_t(std::clamp(std::floor((hi[a] - lo[a]) * inverse_side_) + 1, 1.0, kMaxCubes));
      if (entries() <= kEntriesPerBox * double(boxes_.size()) || n_ == std::array<std::uint32_t, 3>{1, 1, 1}) return;
    }
  }
  static constexpr double kMaxCubes = 1000;

  // How many cubes the boxes are in, all told.
  double entries() const {
    double n = 0;
    for (const FloatBox& b : boxes_) {
      double cubes = 1;
      for (int a = 0; a < 3; ++a) cubes *= double(cube(a, b.hi[a]) - cube(a, b.lo[a]) + 1);
      n += cubes;
    }
    return n;
  }

  // A stable radix sort on the cube, 11 bits at a time: the boxes stay in order within a cube.
  void sort_by_cube(std::vector<std::uint64_t>& entries) const {
    const std::uint64_t cubes = std::uint64_t(n_[0]) * n_[1] * n_[2];
    std::vector<std::uint64_t> next(entries.size());
    for (int shift = 32; shift < 64 && (cubes - 1) >> (shift - 32) != 0; shift += 11) {
      std::array<std::uint32_t, 2049> start{};
      for (const auto e : entries) ++start[(e >> shift & 0x7ff) + 1];
      for (std::size_t d = 1; d < start.size(); ++d) start[d] += start[d - 1];
      for (const auto e : entries) next[start[e >> shift & 0x7ff]++] = e;
      entries.swap(next);
    }
  }

  const std::vector<FloatBox>& boxes_;
  std::array<double, 3> origin_{};
  double inverse_side_ = 1;
  std::array<std::uint32_t, 3> n_{1, 1, 1};
  std::vector<std::array<std::uint32_t, 3>> lower_;  // per box: the cube of its lower corner
  std::vector<std::uint32_t> boxes_in_cubes_;         // the entries' boxes, cube by cube
  std::vector<std::uint32_t> run_start_, run_cube_;   // per run: its first entry, its cube's number
};

}  // namespace cutcell::geometry::detail
