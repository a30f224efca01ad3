// A uniform spatial hash of points: which points lie in the 27 cubic cells around a point.
//
// Used where a team-wide question needs only near pairs: the free-flight shortcut's clearance
// (free_flight_clearance.hpp).
// Two points closer than the cell edge along every axis always lie in neighbouring cells, so a
// pair closer than the cell edge is always found; farther pairs may or may not be visited.
//
// Cost: build() sorts (cell key, index) pairs, O(N log N), no allocation once the capacity is
// reached; forEachNear() does 27 binary searches. Keys pack three 21-bit cell indices; cells
// that alias (indices 2^21 apart) only add candidates, never hide one.
// Frame: any; units: metres. Deterministic: visits follow the sorted (key, index) order.
#pragma once

#include "swarm_teleop/core/common.hpp"

#include <cstdint>
#include <utility>
#include <vector>

namespace swarm_teleop {
namespace sim {

class SpatialHash {
 public:
  /// Hashes `pos_m` into cubes of edge `cell_m` (> 0). Returns false, hashing nothing, when a
  /// position is not finite or lies beyond 2^40 cells from the origin.
  bool build(const std::vector<core::Vec3>& pos_m, double cell_m);

  /// Calls f(j) for every point j (i itself included) in the 27 cells around point i of the
  /// last successful build().
  template <class F>
  void forEachNear(std::size_t i, F&& f) const {
    const Cell& c = cell_of_[i];
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const std::uint64_t key = pack(c.ix + dx, c.iy + dy, c.iz + dz);
          for (auto it = lowerBound(key); it != sorted_.end() && it->first == key; ++it) {
            f(static_cast<std::size_t>(it->second));
          }
        }
      }
    }
  }

 private:
  struct Cell {
    std::int64_t ix = 0, iy = 0, iz = 0;
  };
  using Entry = std::pair<std::uint64_t, std::uint32_t>;  // (cell key, point index)
  static std::uint64_t pack(std::int64_t ix, std::int64_t iy, std::int64_t iz);
  std::vector<Entry>::const_iterator lowerBound(std::uint64_t key) const;

  std::vector<Cell> cell_of_;
  std::vector<Entry> sorted_;
};

}  // namespace sim
}  // namespace swarm_teleop
