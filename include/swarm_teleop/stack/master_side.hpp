// The master side of the teleoperation layer (Section II-D), composed once: the agent sets N_t
// and N_s, the haptic feedback aggregator of eq. (15) (and its variants) and PSPM with the
// control force of eq. (16), in the order every user runs them at each master tick:
//
//   the y_i received since the last tick -> y(k) = eq. (15) -> Pspm::update(t_k, q(t_k), y(k));
//   Pspm::sample(t, q) (q's extremes over [t_k, t_k+1)); tau = Pspm::force_N(q, q_dot), eq. (16);
//
// and the operator's presence (core/operator_presence.hpp): while nobody holds the device the
// master is disengaged, sends q(k) = 0 to the UAVs (command_m) and damps the device.
//
// The scenario runner and core_demo step it on the simulated device; pspm_master_node on the
// device state of its LCM link, at 2.5 kHz. What is not here: the device, the network and the
// node's own policy for a stale device state (it commands zero force).
//
// Frames and units: the device frame is mapped to NED (x North, y East, z Down), SI; times in
// seconds on the master's clock; UAVs by core::UavId.
#pragma once

#include <string>
#include <vector>

#include "swarm_teleop/core/agent_sets.hpp"
#include "swarm_teleop/core/haptic_feedback.hpp"
#include "swarm_teleop/core/operator_presence.hpp"
#include "swarm_teleop/core/pspm.hpp"
#include "swarm_teleop/core/uav_id.hpp"

namespace swarm_teleop {
namespace stack {

class MasterSide {
 public:
  /// Throws core::ParamError: the parameters, or the sets (ids 1-based in [1, N],
  /// "sets.control" / "sets.sensing"; N = feedback.num_agents).
  MasterSide(const core::PspmParams& pspm, const core::HapticFeedbackParams& feedback,
             const std::vector<int>& control_set, const std::vector<int>& sensing_set,
             const core::OperatorPresenceParams& presence = {});

  /// PSPM starts at time t_s with the device at q_m (ybar(0) = q(0), E(0)).
  void start(double t_s, const core::Vec3& q_m);
  bool started() const { return started_; }

  /// y_i of one UAV, received at t_s (the aggregator filters N_s, duplicates, order, staleness).
  core::ReceiveResult receive(double t_s, const core::HapticFeedbackSample& y);
  /// If a y_i came in since the last y(k): the new y(k) of eq. (15) and PSPM's update at
  /// (t_s, q(t_s)). True when PSPM was updated. Nothing before start().
  bool applyFeedback(double t_s, const core::Vec3& q_m);
  /// One master tick at t_s: applyFeedback, then PSPM's sample, then eq. (16), with the release
  /// damping while disengaged. Returns tau [N] (zero before start()).
  const core::Vec3& step(double t_s, const core::Vec3& q_m, const core::Vec3& qdot_mps);

  /// The presence signal at t_s (true: a hand holds the device).
  void observePresence(double t_s, bool hand_on) { presence_.observe(t_s, hand_on); }
  /// Whether the master is engaged at t_s.
  bool engaged(double t_s) const { return presence_.engaged(t_s); }
  /// The q(k) to send to the UAVs at t_s for the device at q_m: q_m while engaged, else zero.
  core::Vec3 command_m(double t_s, const core::Vec3& q_m) const {
    return engaged(t_s) ? q_m : core::Vec3(core::Vec3::Zero());
  }
  const core::OperatorPresence& presence() const { return presence_; }

  /// Both sets validated first, then applied together or not at all (throws core::ParamError).
  void setSets(const std::vector<int>& control, const std::vector<int>& sensing);
  /// The feedback form of eq. (15) (and, for kLeader, the leader's id; throws core::ParamError).
  void setFeedbackMode(core::FeedbackMode mode, core::UavId leader_id = core::UavId(1));

  const core::AgentSets& sets() const { return sets_; }
  const core::Pspm& pspm() const { return pspm_; }
  const core::HapticFeedbackAggregator& feedback() const { return feedback_; }
  int numUavs() const { return sets_.numAgents(); }
  /// The last y(k) handed to PSPM [m] (zero until the first).
  const core::Vec3& lastY_m() const { return y_last_; }
  /// The last tau of step() [N].
  const core::Vec3& force_N() const { return tau_; }

 private:
  core::AgentSets sets_;
  core::Pspm pspm_;
  core::HapticFeedbackAggregator feedback_;
  core::OperatorPresence presence_;
  bool started_ = false;
  core::Vec3 y_last_ = core::Vec3::Zero(), tau_ = core::Vec3::Zero();
};

}  // namespace stack
}  // namespace swarm_teleop
