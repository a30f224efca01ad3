// safe_module (per UAV): the paper's Safe Module between position and attitude control
// (Section III-C), a thin node over the stack's Safe Module layer (stack::SafeLayer:
// core::SafeModule, its own mocap tracker and its output policy; include/swarm_teleop/stack).
// Thresholds and rate: the system configuration's safe_module.* (docs/ros.md).
//   in:  "setpoint" (position_node), the tracker (LCM "UAV<i>_MOCAP", its own subscription, so that
//        it still sees the UAV when the position node is dead), "attitude_status" (IMU heartbeat)
//   out: "safe_setpoint" (to attitude_node) at the position loop's rate: each new setpoint in
//        pass-through, else every ~(rate_hz / position_hz)-th iteration of this loop (which
//        runs at safe_module.rate_hz, default 250 Hz),
//        "safe_status" (10 Hz and on every change), service "~command" ("land", "reset").
// A setpoint message that fails validation (NaN/Inf) is handed to the core as the non-finite
// value it is, so that the takeover happens in the same iteration; nothing bad is passed on.
#include <ros/ros.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include <lcm/lcm-cpp.hpp>

#include "swarm_teleop/AttitudeSetpoint.h"
#include "swarm_teleop/Heartbeat.h"
#include "swarm_teleop/SafeCommand.h"
#include "swarm_teleop/SafeStatus.h"
#include "swarm_teleop/adapters/ros_conversions.hpp"
#include "swarm_teleop/stack/safe_layer.hpp"
#include "swarm_teleop/ros/loop_diagnostics.hpp"
#include "swarm_teleop/ros/node_support.hpp"
#include "uav_layers.hpp"
#include "swarm_teleop/ros/params.hpp"
#include "swarm_teleop/ros/periodic_loop.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/links/lcm_link.hpp"

namespace st = swarm_teleop;
namespace ll = swarm_teleop::links;
using st::core::Vec3;

