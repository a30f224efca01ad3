// A uniform spatial hash of points: which points lie in the 27 cubic cells around a point.
//
// Used wherever a team-wide question needs only the near pairs: the proximity term's neighbour
// search (the team unit, stack/team.hpp) and the simulator's free-flight clearance.
// Two points closer than the cell edge along every axis always lie in neighbouring cells, so a
// pair closer than the cell edge is always found; farther pairs may or may not be visited.
//
// Cost linear in the number of points: build() hashes each point's cell into a table of at
// least 2N buckets and places the points bucket by bucket with a counting sort (O(N), no
// allocation once the capacity is reached); forEachNear() reads 27 buckets and keeps the points
// whose cell is exactly the one asked for (a bucket shared by other cells only costs a
// comparison, never hides a point).
// Frame: any; units: metres. Deterministic: visits follow the 27 offsets in a fixed order and,
// within a cell, increasing point index.
#pragma once

#include "swarm_teleop/core/common.hpp"

#include <cstdint>
#include <vector>

namespace swarm_teleop {
namespace core {

class SpatialHash {
 public:
  /// Hashes `pos_m` into cubes of edge `cell_m` (> 0). Returns false, hashing nothing, when a
  /// position is not finite or lies beyond 2^40 cells from the origin.
  bool build(const std::vector<Vec3>& pos_m, double cell_m);

  /// Calls f(j) for every point j (i itself included) in the 27 cells around point i of the
  /// last successful build().
  template <class F>
  void forEachNear(std::size_t i, F&& f) const {
    const Cell& c = cell_of_[i];
    for (std::int64_t dx = -1; dx <= 1; ++dx) {
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const Cell q{c.ix + dx, c.iy + dy, c.iz + dz};
          const std::size_t b = bucketOf(q);
          for (std::uint32_t k = start_[b]; k < start_[b + 1]; ++k) {
            const std::uint32_t j = order_[k];
            if (cell_of_[j] == q) f(static_cast<std::size_t>(j));
          }
        }
      }
    }
  }

  std::size_t size() const { return cell_of_.size(); }

 private:
  struct Cell {
    std::int64_t ix = 0, iy = 0, iz = 0;
    bool operator==(const Cell& o) const { return ix == o.ix && iy == o.iy && iz == o.iz; }
  };
  std::size_t bucketOf(const Cell& c) const;

  std::vector<Cell> cell_of_;          // the cell of each point
  std::vector<std::uint32_t> bucket_;  // the bucket of each point
  std::vector<std::uint32_t> start_;   // points of bucket b: order_[start_[b] .. start_[b+1])
  std::vector<std::uint32_t> order_;   // point indices, bucket by bucket, increasing within one
  std::size_t mask_ = 0;               // buckets - 1 (a power of two minus one)
};

}  // namespace core
}  // namespace swarm_teleop
