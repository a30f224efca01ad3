// One UAV's whole flight stack in one process: the four layers (vp_layer.hpp, position_layer.hpp,
// safe_layer.hpp, attitude_layer.hpp) and the in-process wiring between them, as the nodes wire
// them over ROS topics (Fig. 5):
//
//   VP layer (150 Hz) --reference--> position layer (120 Hz) --setpoint--> Safe Module (250 Hz)
//     --safe setpoint, motors_enabled--> attitude layer (500 Hz) --> rotor forces
//   the position layer's tracked velocity --> VP layer (y_i); the attitude layer's IMU
//   age, attitude estimate and rotor fault --> Safe Module (the heartbeat)
//
// Clock: the caller hands every layer times that went through clockNow() (and sensor stamps
// through clockStamp()): one core::MonotonicClock for the whole stack, so a clock that jumps back
// (simulated time restarted) cannot stall a layer's timers; the jump goes to the Safe Module as
// its kClockJump verdict.
//
// Each layer's inputs come from its step function's arguments or from the layer before it,
// delivered at once (the runner's in-process "topics"). The motion capture goes to both layers
// that read it (observeMocap): the position loop's tracker and the Safe Module's own, which must
// still see the UAV when the position loop is dead. The caller owns the schedule, the sensors
// and the faults: it calls the steps at their rates and may withhold or corrupt what flows
// between them (the scenario runner's `faults`; a dead position process: stopPosition). N of
// them make the team (team.hpp), which the scenario runner and core_demo fly; the nodes run the
// same layers one per node or all four in uav_stack_node.
#pragma once

#include <cstdint>
#include <cmath>
#include <vector>

#include "swarm_teleop/core/monotonic_clock.hpp"
#include "swarm_teleop/stack/attitude_layer.hpp"
#include "swarm_teleop/stack/position_layer.hpp"
#include "swarm_teleop/stack/safe_layer.hpp"
#include "swarm_teleop/stack/vp_layer.hpp"

namespace swarm_teleop {
namespace stack {

struct UavStackParams {
  VpLayerParams vp;
  PositionLayerParams position;
  SafeLayerParams safe;
  AttitudeLayerParams attitude;
};

struct UavStack {
  /// index: 0-based agent index; start_ned_m: where the UAV and its VP start; neighbours on G
  /// with their VPs' starts. Throws core::ParamError.
  UavStack(const UavStackParams& params, int index, const core::Vec3& start_ned_m,
           const std::vector<core::NeighbourSpec>& neighbours, const std::vector<core::Vec3>& neighbour_start_ned_m)
      : vp(params.vp, index, start_ned_m, neighbours, neighbour_start_ned_m),
        position(params.position, start_ned_m),
        safe(params.safe),
        attitude(params.attitude),
        clock(params.safe.module.clock_jump_tolerance_s) {}

  /// The stack's monotonic time for the caller's clock reading t_s [s].
  double clockNow(double t_s) {
    const auto before = clock.jumps();
    const double t = clock.toInternal(t_s);
    if (clock.jumps() != before) safe.observeClockJump(t);
    return t;
  }
  /// A sensor stamp taken on the same clock, on the stack's time.
  double clockStamp(double stamp_s) const { return clock.shift(stamp_s); }

  /// A motion-capture pose sampled at stamp_s (the stack's clock, clockStamp) and received at
  /// t_s: to the position layer's tracker (unless its process is down) and to the Safe Module's.
  void observeMocap(double t_s, double stamp_s, const core::Vec3& pos_ned_m, const core::Vec3& rpy_rad) {
    if (position_up_) position.observeMocap(stamp_s, pos_ned_m, rpy_rad);
    safe.observeMocap(t_s, stamp_s, pos_ned_m, rpy_rad);
  }

  /// The position layer's process dies (a fault): it reads nothing and gives no setpoint until
  /// restartPosition. The other layers run on, as in the nodes.
  void stopPosition() { position_up_ = false; }
  /// A fresh position layer starts (no memory), its reference at reference_ned_m.
  void restartPosition(const PositionLayerParams& params, const core::Vec3& reference_ned_m) {
    position = PositionLayer(params, reference_ned_m);
    position_up_ = true;
  }
  bool positionUp() const { return position_up_; }

  /// The VP step among the obstacles and the peers (the other VPs that may be within the
  /// proximity range); its state becomes the position layer's reference.
  const VpLayerOutput& stepVp(double t_s, const std::vector<core::Obstacle>& obstacles,
                              const core::VpPeer* peers = nullptr, std::size_t n_peers = 0) {
    const VpLayerOutput& o = vp.step(t_s, obstacles, peers, n_peers);
    const core::VpState& v = *o.state;
    position.observeReference(t_s, core::PositionReference{v.p_ned_m, v.dp_ned_mps, v.ddp_ned_mps2});
    return o;
  }
  /// The position step; its tracked position and velocity go to the VP layer. The setpoint is returned for
  /// the caller to deliver (deliverSetpoint) or to withhold. While the position process is down
  /// there is no setpoint (valid false).
  const PositionLayerOutput& stepPosition(double t_s) {
    if (!position_up_) return down_output_;
    const PositionLayerOutput& o = position.step(t_s);
    if (o.valid) vp.observeUav(t_s, o.state.pos_ned_m, o.state.vel_ned_mps);
    return o;
  }
  void deliverSetpoint(double t_s, const core::AttitudeSetpoint& sp) { safe.observeSetpoint(t_s, sp); }
  /// The Safe Module step; a published safe setpoint goes to the attitude layer.
  const SafeLayerOutput& stepSafe(double t_s) {
    const SafeLayerOutput& o = safe.step(t_s);
    if (o.publish) attitude.observeSetpoint(t_s, o.out.setpoint, o.out.motors_enabled);
    return o;
  }
  /// The attitude step on the newest IMU; every heartbeat_divider-th step, the heartbeat: the
  /// IMU's age, the attitude estimate and a lost rotor go to the Safe Module, as attitude_node's
  /// heartbeat message carries them.
  const AttitudeLayerOutput& stepAttitude(double t_s, const ImuReading& imu) {
    const core::MocapTracker& tr = position.tracker();
    const AttitudeLayerOutput& o = attitude.step(t_s, imu, position.output().state.yaw_rad, tr.acceleration_ned_mps2());
    if (++attitude_steps_ % attitude.params().heartbeat_divider == 0) {
      safe.observeImuHeartbeat(t_s, imu.age_s);  // +inf before the first sample: no news
      if (o.imu_fresh) safe.observeAttitudeEstimate(t_s, o.estimate.roll_rad, o.estimate.pitch_rad);
      if (o.rotor_fault) safe.observeRotorFault(t_s);
    }
    return o;
  }

  VpLayer vp;
  PositionLayer position;
  SafeLayer safe;
  AttitudeLayer attitude;
  core::MonotonicClock clock;

 private:
  bool position_up_ = true;
  std::uint64_t attitude_steps_ = 0;
  PositionLayerOutput down_output_;  // valid = false
};

}  // namespace stack
}  // namespace swarm_teleop