int swarm_teleop::nodes::safeMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
  const st::config::SystemConfig sc = st::ros_util::loadNodeSystem(pnh);
  const int id = st::ros_util::loadUavId(pnh, sc.formation.num_agents);
  const bool realtime = st::ros_util::optionalBoolParam(pnh, "realtime", true);
  const int priority = st::ros_util::loopPriority(pnh, st::ros_util::RtLoop::kSafeModule);  // its loop and LCM thread (priorities.hpp)
  // A launch of ~20 processes on 2 cores takes seconds: in the wall-clock flight wait that long
  // for the first setpoint and mocap (the module holds the UAV with its own hover controller
  // meanwhile). A property of the deployment's start-up, not of the vehicle: a node parameter.
  const double grace_s = st::ros_util::optionalParam(pnh, "startup_grace_s", 15.0, 0.1, 60.0);
  st::ros_util::rejectUnknownParams(pnh, st::ros_util::commonParams({"startup_grace_s"}));
  // The thresholds are the system configuration's safe_module.* (stack::SafeLayerParams).
  st::stack::SafeLayerParams lp = st::config::safeLayerParams(sc);
  lp.module.startup_grace_s = grace_s;
  st::stack::SafeLayer safe(lp);
  const double rate_hz = lp.rate_hz;

  const ros::Time t0 = ros::Time::now();
  auto now_s = [&] { return st::ros_util::since(ros::Time::now(), t0); };
  ros::Subscriber sub_sp = nh.subscribe<st::AttitudeSetpoint>("setpoint", 8, [&](const st::AttitudeSetpoint::ConstPtr& m) {
    st::core::AttitudeSetpoint v;
    bool en = false;
    if (st::adapters::fromMsg(*m, &v, &en) == st::core::Rejection::kNone) safe.observeSetpoint(now_s(), v);
    else safe.observeInvalidSetpoint(now_s());  // the core takes over on it
  }, ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  // Motion capture straight from the tracker's link (LCM "UAV<i>_MOCAP"), like position_node:
  // the Safe Module must still see the UAV when the position node is dead.
  auto lcm = st::ros_util::openLcm(pnh, ll::Link::kMocap, id, realtime ? priority : 0);  // LCM receive thread at the loop's priority
  const ll::MocapLimits mocap_limits;
  ll::SeqFilter mocap_seq;
  st::ros_util::LcmHandler mocap_handler = [&](const lcm::ReceiveBuffer* rb) {
    st::links::MocapSample smp;
    // A bad or repeated sample is simply not news: the core sees the feed as stale.
    if (ll::receiveMocap(rb->data, rb->data_size, id, mocap_limits, &mocap_seq, &smp) != st::core::Rejection::kNone) return;
    safe.observeMocap(now_s(), smp.stamp_s, smp.pos_ned_m, smp.rpy_rad);
  };
  st::ros_util::subscribeLcm(*lcm, ll::channelName(ll::Link::kMocap, id), &mocap_handler);
  ros::Subscriber sub_hb = nh.subscribe<st::Heartbeat>("attitude_status", 8, [&](const st::Heartbeat::ConstPtr& m) {
    // The IMU sample's age travels with the heartbeat (1e9: none yet; out-of-range ages are not news).
    if (std::isfinite(m->imu_age_s) && m->imu_age_s >= 0.0 && m->imu_age_s < 60.0)
      safe.observeImuHeartbeat(now_s(), m->imu_age_s);
    if (m->rotor_fault) safe.observeRotorFault(now_s());
  });
  ros::Publisher pub_sp = nh.advertise<st::AttitudeSetpoint>("safe_setpoint", st::ros_util::kRecordedTopicQueue);
  ros::Publisher pub_status = nh.advertise<st::SafeStatus>("safe_status", st::ros_util::kRecordedTopicQueue, /*latch=*/true);
  ros::ServiceServer srv = pnh.advertiseService<st::SafeCommand::Request, st::SafeCommand::Response>(
      "command", [&](st::SafeCommand::Request& rq, st::SafeCommand::Response& rs) {
        if (rq.command == "land") {
          rs.ok = safe.trigger(now_s(), st::core::SafeReason::kManual);
          rs.message = rs.ok ? "taking over: hover, then land" : "already taken over";
        } else if (rq.command == "reset") {
          rs.ok = safe.reset();
          rs.message = rs.ok ? "re-armed" : "refused while hovering or landing";
        } else {
          rs.ok = false;
          rs.message = "unknown command '" + rq.command + "' (land, reset)";
        }
        return true;
      });

  st::ros_util::PeriodicLoop loop({"safe_module", rate_hz, realtime, priority});
  const auto lockstep = st::ros_util::makeLockstepClock(pnh, *lcm, id, "safe_module");
  loop.setClock(lockstep.get());
  st::ros_util::LoopDiagnosticsPublisher diag(pnh, "uav" + std::to_string(id));
  diag.add(loop);
  diag.start();
  const int status_div = std::max(1, static_cast<int>(rate_hz / 10.0));
  std::uint64_t iter = 0;
  loop.run([&](const ros::Time&, const ros::Time& now) {
    if (st::ros_util::drainLcm(*lcm) < 0) ROS_ERROR_THROTTLE(1.0, "uav%d: LCM receive error", id);
    st::ros_util::drainRos(nh);
    const st::stack::SafeLayerOutput& o = safe.step(st::ros_util::since(now, t0));
    if (o.publish) pub_sp.publish(st::adapters::toMsg(o.out.setpoint, o.out.motors_enabled, now));
    if (o.mode_changed || ++iter % status_div == 0) {
      const st::core::SafeStatus& s = safe.status();
      if (o.mode_changed)
        ROS_WARN_COND(s.taken_over, "uav%d safe_module: %s (%s), reaction %.1f ms", id, st::core::toString(o.out.mode),
                      st::core::toString(s.takeover_reason), 1e3 * s.detection_latency_s);
      st::SafeStatus m;
      m.header.stamp = now;
      m.id = static_cast<std::uint32_t>(id);
      m.mode = st::core::toString(o.out.mode);
      m.reason = st::core::toString(s.takeover_reason);
      m.motors_enabled = o.out.motors_enabled;
      m.takeover_time = s.taken_over ? (t0 + ros::Duration(s.t_takeover_s)).toSec() : 0.0;
      m.reaction_time_s = s.taken_over ? s.detection_latency_s : 0.0;
      pub_status.publish(m);
    }
  });
  return 0;
}

