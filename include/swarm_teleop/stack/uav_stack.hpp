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
// delivered at once (the runner's in-process "topics"). The caller owns the schedule, the sensors
// and the faults: it calls the steps at their rates and may withhold or corrupt what flows
// between them (the scenario runner's `faults`). Used by the scenario runner; the nodes run the
// same layers one per node or all four in uav_stack_node.
#pragma once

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

  /// The VP step; its state becomes the position layer's reference.
  const VpLayerOutput& stepVp(double t_s, const std::vector<core::Obstacle>& obstacles) {
    const VpLayerOutput& o = vp.step(t_s, obstacles);
    const core::VpState& v = *o.state;
    position.observeReference(t_s, core::PositionReference{v.p_ned_m, v.dp_ned_mps, v.ddp_ned_mps2});
    return o;
  }
  /// The position step; its tracked velocity goes to the VP layer. The setpoint is returned for
  /// the caller to deliver (deliverSetpoint) or to withhold.
  const PositionLayerOutput& stepPosition(double t_s) {
    const PositionLayerOutput& o = position.step(t_s);
    if (o.valid) vp.observeVelocity(t_s, o.state.vel_ned_mps);
    return o;
  }
  void deliverSetpoint(double t_s, const core::AttitudeSetpoint& sp) { safe.observeSetpoint(t_s, sp); }
  /// The Safe Module step; a published safe setpoint goes to the attitude layer.
  const SafeLayerOutput& stepSafe(double t_s) {
    const SafeLayerOutput& o = safe.step(t_s);
    if (o.publish) attitude.observeSetpoint(t_s, o.out.setpoint, o.out.motors_enabled);
    return o;
  }
  /// The attitude step on the newest IMU; the IMU's age and a lost rotor go to the Safe Module
  /// (the heartbeat).
  const AttitudeLayerOutput& stepAttitude(double t_s, const ImuReading& imu) {
    const core::MocapTracker& tr = position.tracker();
    const AttitudeLayerOutput& o = attitude.step(t_s, imu, position.output().state.yaw_rad, tr.acceleration_ned_mps2());
    if (std::isfinite(imu.age_s)) safe.observeImuHeartbeat(t_s, imu.age_s);
    if (o.imu_fresh) safe.observeAttitudeEstimate(t_s, o.estimate.roll_rad, o.estimate.pitch_rad);
    if (o.rotor_fault) safe.observeRotorFault(t_s);
    return o;
  }

  VpLayer vp;
  PositionLayer position;
  SafeLayer safe;
  AttitudeLayer attitude;
  core::MonotonicClock clock;
};

}  // namespace stack
}  // namespace swarm_teleop
