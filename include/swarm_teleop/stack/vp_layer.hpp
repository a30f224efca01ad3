// One UAV's VP layer (Section II-C/D, 150 Hz), composed once and used alike by vp_node and the
// scenario runner: the teleoperation command eq. (14) (core::VelocityCommand, fed by q(k) while
// the UAV is in the control set N_t), the VP integration eq. (10) with the inter-VP potentials
// (11) over its neighbours on G, the proximity term (10') over the VPs near it (its peers) and
// the obstacle potentials (12), and the feedback sample y_i = (x_dot_i, u^o_i) of eq. (15) while
// it is in the sensing set N_s.
//
// y_i is withheld while the UAV's own state (the position layer's tracker) is older than
// velocity_timeout_s: a stale x_dot_i would feed the master a velocity the UAV no longer has.
// The same state holds the VP on its leash (core/tracking_leash.hpp): u^t does not move the VP
// away from its UAV farther than the UAV follows. Before the first state the UAV is where it
// starts (with its VP); when the states stop, the last one is kept, so that the VP is held within
// the leash of where its UAV was last seen.
//
// Frames and units: NED world, SI; times in seconds on the loop's clock. Agent indices 0-based;
// the ids of the wire are core::UavId (id() = UavId::ofIndex(index)).
#pragma once

#include <cstdint>
#include <vector>

#include "swarm_teleop/core/haptic_feedback.hpp"
#include "swarm_teleop/core/obstacles.hpp"
#include "swarm_teleop/core/tracking_leash.hpp"
#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/core/velocity_command.hpp"
#include "swarm_teleop/core/vp_integrator.hpp"

namespace swarm_teleop {
namespace stack {

struct VpLayerParams {
  core::VpParams vp;                    ///< eq. (10)-(12); vp.dt_s is the step
  core::VelocityCommandParams teleop;   ///< eq. (14)
  core::TrackingLeashParams leash;      ///< u^t yields to the tracking error
  /// The UAV's state older than this withholds y_i [s], (0, 10]. Default 0.2.
  double velocity_timeout_s = 0.2;
  /// Throws core::ParamError naming the key.
  void validate() const;
};

struct VpLayerOutput {
  const core::VpState* state = nullptr;  ///< the VP after this step
  bool send_y = false;                   ///< y_i is due (in N_s, velocity fresh)
  core::HapticFeedbackSample y;          ///< valid when send_y (seq counts the ones sent)
};

class VpLayer {
 public:
  /// index: own agent index (0-based); start_ned_m: the VP's start (the UAV's);
  /// neighbours: N_i with desired distances; neighbour_start_ned_m: their VPs' starts (same
  /// order). Throws core::ParamError.
  VpLayer(const VpLayerParams& params, int index, const core::Vec3& start_ned_m,
          const std::vector<core::NeighbourSpec>& neighbours, const std::vector<core::Vec3>& neighbour_start_ned_m);

  /// Membership of N_t / N_s (the master's sets).
  void setSets(bool in_control, bool in_sensing) { in_control_ = in_control, in_sensing_ = in_sensing; }
  /// q(k) received at t_s [m, device frame mapped to NED]; used only in N_t. True when accepted.
  bool observeMasterCommand(double t_s, const core::Vec3& q_m);
  /// Neighbour k's VP position (k indexes neighbours()).
  void observeNeighbour(std::size_t k, const core::Vec3& p_ned_m) { neighbour_pos_.at(k) = p_ned_m; }
  /// The UAV's own tracked position x_i [m] and velocity x_dot_i [m/s] (NED, the position
  /// layer's tracker), known at t_s.
  void observeUav(double t_s, const core::Vec3& pos_ned_m, const core::Vec3& vel_ned_mps) {
    pos_ = pos_ned_m, vel_ = vel_ned_mps, vel_rx_s_ = t_s;
  }
  /// One step ending at t_s, among `obstacles` (the obstacle map) and the peers: the other VPs
  /// that may be within the proximity range, at their latest known positions (the team unit
  /// finds them with a spatial hash; a node keeps them in a PeerTable).
  const VpLayerOutput& step(double t_s, const std::vector<core::Obstacle>& obstacles,
                            const core::VpPeer* peers = nullptr, std::size_t n_peers = 0);

  bool inControl() const { return in_control_; }
  bool inSensing() const { return in_sensing_; }
  core::UavId id() const { return core::UavId::ofIndex(index_); }
  const core::VirtualPoint& vp() const { return vp_; }
  const core::VelocityCommand& command() const { return command_; }
  const core::TrackingLeash& leash() const { return leash_; }
  /// VP steps whose u^t the leash reduced.
  std::uint64_t leashSteps() const { return leash_steps_; }
  const std::vector<core::NeighbourSpec>& neighbours() const { return vp_.neighbours(); }
  std::uint64_t ySent() const { return y_seq_; }
  std::uint64_t yWithheld() const { return y_withheld_; }

 private:
  VpLayerParams p_;
  int index_;
  core::VirtualPoint vp_;
  core::VelocityCommand command_;
  core::TrackingLeash leash_;
  std::vector<core::Vec3> neighbour_pos_;
  bool in_control_ = true, in_sensing_ = true;
  core::Vec3 pos_ = core::Vec3::Zero(), vel_ = core::Vec3::Zero();
  double vel_rx_s_ = -1e300;
  std::uint64_t y_seq_ = 0, y_withheld_ = 0, leash_steps_ = 0;
  VpLayerOutput out_;
};

}  // namespace stack
}  // namespace swarm_teleop
