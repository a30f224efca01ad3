// The other VPs of the team as one UAV's VP layer knows them across a network: the newest
// position of each (by agent index), when it arrived, and what the VP does when that data is stale
// or lost. The nodes' counterpart of the team unit's exchange (team.hpp): vp_node fills it from the
// team topic, feeds the neighbours on G to eq. (11) and hands the peers within reach to the
// proximity term (10').
//
// The policy (docs/architecture.md, "The team exchange"):
//   * before a peer's first message it sits where it starts (the formation's undeformed shape
//     placed at the start), as the team unit assumes at the first step;
//   * a message older than the newest one of its sender (a sequence number at most
//     kReorderWindow behind) is late or repeated, and is dropped (counted stale); a larger step
//     back is a restarted sender, accepted;
//   * a peer silent for longer than stale_s is kept where it was last heard: its position loop
//     holds its last VP when its VP stream stops (stack/position_layer.hpp's VP hold), so that is
//     where its UAV stays. It goes on repelling (10') and attracting ((11) on G) from there, and
//     each step with such a peer within reach is counted (staleSteps), for the diagnostics.
//
// Indices are 0-based agent indices (the UAV core::UavId::ofIndex(i)). Frames and units: NED world, SI;
// times in seconds on the receiver's clock.
#pragma once

#include <cstdint>
#include <vector>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/vp_integrator.hpp"

namespace swarm_teleop {
namespace stack {

struct PeerTableParams {
  /// A peer silent this long is stale [s], (0, 60]. Default 0.2 s: 30 periods of the 150 Hz VP loop.
  double stale_s = 0.2;
  /// Throws core::ParamError naming "team.peer_stale_s".
  void validate() const;
};

class PeerTable {
 public:
  static constexpr std::uint64_t kReorderWindow = 1000;

  /// own_index: the table's owner (never a peer of itself); start_ned_m: every agent's start
  /// (size N). Throws core::ParamError.
  PeerTable(const PeerTableParams& params, int own_index, const std::vector<core::Vec3>& start_ned_m);

  /// Peer `index`'s VP position p_ned_m with its sender's sequence number, received at t_s.
  /// Returns the rejection: kMalformed (its own index, out of [0, N)), kNonFinite / kOutOfRange
  /// (a position that is not finite or beyond 1e6 m), kStale (late or repeated), kNone (taken).
  core::Rejection observe(double t_s, int index, std::uint64_t seq, const core::Vec3& p_ned_m);

  /// The latest known position of agent `index` (its start before any message).
  const core::Vec3& position(int index) const { return pos_[static_cast<std::size_t>(index)]; }
  /// Whether agent `index` was heard within stale_s of t_s.
  bool fresh(double t_s, int index) const;

  /// The peers within reach_m of p_ned_m (every agent but the owner), at their latest known
  /// positions: what VpLayer::step takes. Allocation-free once warm; counts a stale step.
  const std::vector<core::VpPeer>& near(double t_s, const core::Vec3& p_ned_m, double reach_m);

  int size() const { return static_cast<int>(pos_.size()); }
  const core::InputHealth& health() const { return health_; }
  /// near() calls with at least one stale peer within reach.
  std::uint64_t staleSteps() const { return stale_steps_; }
  /// Peers never heard (those still at their starts).
  int unheard() const;

 private:
  PeerTableParams p_;
  int own_;
  std::vector<core::Vec3> pos_;
  std::vector<double> rx_s_;
  std::vector<std::uint64_t> seq_;
  std::vector<unsigned char> heard_;
  std::vector<core::VpPeer> near_;
  core::InputHealth health_;
  std::uint64_t stale_steps_ = 0;
};

}  // namespace stack
}  // namespace swarm_teleop
