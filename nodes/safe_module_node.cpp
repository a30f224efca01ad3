// safe_module (per UAV): the paper's Safe Module between position and attitude control
// (Section III-C), a thin node over core::SafeModule (include/swarm_teleop/core/safe_module.hpp).
//   in:  "setpoint" (position_node), "mocap" (raw tracker pose), "attitude_status" (IMU heartbeat)
//   out: "safe_setpoint" (to attitude_node) at ~safe_rate_hz (default 250 Hz),
//        "safe_status" (10 Hz and on every change), service "~command" ("land", "reset").
// A setpoint message that fails validation (NaN/Inf) is handed to the core as the non-finite
// value it is, so that the takeover happens in the same iteration; nothing bad is passed on.
#include <geometry_msgs/PoseStamped.h>
#include <ros/ros.h>

#include <limits>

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
#include "swarm_teleop/ros/params.hpp"
#include "swarm_teleop/ros/periodic_loop.hpp"

namespace st = swarm_teleop;
using st::core::Vec3;

namespace {

int safeMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
  const st::sim::Scenario sc = st::ros_util::loadNodeScenario(pnh);
  const int id = st::ros_util::loadUavId(pnh, sc.formation.num_agents);
  const bool realtime = st::ros_util::optionalBoolParam(pnh, "realtime", true);
  const double rate_hz = st::ros_util::optionalParam(pnh, "safe_rate_hz", 250.0, 50.0, 2000.0);
  // A launch of ~20 processes on 2 cores takes seconds: wait that long for the first setpoint
  // (the module holds the UAV with its own hover controller meanwhile).
  const double grace_s = st::ros_util::optionalParam(pnh, "startup_grace_s", 15.0, 0.1, 120.0);
  st::ros_util::rejectUnknownParams(pnh, st::ros_util::commonParams({"safe_rate_hz", "startup_grace_s", "imu_timeout_s"}));

  st::core::SafeModuleParams sp_params;
  sp_params.setpoint_nominal_rate_hz = sc.rates.position_hz;
  sp_params.hover_controller = sc.position;
  sp_params.startup_grace_s = grace_s;
  // The IMU is watched through attitude_node's 100 Hz heartbeat (ROS, jittery): 5 periods.
  sp_params.imu_timeout_s = st::ros_util::optionalParam(pnh, "imu_timeout_s", 0.05, 0.01, 1.0);
  st::core::SafeModule safe(sp_params);
  st::core::MocapTrackerParams tp;
  tp.theta = sc.mocap_tracker_theta;
  st::core::MocapTracker tracker(tp);  // velocity for the hover controller

  const ros::Time t0 = ros::Time::now();
  auto now_s = [&] { return st::ros_util::since(ros::Time::now(), t0); };
  ros::Subscriber sub_sp = nh.subscribe<st::AttitudeSetpoint>("setpoint", 8, [&](const st::AttitudeSetpoint::ConstPtr& m) {
    st::core::AttitudeSetpoint v;
    bool en = false;
    if (st::adapters::fromMsg(*m, &v, &en) != st::core::Rejection::kNone) {
      const double nan = std::numeric_limits<double>::quiet_NaN();
      v = st::core::AttitudeSetpoint{nan, nan, nan, nan};  // the core takes over on it
    }
    safe.observeSetpoint(now_s(), v);
  }, ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  ros::Subscriber sub_mocap = nh.subscribe<geometry_msgs::PoseStamped>("mocap", 8, [&](const geometry_msgs::PoseStamped::ConstPtr& m) {
    const double t = now_s();
    const auto& o = m->pose.orientation;
    const Eigen::Quaterniond q(o.w, o.x, o.y, o.z);
    const Vec3 p = st::adapters::fromEnu(m->pose.position);
    if (!p.allFinite() || !std::isfinite(q.norm())) return;  // counted by the core as stale
    tracker.update(t, p);
    const Vec3 rpy = st::core::eulerFromRotation(st::adapters::rotationNedFrdFromQuaternion(q));
    safe.observeMocap(t, st::core::UavState{p, tracker.velocity_ned_mps(), rpy.x(), rpy.y(), rpy.z()});
  }, ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  ros::Subscriber sub_hb = nh.subscribe<st::Heartbeat>("attitude_status", 8, [&](const st::Heartbeat::ConstPtr& m) {
    if (m->imu_fresh) safe.observeImuHeartbeat(now_s());
  });
  ros::Publisher pub_sp = nh.advertise<st::AttitudeSetpoint>("safe_setpoint", 4);
  ros::Publisher pub_status = nh.advertise<st::SafeStatus>("safe_status", 4, /*latch=*/true);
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

  st::ros_util::PeriodicLoop loop({"safe_module", rate_hz, realtime, 75});
  st::ros_util::LoopDiagnosticsPublisher diag(pnh, "uav" + std::to_string(id));
  diag.add(loop);
  diag.start();
  st::core::SafeMode last_mode = st::core::SafeMode::kWaitingForSetpoints;
  int status_div = std::max(1, static_cast<int>(rate_hz / 10.0)), iter = 0;
  loop.run([&](const ros::Time&, const ros::Time& now) {
    st::ros_util::drainRos();
    const st::core::SafeOutput out = safe.update(st::ros_util::since(now, t0));
    pub_sp.publish(st::adapters::toMsg(out.setpoint, out.motors_enabled, now));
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

}  // namespace

int main(int argc, char** argv) { return st::ros_util::runNode("safe_module", safeMain, argc, argv); }
