// One UAV's position layer (Section III-C, the on-board computer's 120 Hz outer loop), composed
// once and used alike by position_node and the scenario runner: the motion-capture tracker
// (core::MocapTracker: x, x_dot, x_ddot from the poses, predicted over the known latency), the
// VP reference and eqs. (7)-(8).
//
// VP hold: a reference older than vp_timeout_s (the VP loop or its link is silent) is replaced
// by a hold of its last position with zero velocity and acceleration, until a fresh one
// arrives (counted in vpHoldSteps()). Before the tracker has two poses there is nothing to
// control with: step() gives no setpoint (the Safe Module then waits, or holds).
//
// Frames and units: NED world, SI; times in seconds on the loop's clock.
#pragma once

#include <cstdint>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/mocap_tracker.hpp"
#include "swarm_teleop/core/position_control.hpp"

namespace swarm_teleop {
namespace stack {

struct PositionLayerParams {
  core::PositionControlParams control;
  core::MocapTrackerParams tracker;
  /// A VP reference older than this is held [s], (0, 10]. 0.2 = 30 periods of the 150 Hz VP loop.
  double vp_timeout_s = 0.2;
  /// Throws core::ParamError naming the key ("position_layer.vp_timeout_s", ...).
  void validate() const;
};

struct PositionLayerOutput {
  bool valid = false;               ///< false: no setpoint (no mocap yet)
  core::AttitudeSetpoint setpoint;  ///< eqs. (7)-(8)
  bool holding = false;             ///< the VP reference is stale: holding its last position
  core::UavState state;             ///< the tracked state (x, x_dot; roll, pitch, yaw of the pose)
};

class PositionLayer {
 public:
  /// start_ned_m: the reference before the first VP (the UAV's start). Throws core::ParamError.
  PositionLayer(const PositionLayerParams& params, const core::Vec3& start_ned_m);

  /// A pose sampled at stamp_s [s]; false (not used) when the tracker rejects it.
  bool observeMocap(double stamp_s, const core::Vec3& pos_ned_m, const core::Vec3& rpy_rad);
  /// A valid VP reference received at t_s.
  void observeReference(double t_s, const core::PositionReference& ref);
  const PositionLayerOutput& step(double t_s);

  void setGains(const core::Vec3& kp_p, const core::Vec3& kd_p) { control_.setGains(kp_p, kd_p); }

  const core::MocapTracker& tracker() const { return tracker_; }
  const PositionLayerOutput& output() const { return out_; }
  const core::PositionController& controller() const { return control_; }
  std::uint64_t vpHoldSteps() const { return vp_holds_; }
  std::uint64_t noMocapSteps() const { return no_mocap_; }

 private:
  PositionLayerParams p_;
  core::PositionController control_;
  core::MocapTracker tracker_;
  core::PositionReference ref_;
  core::Vec3 rpy_rad_ = core::Vec3::Zero();
  double ref_rx_s_ = -1e300;
  PositionLayerOutput out_;
  std::uint64_t vp_holds_ = 0, no_mocap_ = 0;
};

}  // namespace stack
}  // namespace swarm_teleop
