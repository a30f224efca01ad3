// Who sets the simulated hand's target (HAND_TARGET on links.device(), hand_target_t), decided
// at each device tick on simulation time [s]; targets in the device frame [m]:
//   kScript  no HAND_TARGET accepted yet, or the newest one has active = 0: the scenario's
//            scripted hand (unattended flights are unchanged);
//   kLive    the newest accepted one has active = 1 and is at most timeout_s (default 0.5 s of
//            simulation time) old: its target (HumanHand::setTargetOverride);
//   kHold    it went stale while active: the hand holds the device centre q = 0 -- with the
//            paper's position-to-velocity mapping a centred device commands zero velocity, so a
//            dead operator program stops the swarm instead of handing it back to a script that
//            may be anywhere in its motion. Left by a fresh target (kLive) or active = 0.
// Accepted targets are within the device workspace (|.| <= min(device.half_edge_m, 0.2 m) per
// axis: the hand model's own range), finite, with active 0 / 1 and an increasing seq; others
// are rejected and counted (counts().rejected, inbox().health()), never applied.
#pragma once

#include <cstdint>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"

namespace lcm {
struct ReceiveBuffer;
}  // namespace lcm

namespace swarm_teleop {
namespace sim {

class HumanHand;

/// Who sets the simulated hand's target (see the header comment).
enum class HandMode { kScript, kLive, kHold };
const char* toString(HandMode mode);

struct HandArbiterCounts {
  std::uint64_t rejected = 0;       ///< HAND_TARGET messages rejected (all reasons)
  core::Rejection last_rejection = core::Rejection::kNone;
  std::uint64_t overrides = 0;      ///< entries into kLive (the script overridden)
  std::uint64_t timeouts = 0;       ///< kLive -> kHold (HAND_TARGET went stale)
  std::uint64_t releases = 0;       ///< kLive / kHold -> kScript (active = 0 received)
  std::uint64_t live_steps = 0;     ///< device steps in kLive
  std::uint64_t hold_steps = 0;     ///< device steps in kHold
};

class HandArbiter {
 public:
  /// timeout_s: HAND_TARGET staleness [s, simulation time]; workspace_half_edge_m: the device
  /// workspace's half edge [m].
  HandArbiter(double timeout_s, double workspace_half_edge_m);

  /// A HAND_TARGET payload received at simulation time now_s [s]: decoded, validated, kept when
  /// accepted. Returns the verdict (a rejection is counted).
  core::Rejection receive(const lcm::ReceiveBuffer* rbuf, double now_s);
  /// The device tick at now_s [s]: chooses the mode, counts it, and sets `hand`'s target.
  HandMode update(double now_s, HumanHand& hand);

  /// The mode of the last update() (kScript before the first).
  HandMode mode() const { return mode_; }
  const links::Inbox<links::HandTarget>& inbox() const { return inbox_; }
  const links::HandTargetLimits& limits() const { return limits_; }
  const HandArbiterCounts& counts() const { return counts_; }

 private:
  double timeout_s_;
  links::HandTargetLimits limits_;
  links::Inbox<links::HandTarget> inbox_;
  HandMode mode_ = HandMode::kScript;
  HandArbiterCounts counts_;
};

}  // namespace sim
}  // namespace swarm_teleop
