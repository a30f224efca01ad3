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
namespace wire = swarm_teleop::wire;
using st::core::Vec3;

namespace {

/// One UAV's Safe Module node: the Safe Module layer between the position node's setpoints, its
/// own mocap link, the attitude loop's heartbeat, and its outputs (safe_setpoint, safe_status,
/// the ~command service).
class SafeModuleNode {
 public:
  SafeModuleNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : ctx_(nh, pnh, st::ros_util::RtLoop::kSafeModule, {"startup_grace_s"}),
        safe_(layerParams(pnh, ctx_.sc)),
        status_div_(std::max(1, static_cast<int>(safe_.params().rate_hz / 10.0))) {
    t0_ = ros::Time::now();
    sub_sp_ = nh.subscribe<st::AttitudeSetpoint>("setpoint", 8, [this](const st::AttitudeSetpoint::ConstPtr& m) { onSetpoint(*m); },
                                                 ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
    // Motion capture straight from the tracker's link (LCM "UAV<i>_MOCAP"), like position_node:
    // the Safe Module must still see the UAV when the position node is dead.
    lcm_ = st::ros_util::openLcm(pnh, ll::Link::kMocap, ctx_.id);
    mocap_handler_ = [this](const lcm::ReceiveBuffer* rb) { onMocap(rb); };
    st::ros_util::subscribeLcm(*lcm_, ll::channelName(ll::Link::kMocap, ctx_.id), &mocap_handler_);
    sub_hb_ = nh.subscribe<st::Heartbeat>("attitude_status", 8, [this](const st::Heartbeat::ConstPtr& m) { onHeartbeat(*m); });
    pub_sp_ = nh.advertise<st::AttitudeSetpoint>("safe_setpoint", st::ros_util::kRecordedTopicQueue);
    pub_status_ = nh.advertise<st::SafeStatus>("safe_status", st::ros_util::kRecordedTopicQueue, /*latch=*/true);
    srv_ = pnh.advertiseService("command", &SafeModuleNode::onCommand, this);
  }

  int run() {
    st::ros_util::PeriodicLoop loop({"safe_module", safe_.params().rate_hz, ctx_.realtime, ctx_.priority});
    const auto lockstep = st::ros_util::makeLockstepClock(ctx_.pnh, *lcm_, ctx_.id, "safe_module");
    loop.setClock(lockstep.get());
    st::ros_util::LoopDiagnosticsPublisher diag(ctx_.pnh, "uav" + st::core::to_string(ctx_.id));
    diag.add(loop);
    diag.start();
    loop.run([this](const ros::Time&, const ros::Time& now) { step(now); });
    return 0;
  }

 private:
  /// The thresholds are the system configuration's safe_module.* (stack::SafeLayerParams). The
  /// start-up grace is the node's: a launch of ~20 processes on 2 cores takes seconds, so in the
  /// wall-clock flight it waits that long (15 s) for the first setpoint and mocap (the module holds
  /// the UAV with its own hover controller meanwhile), and the rate and jitter rules judge only
  /// from then on; a property of the deployment, not the vehicle. In lockstep simulated time
  /// waits at 0 until every loop has joined, so no start-up time passes in it: the core's 1 s.
  static st::stack::SafeLayerParams layerParams(const ros::NodeHandle& pnh, const st::config::SystemConfig& sc) {
    const bool lockstep = st::ros_util::optionalBoolParam(pnh, "lockstep", false);
    const double grace_s = st::ros_util::optionalParam(pnh, "startup_grace_s", lockstep ? 1.0 : 15.0, 0.1, 60.0);
    st::stack::SafeLayerParams lp = st::config::safeLayerParams(sc);
    lp.module.startup_grace_s = grace_s;
    return lp;
  }
  double nowS() const { return st::ros_util::since(ros::Time::now(), t0_); }
  void onSetpoint(const st::AttitudeSetpoint& m) {
    st::core::AttitudeSetpoint v;
    bool en = false;
    if (st::adapters::fromMsg(m, &v, &en) == st::core::Rejection::kNone) safe_.observeSetpoint(nowS(), v);
    else safe_.observeInvalidSetpoint(nowS());  // the core takes over on it
  }
  void onMocap(const lcm::ReceiveBuffer* rb) {
    st::wire::MocapSample smp;
    // A bad or repeated sample is simply not news: the core sees the feed as stale.
    if (ll::receiveMocap(rb->data, rb->data_size, ctx_.id, mocap_limits_, &mocap_seq_, &smp) != st::core::Rejection::kNone) return;
    safe_.observeMocap(nowS(), smp.stamp_s, smp.pos_ned_m, smp.rpy_rad);
  }
  void onHeartbeat(const st::Heartbeat& m) {
    // The IMU sample's age travels with the heartbeat (1e9: none yet); the core judges it, as in
    // the in-process stack.
    safe_.observeImuHeartbeat(nowS(), m.imu_age_s);
    if (m.rotor_fault) safe_.observeRotorFault(nowS());
    if (m.imu_fresh) {  // the estimate, back to the core's NED/FRD (non-finite: counted by the core)
      const Vec3 rpy_ned = st::adapters::rpyEnuToNed(Vec3(m.roll_rad, m.pitch_rad, 0.0));
      safe_.observeAttitudeEstimate(nowS(), rpy_ned.x(), rpy_ned.y());
    }
  }
  bool onCommand(st::SafeCommand::Request& rq, st::SafeCommand::Response& rs) {
    if (rq.command == "land") {
      rs.ok = safe_.trigger(nowS(), st::core::SafeReason::kManual);
      rs.message = rs.ok ? "taking over: hover, then land" : "already taken over";
    } else if (rq.command == "reset") {
      rs.ok = safe_.reset();
      rs.message = rs.ok ? "re-armed" : "refused while hovering or landing";
    } else {
      rs.ok = false;
      rs.message = "unknown command '" + rq.command + "' (land, reset)";
    }
    return true;
  }
  void step(const ros::Time& now) {
    if (st::ros_util::drainLcm(*lcm_) < 0) ROS_ERROR_THROTTLE(1.0, "uav%d: LCM receive error", ctx_.id.value());
    st::ros_util::drainRos(ctx_.nh);
    const st::stack::SafeLayerOutput& o = safe_.step(st::ros_util::since(now, t0_));
    if (o.publish) pub_sp_.publish(st::adapters::toMsg(o.out.setpoint, o.out.motors_enabled, now));
    if (o.mode_changed || ++iter_ % static_cast<std::uint64_t>(status_div_) == 0) publishStatus(o, now);
  }
  void publishStatus(const st::stack::SafeLayerOutput& o, const ros::Time& now) {
    const st::core::SafeStatus& s = safe_.status();
    if (o.mode_changed)
      ROS_WARN_COND(s.taken_over, "uav%d safe_module: %s (%s), reaction %.1f ms", ctx_.id.value(), st::core::toString(o.out.mode),
                    st::core::toString(s.takeover_reason), 1e3 * s.detection_latency_s);
    st::SafeStatus m;
    m.header.stamp = now;
    m.id = static_cast<std::uint32_t>(ctx_.id.value());
    m.mode = st::core::toString(o.out.mode);
    m.reason = st::core::toString(s.takeover_reason);
    m.motors_enabled = o.out.motors_enabled;
    m.takeover_time = s.taken_over ? (t0_ + ros::Duration(s.t_takeover_s)).toSec() : 0.0;
    m.reaction_time_s = s.taken_over ? s.detection_latency_s : 0.0;
    pub_status_.publish(m);
  }

  const st::ros_util::UavNodeContext ctx_;  // first: the configuration, id, priority and parameter check
  st::stack::SafeLayer safe_;
  const int status_div_;  // safe_status at 10 Hz (and on every change)
  std::unique_ptr<ll::LcmReader> lcm_;
  st::ros_util::LcmHandler mocap_handler_;
  ros::Subscriber sub_sp_, sub_hb_;
  ros::Publisher pub_sp_, pub_status_;
  ros::ServiceServer srv_;
  ros::Time t0_;
  const wire::MocapLimits mocap_limits_{};
  ll::SeqFilter mocap_seq_;
  std::uint64_t iter_ = 0;
};

}  // namespace

int swarm_teleop::nodes::safeMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) { return SafeModuleNode(nh, pnh).run(); }

