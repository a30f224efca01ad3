#include "swarm_teleop/core/spatial_hash.hpp"

#include <cmath>

namespace swarm_teleop {
namespace core {

namespace {
constexpr double kMaxCells = 1099511627776.0;  // 2^40: cell indices stay exact in an int64
}  // namespace

std::size_t SpatialHash::bucketOf(const Cell& c) const {
  // Three large odd multipliers (Teschner et al.'s spatial hashing), mixed in 64 bits.
  const std::uint64_t h = static_cast<std::uint64_t>(c.ix) * 73856093ull ^
                          static_cast<std::uint64_t>(c.iy) * 19349663ull ^
                          static_cast<std::uint64_t>(c.iz) * 83492791ull;
  return static_cast<std::size_t>((h ^ (h >> 29)) & mask_);
}

bool SpatialHash::build(const std::vector<Vec3>& pos_m, double cell_m) {
  cell_of_.clear();
  bucket_.clear();
  order_.clear();
  start_.assign(2, 0);
  mask_ = 0;
  const std::size_t n = pos_m.size();
  if (!(cell_m > 0.0) || n > 0x7FFFFFFFu) return false;
  cell_of_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 q = pos_m[i] / cell_m;
    if (!allFinite(q) || q.cwiseAbs().maxCoeff() > kMaxCells) {
      cell_of_.clear();
      return false;
    }
    cell_of_[i] = Cell{static_cast<std::int64_t>(std::floor(q.x())), static_cast<std::int64_t>(std::floor(q.y())),
                       static_cast<std::int64_t>(std::floor(q.z()))};
  }
  std::size_t buckets = 1;
  while (buckets < 2 * n) buckets <<= 1;
  mask_ = buckets - 1;
  // Counting sort of the points by bucket: count, prefix sums, then place in index order.
  start_.assign(buckets + 1, 0);
  bucket_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    bucket_[i] = static_cast<std::uint32_t>(bucketOf(cell_of_[i]));
    ++start_[bucket_[i] + 1];
  }
  for (std::size_t b = 0; b < buckets; ++b) start_[b + 1] += start_[b];
  order_.resize(n);
  for (std::size_t i = 0; i < n; ++i) order_[start_[bucket_[i]]++] = static_cast<std::uint32_t>(i);
  for (std::size_t b = buckets; b > 0; --b) start_[b] = start_[b - 1];  // undo the placement's shift
  start_[0] = 0;
  return true;
}

}  // namespace core
}  // namespace swarm_teleop
