#pragma once
// Distinct positions and their ids (0, 1, ... in the order first seen), in an open-addressing
// table (IdTable, which takes other keys too): equal coordinates (-0.0 and 0.0 too) give the same
// id. For welding points by exact position: the corners of ASM surfaces (a sort of them all took 13 ms of a step's 22) and an
// input's corners into vertices (a hash map with a node per vertex: casting set read 22 -> 17 ms).
#include <cutcell/notation.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <utility>
#include <vector>

namespace cutcell {

// Distinct keys and their ids (0, 1, ... in the order first seen), in an open-addressing table at
// most half full. `Words` gives a key's words for the hash; keys compare with ==.
template <class Key, class Words>
class IdTable {
 public:
  explicit IdTable(std::size_t expected) {
    std::size_t n = 16;
    while (n < 2 * expected) n *= 2;  // at most half full
    slots_.assign(n, 0);
    mask_ = n - 1;
    keys_.reserve(expected);
  }

  // The id of k, a new one if k is new.
  std::uint32_t insert(const Key& k) {
    if (2 * (keys_.size() + 1) > slots_.size()) {  // grow: re-enter every key
      IdTable bigger(2 * keys_.size() + 2);
      for (const auto& q : keys_) bigger.insert(q);
      *this = std::move(bigger);
    }
    for (std::size_t s = slot_of(k);; s = (s + 1) & mask_) {
      if (slots_[s] == 0) {
        keys_.push_back(k);
        slots_[s] = std::uint32_t(keys_.size());
        return slots_[s] - 1;
      }
      if (keys_[slots_[s] - 1] == k) return slots_[s] - 1;
    }
  }

  // The id of k, or kNone.
  std::uint32_t find(const Key& k) const {
    for (std::size_t s = slot_of(k);; s = (s + 1) & mask_) {
      if (slots_[s] == 0) return kNone;
      if (keys_[slots_[s] - 1] == k) return slots_[s] - 1;
    }
  }

  std::uint32_t size() const { return std::uint32_t(keys_.size()); }
  const Key& key(std::uint32_t id) const { return keys_[id]; }
  // The keys by id, as first entered, handed over (the table is spent).
  std::vector<Key> release() && { return std::move(keys_); }
  static constexpr std::uint32_t kNone = 0xffffffffu;

 private:
  // The words mixed in one after another, then a full avalanche (MurmurHash3's finaliser): the
  // slot is the hash's low bits, and without it those depended on few bits of the last word (an
  // STL's float corners, as doubles, have 29 low bits zero): 2.9 probes an insert for the
  // pulley's corners at a fifth full, 1.1 with it (their 150,000 inserts 2.2 -> 1.4 ms).
  std::size_t slot_of(const Key& k) const {
    std::uint64_t h = 0x9e3779b97f4a7c15ull;
    for (const std::uint64_t b : Words{}(k)) {
      h = (h ^ b) * 0xbf58476d1ce4e5b9ull;
      h ^= h >> 31;
    }
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ull;
    h ^= h >> 33;
    return std::size_t(h) & mask_;
  }

  std::vector<std::uint32_t> slots_;  // id + 1, 0 = empty
  std::vector<Key> keys_;
  std::size_t mask_ = 0;
};

// A position's words: its coordinates' bits, -0.0 as 0.0 (which == takes as equal).
struct PositionWords {
  std::array<std::uint64_t, 3> operator()(const Vec3& p) const {
    std::array<std::uint64_t, 3> w{};
    for (int a = 0; a < 3; ++a) {
      const double x = p[a] + 0.0;
      std::memcpy(&w[a], &x, sizeof x);
    }
    return w;
  }
};

using PositionTable = IdTable<Vec3, PositionWords>;

}  // namespace cutcell
