#include "swarm_teleop/core/operator_presence.hpp"

namespace swarm_teleop {
namespace core {

void OperatorPresenceParams::validate() const {
  requireInRange("device.release_s", release_s, 0.0, 10.0);
  requireInRange("device.release_damping_Nspm", release_damping_Nspm, 0.0, 1e3);
}

OperatorPresence::OperatorPresence() : OperatorPresence(OperatorPresenceParams{}) {}

OperatorPresence::OperatorPresence(const OperatorPresenceParams& params) : p_(params) { p_.validate(); }

void OperatorPresence::observe(double t_s, bool hand_on) {
  if (!hand_on && hand_on_) {
    off_since_s_ = t_s;
    counted_ = false;
  }
  hand_on_ = hand_on;
  if (!hand_on_ && !counted_ && t_s - off_since_s_ >= p_.release_s) {
    ++releases_;
    counted_ = true;
  }
}

bool OperatorPresence::engaged(double t_s) const {
  if (!p_.sensor || hand_on_) return true;
  return t_s - off_since_s_ < p_.release_s;
}

}  // namespace core
}  // namespace swarm_teleop
