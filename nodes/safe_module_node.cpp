// safe_module (per UAV): the paper's Safe Module between position and attitude control
// (Section III-C), a thin node over core::SafeModule (include/swarm_teleop/core/safe_module.hpp).
//   in:  "setpoint" (position_node), the tracker (LCM "UAV<i>_MOCAP", its own subscription, so that
//        it still sees the UAV when the position node is dead), "attitude_status" (IMU heartbeat)
//   out: "safe_setpoint" (to attitude_node) at the position loop's rate: each new setpoint in
//        pass-through, else every ~(safe_rate_hz / position_hz)-th iteration of this loop (which
//        runs at ~safe_rate_hz, default 250 Hz),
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
#include "swarm_teleop/core/mocap_tracker.hpp"
#include "swarm_teleop/core/rotation.hpp"
#include "swarm_teleop/core/safe_module.hpp"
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
  const int priority = st::ros_util::loopPriority(pnh, 75);  // SCHED_FIFO of the loop (and its LCM thread)
  const double rate_hz = st::ros_util::optionalParam(pnh, "safe_rate_hz", 250.0, 50.0, 2000.0);
  // A launch of ~20 processes on 2 cores takes seconds: wait that long for the first setpoint
  // (the module holds the UAV with its own hover controller meanwhile).
  const double grace_s = st::ros_util::optionalParam(pnh, "startup_grace_s", 15.0, 0.1, 120.0);
  st::ros_util::rejectUnknownParams(pnh, st::ros_util::commonParams({"safe_rate_hz", "startup_grace_s", "imu_timeout_s", "max_jitter_s", "rate_window_s"}));

  st::core::SafeModuleParams sp_params;
  sp_params.setpoint_nominal_rate_hz = sc.rates.position_hz;
  sp_params.hover_controller = sc.position;
  sp_params.startup_grace_s = grace_s;
  // The IMU is watched second-hand, through attitude_node's 100 Hz heartbeat over TCPROS, whose
  // delivery (roscpp's non-real-time threads) stalls by tens of ms when the real-time loops load
  // both cores: 100 ms. The attitude node itself reacts to a missing IMU sample within 20 ms.
  sp_params.imu_timeout_s = st::ros_util::optionalParam(pnh, "imu_timeout_s", 0.1, 0.01, 1.0);
  // Setpoints cross TCPROS between two processes: on a loaded 2-core machine their arrival jitter
  // reaches tens of ms without anything being wrong (measured: p99 above 20 ms in a clean flight
  // with rosbag and the monitor running). 40 ms still catches a stalled position loop long
  // before the 50 ms staleness timeout would matter for flight.
  sp_params.max_jitter_s = st::ros_util::optionalParam(pnh, "max_jitter_s", 0.04, 0.001, 1.0);
  // Likewise the rate verdict: over the core's 0.2 s window a single 40 ms transport stall reads
  // as "rate low"; over 0.5 s a genuinely slow position loop (e.g. 60 Hz) is still caught, in
  // ~0.2-0.5 s (a stopped one is caught by the 50 ms staleness timeout).
  sp_params.rate_window_s = st::ros_util::optionalParam(pnh, "rate_window_s", 0.5, 0.05, 5.0);
  st::core::SafeModule safe(sp_params);
  st::core::MocapTrackerParams tp;
  tp.theta = sc.mocap_tracker_theta;
  st::core::MocapTracker tracker(tp);  // velocity for the hover controller

  const ros::Time t0 = ros::Time::now();
  auto now_s = [&] { return st::ros_util::since(ros::Time::now(), t0); };
  bool setpoint_news = false;  // a setpoint arrived since the last safe_setpoint
  ros::Subscriber sub_sp = nh.subscribe<st::AttitudeSetpoint>("setpoint", 8, [&](const st::AttitudeSetpoint::ConstPtr& m) {
    setpoint_news = true;
    st::core::AttitudeSetpoint v;
    bool en = false;
    if (st::adapters::fromMsg(*m, &v, &en) != st::core::Rejection::kNone) {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      v = st::core::AttitudeSetpoint{nan, nan, nan, nan};  // the core takes over on it
    }
    safe.observeSetpoint(now_s(), v);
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
    const double t = now_s();
    tracker.update(smp.stamp_s, smp.pos_ned_m);
    const Vec3& r = smp.rpy_rad;
    safe.observeMocap(t, st::core::UavState{smp.pos_ned_m, tracker.velocity_ned_mps(), r.x(), r.y(), r.z()});
  };
  st::ros_util::subscribeLcm(*lcm, ll::channelName(ll::Link::kMocap, id), &mocap_handler);
  ros::Subscriber sub_hb = nh.subscribe<st::Heartbeat>("attitude_status", 8, [&](const st::Heartbeat::ConstPtr& m) {
    if (m->imu_fresh) safe.observeImuHeartbeat(now_s());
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
  st::core::SafeMode last_mode = st::core::SafeMode::kWaitingForSetpoints;
  int status_div = std::max(1, static_cast<int>(rate_hz / 10.0)), iter = 0;
  // safe_setpoint goes out at the position loop's rate, not at this loop's: in pass-through when
  // a new setpoint came in (forwarded within one period of this loop), otherwise (waiting,
  // hover, landing, blind descent, landed) every out_div-th iteration, and at once on a mode
  // change. The attitude loop only ever uses the newest one; twice the rate was twice the
  // messages to deliver and record for nothing.
  const int out_div = std::max(1, static_cast<int>(std::lround(rate_hz / sc.rates.position_hz)));
  loop.run([&](const ros::Time&, const ros::Time& now) {
    if (st::ros_util::drainLcm(*lcm) < 0) ROS_ERROR_THROTTLE(1.0, "uav%d: LCM receive error", id);
    st::ros_util::drainRos(nh);
    const st::core::SafeOutput out = safe.update(st::ros_util::since(now, t0));
    const bool publish = out.mode == st::core::SafeMode::kPassThrough ? setpoint_news
                                                                       : (out.mode != last_mode || iter % out_div == 0);
    if (publish) pub_sp.publish(st::adapters::toMsg(out.setpoint, out.motors_enabled, now));
    setpoint_news = false;
    if (out.mode != last_mode || ++iter % status_div == 0) {
      const st::core::SafeStatus& s = safe.status();
      if (out.mode != last_mode)
        ROS_WARN_COND(s.taken_over, "uav%d safe_module: %s (%s), reaction %.1f ms", id, st::core::toString(out.mode),
                      st::core::toString(s.takeover_reason), 1e3 * s.detection_latency_s);
      st::SafeStatus m;
      m.header.stamp = now;
      m.id = static_cast<std::uint32_t>(id);
      m.mode = st::core::toString(out.mode);
      m.reason = st::core::toString(s.takeover_reason);
      m.motors_enabled = out.motors_enabled;
      m.takeover_time = s.taken_over ? (t0 + ros::Duration(s.t_takeover_s)).toSec() : 0.0;
      m.reaction_time_s = s.taken_over ? s.detection_latency_s : 0.0;
      pub_status.publish(m);
      last_mode = out.mode;
    }
  });
  return 0;
}

