// Reproducible random streams from one scenario seed: every random process of a run (a UAV's
// IMU, its mocap, its wind, each direction of its network link) draws from its own stream, so
// adding a UAV or a part leaves the others' draws unchanged. Shared by the simulator, the
// scenario runner and the link emulator node, which must agree stream for stream.
#pragma once

#include <cstdint>

namespace swarm_teleop {
namespace core {

/// An independent, reproducible random-stream seed for part `part` and index `index` (e.g. a
/// UAV) from one scenario seed (splitmix64 finaliser), so that adding a UAV or a part does not
/// change the others' streams. Used by the plant, the scenario runner and the link emulator alike.
inline std::uint64_t deriveSeed(std::uint64_t seed, std::uint64_t part, std::uint64_t index) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (1 + part * 4099 + index * 7919);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// Stream parts of deriveSeed (one per random process of the simulation).
enum SeedStream : std::uint64_t {
  kImuStream = 1, kMocapStream = 2, kWindStream = 3, kDownlinkStream = 4, kUplinkStream = 5,
  kTeamStream = 6  ///< a UAV's VP to the rest of the team (link_emulator_node)
};

}  // namespace core
}  // namespace swarm_teleop
