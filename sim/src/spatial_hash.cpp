#include "swarm_teleop/sim/spatial_hash.hpp"

#include <algorithm>
#include <cmath>

namespace swarm_teleop {
namespace sim {

namespace {
constexpr double kMaxCells = 1099511627776.0;  // 2^40: cell indices stay exact in an int64
}  // namespace

std::uint64_t SpatialHash::pack(std::int64_t ix, std::int64_t iy, std::int64_t iz) {
  const auto bits = [](std::int64_t i) { return static_cast<std::uint64_t>(i) & 0x1FFFFFu; };
  return (bits(ix) << 42) | (bits(iy) << 21) | bits(iz);
}

std::vector<SpatialHash::Entry>::const_iterator SpatialHash::lowerBound(std::uint64_t key) const {
  return std::lower_bound(sorted_.begin(), sorted_.end(), Entry{key, 0u});
}

bool SpatialHash::build(const std::vector<core::Vec3>& pos_m, double cell_m) {
  cell_of_.clear();
  sorted_.clear();
  if (!(cell_m > 0.0) || pos_m.size() > 0xFFFFFFFFu) return false;
  cell_of_.resize(pos_m.size());
  sorted_.resize(pos_m.size());
  for (std::size_t i = 0; i < pos_m.size(); ++i) {
    const core::Vec3 q = pos_m[i] / cell_m;
    if (!core::allFinite(q) || q.cwiseAbs().maxCoeff() > kMaxCells) {
      cell_of_.clear();
      sorted_.clear();
      return false;
    }
    Cell& c = cell_of_[i];
    c.ix = static_cast<std::int64_t>(std::floor(q.x()));
    c.iy = static_cast<std::int64_t>(std::floor(q.y()));
    c.iz = static_cast<std::int64_t>(std::floor(q.z()));
    sorted_[i] = Entry{pack(c.ix, c.iy, c.iz), static_cast<std::uint32_t>(i)};
  }
  std::sort(sorted_.begin(), sorted_.end());
  return true;
}

}  // namespace sim
}  // namespace swarm_teleop
