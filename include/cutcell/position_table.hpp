#pragma once
// Distinct positions and their ids (0, 1, ... in the order first seen), in an open-addressing
// table: equal coordinates (-0.0 and 0.0 too) give the same id. For welding points by exact
// position: the corners of ASM surfaces (a sort of them all took 13 ms of a step's 22) and an
// input's corners into vertices (a hash map with a node per vertex: casting set read 22 -> 17 ms).
#include <cutcell/notation.hpp>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <utility>
#include <vector>

namespace cutcell {

class PositionTable {
 public:
  explicit PositionTable(std::size_t expected) {
    std::size_t n = 16;
    while (n < 2 * expected) n *= 2;  // at most half full
    slots_.assign(n, 0);
    mask_ = n - 1;
    positions_.reserve(expected);
  }

  // The id of p, a new one if p is new.
  std::uint32_t insert(const Vec3& p) {
    if (2 * (positions_.size() + 1) > slots_.size()) {  // grow: re-enter every position
      PositionTable bigger(2 * positions_.size() + 2);
      for (const auto& q : positions_) bigger.insert(q);
      *this = std::move(bigger);
    }
    for (std::size_t s = slot_of(p);; s = (s + 1) & mask_) {
      if (slots_[s] == 0) {
        positions_.push_back(p);
        slots_[s] = std::uint32_t(positions_.size());
        return slots_[s] - 1;
      }
      if (positions_[slots_[s] - 1] == p) return slots_[s] - 1;
    }
  }

  // The id of p, or kNone.
  std::uint32_t find(const Vec3& p) const {
    for (std::size_t s = slot_of(p);; s = (s + 1) & mask_) {
      if (slots_[s] == 0) return kNone;
      if (positions_[slots_[s] - 1] == p) return slots_[s] - 1;
    }
  }

  std::uint32_t size() const { return std::uint32_t(positions_.size()); }
  // The positions by id, as first entered, handed over (the table is spent).
  std::vector<Vec3> release() && { return std::move(positions_); }
  static constexpr std::uint32_t kNone = 0xffffffffu;

 private:
  std::size_t slot_of(const Vec3& p) const {
    std::uint64_t h = 0x9e3779b97f4a7c15ull;
    for (double x : p) {
      x += 0.0;  // -0.0 hashes as 0.0
      std::uint64_t b;
      std::memcpy(&b, &x, sizeof b);
      h = (h ^ b) * 0xbf58476d1ce4e5b9ull;
      h ^= h >> 31;
    }
    return std::size_t(h) & mask_;
  }

  std::vector<std::uint32_t> slots_;  // id + 1, 0 = empty
  std::vector<Vec3> positions_;
  std::size_t mask_ = 0;
};

}  // namespace cutcell
