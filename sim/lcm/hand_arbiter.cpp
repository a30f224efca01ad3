// The hand's script / live / hold state machine (hand_arbiter.hpp).
#include "swarm_teleop/sim/lcm/hand_arbiter.hpp"

#include <algorithm>

#include "swarm_teleop/sim/human_hand.hpp"
#include "swarm_teleop/sim/lcm/bridge_traffic.hpp"

namespace swarm_teleop {
namespace sim {

const char* toString(HandMode mode) {
  switch (mode) {
    case HandMode::kScript: return "script";
    case HandMode::kLive: return "live";
    case HandMode::kHold: return "hold";
  }
  return "?";
}

HandArbiter::HandArbiter(double timeout_s, double workspace_half_edge_m) : timeout_s_(timeout_s) {
  // The device workspace, within the hand model's own target range.
  limits_.max_abs_m = std::min(workspace_half_edge_m, 0.2);
}

core::Rejection HandArbiter::receive(const lcm::ReceiveBuffer* rbuf, double now_s) {
  const core::Rejection r = takeCommand<swarm_teleop_lcm::hand_target_t>(
      rbuf, now_s, &inbox_,
      [this](const swarm_teleop_lcm::hand_target_t& m, links::HandTarget* t) { return links::fromLcm(m, limits_, t); });
  countRejection(r, &counts_.rejected, &counts_.last_rejection);
  return r;
}

HandMode HandArbiter::update(double now_s, HumanHand& hand) {
  HandMode mode = HandMode::kScript;
  if (inbox_.has() && inbox_.value().active) {
    mode = inbox_.fresh(now_s, timeout_s_) ? HandMode::kLive : HandMode::kHold;
  }
  if (mode != mode_) {
    if (mode == HandMode::kLive) ++counts_.overrides;
    if (mode == HandMode::kHold) ++counts_.timeouts;
    if (mode == HandMode::kScript) ++counts_.releases;
    mode_ = mode;
  }
  switch (mode) {
    case HandMode::kScript:
      hand.clearTargetOverride();
      break;
    case HandMode::kLive:
      // Validated on receipt (within the workspace, finite): cannot be refused here.
      hand.setTargetOverride(inbox_.value().target_m);
      ++counts_.live_steps;
      break;
    case HandMode::kHold:
      hand.setTargetOverride(core::Vec3::Zero());
      ++counts_.hold_steps;
      break;
  }
  return mode;
}

}  // namespace sim
}  // namespace swarm_teleop
