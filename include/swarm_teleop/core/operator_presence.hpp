// The operator's presence at the haptic device (the deadman input of a teleoperation console):
// whether a hand holds the device, from a presence signal (the device's button, a foot pedal or
// a grip sensor; in the simulator, the hand model). An addition of this project to the paper's
// master side (docs/equations.md, "Operator presence").
//
// Why: with K_f = 0 (Section III-D) nothing holds a released device still, and q(k) of a free
// device keeps teledriving the team through eq. (14). Under a network delay the released device
// is in a loop with its own delayed image: tau of (16) pulls q toward ybar(k), the team's
// velocity fed back through (15) one round trip late, and the device swings across its workspace
// (about 1 Hz in the Monte Carlo campaign at 200-240 ms of delay). PSPM keeps that loop passive
// (E(k) >= 0, (17)) but not still: the reservoir recycles what B dissipates, so the swing is
// sustained, and the team is driven back and forth at up to lambda times the workspace, faster
// than the UAVs can follow their VPs (docs/reliability.md).
//
// The rule: the master is engaged while the hand is on the device, and stays engaged for
// release_s after it leaves (a hand readjusting its grip). Disengaged, the master sends q(k) = 0
// to the UAVs (u^t of eq. (14) decays to zero through H and the team hovers, as for a stale
// device) and adds the damping -B_r q_dot to eq. (16), so that the device comes to rest. The
// damping only dissipates, and PSPM does not harvest it (D_min counts B alone): the master stays
// passive, (17) holds. Engagement resumes at once when the hand comes back; q(k) then ramps in
// through H.
//
// Without a presence sensor (sensor = false) the master is always engaged: the paper's master.
//
// Times in seconds on the master's clock; damping in N s/m.
#pragma once

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {

struct OperatorPresenceParams {
  /// Whether the device reports the operator's presence. false: always engaged (the paper).
  bool sensor = true;
  /// How long the hand may be off before the master disengages [s], [0, 10]. Default 0.05 s.
  double release_s = 0.05;
  /// B_r added to eq. (16) while disengaged [N s/m], [0, 1e3]. Default 20 N s/m: the 0.25 kg
  /// device and K = 100 N/m become overdamped (zeta ~ 2.3).
  double release_damping_Nspm = 20.0;
  /// Throws ParamError naming "device.<key>".
  void validate() const;
};

class OperatorPresence {
 public:
  OperatorPresence();
  explicit OperatorPresence(const OperatorPresenceParams& params);  ///< validates

  /// The presence signal at t_s: true while a hand holds the device.
  void observe(double t_s, bool hand_on);
  /// Whether the master is engaged at t_s (see the header).
  bool engaged(double t_s) const;

  const OperatorPresenceParams& params() const { return p_; }
  /// Times the master disengaged (releases seen beyond release_s).
  std::uint64_t releases() const { return releases_; }

 private:
  OperatorPresenceParams p_;
  bool hand_on_ = true;
  double off_since_s_ = 0.0;
  bool counted_ = false;
  std::uint64_t releases_ = 0;
};

}  // namespace core
}  // namespace swarm_teleop
