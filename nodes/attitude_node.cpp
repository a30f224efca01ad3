// attitude_node (per UAV, 500 Hz): the microcontroller's loop of Section III-C, the stack's
// attitude layer (stack::AttitudeLayer: complementary filter (III-B) -> eq. (9) -> mixer, with
// the IMU / setpoint-loss fallback core::AttitudeFallback) between its links:
//   in:  IMU (LCM "UAV<i>_IMU"), the Safe Module's "safe_setpoint", yaw and the filter's
//        acceleration aid from position_node ("odom", "accel");
//   out: rotor commands (LCM "UAV<i>_ROTOR_CMD"), a Heartbeat at 100 Hz for the Safe Module
//        (with the IMU's age), loop diagnostics at 1 Hz.
// The fallback's thresholds are the system configuration's attitude_fallback.* (docs/ros.md):
// without a fresh safe_setpoint (0.25 s) it levels the vehicle at 0.9 m g; without a fresh IMU
// sample (20 ms) it cannot stabilise and sends equal rotor forces at 0.9 m g / 4; either way
// for at most 3 s, then the motors stop. A vehicle the Safe Module disarmed (motors_enabled
// false) stays off whatever its inputs do.
#include <geometry_msgs/AccelStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "swarm_teleop/AttitudeGainsConfig.h"
#include "swarm_teleop/AttitudeSetpoint.h"
#include "swarm_teleop/Heartbeat.h"
#include "swarm_teleop/adapters/ros_conversions.hpp"
#include "swarm_teleop/stack/attitude_layer.hpp"
#include "swarm_teleop/ros/gain_reconfigure.hpp"
#include "swarm_teleop/ros/loop_diagnostics.hpp"
#include "swarm_teleop/ros/node_support.hpp"
#include "uav_layers.hpp"
#include "swarm_teleop/ros/params.hpp"
#include "swarm_teleop/ros/periodic_loop.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/links/lcm_link.hpp"
#include "swarm_teleop_lcm/imu_t.hpp"

namespace st = swarm_teleop;
namespace ll = swarm_teleop::links;
namespace wire = swarm_teleop::wire;
using st::core::Vec3;
using st::core::Vec4;

namespace {

swarm_teleop::AttitudeGainsConfig gainsOf(const st::core::AttitudeControlParams& p) {
  swarm_teleop::AttitudeGainsConfig g;
  g.kp_roll_pitch = p.kp_A.x(), g.kp_yaw = p.kp_A.z();
  g.kd_roll_pitch = p.kd_A.x(), g.kd_yaw = p.kd_A.z();
  if (p.kp_A.x() != p.kp_A.y() || p.kd_A.x() != p.kd_A.y())
    ROS_WARN("attitude_node: roll and pitch gains differ; a runtime change sets both to the roll_pitch value");
  return g;
}

/// One UAV's attitude node: the attitude layer between its IMU link, its Safe Module's
/// safe_setpoint, the position node's odom / accel, and its outputs (rotor commands, heartbeat).
class AttitudeNode {
 public:
  AttitudeNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : ctx_(nh, pnh, st::ros_util::RtLoop::kAttitude, st::ros_util::GainReconfigure<swarm_teleop::AttitudeGainsConfig>::paramNames()),
        layer_(st::config::attitudeLayerParams(ctx_.sc)),
        // Runtime gains of eq. (9) (dynamic_reconfigure, cfg/AttitudeGains.cfg): roll = pitch.
        gains_(pnh, gainsOf(ctx_.sc.attitude), [this](const swarm_teleop::AttitudeGainsConfig& c) {
          layer_.setGains(Vec3(c.kp_roll_pitch, c.kp_roll_pitch, c.kp_yaw), Vec3(c.kd_roll_pitch, c.kd_roll_pitch, c.kd_yaw));
        }) {
    lcm_ = st::ros_util::openLcm(pnh, ll::Link::kImu, ctx_.id);
    lcm_tx_ = st::ros_util::openLcmTx(pnh, ll::Port::kUavUp, ctx_.id);  // the rotor commands (write only)
    t0_ = ros::Time::now();
    imu_handler_ = [this](const lcm::ReceiveBuffer* rb) { onImu(rb); };
    st::ros_util::subscribeLcm(*lcm_, ll::channelName(ll::Link::kImu, ctx_.id), &imu_handler_);
    const auto hints = ros::TransportHints().tcpNoDelay();
    sub_sp_ = nh.subscribe<st::AttitudeSetpoint>(
        "safe_setpoint", 4, [this](const st::AttitudeSetpoint::ConstPtr& m) { onSetpoint(*m); }, ros::VoidConstPtr(), hints);
    sub_odom_ = nh.subscribe<nav_msgs::Odometry>(
        "odom", 2, [this](const nav_msgs::Odometry::ConstPtr& m) { onOdom(*m); }, ros::VoidConstPtr(), hints);
    sub_acc_ = nh.subscribe<geometry_msgs::AccelStamped>(
        "accel", 2, [this](const geometry_msgs::AccelStamped::ConstPtr& m) {
          const Vec3 a = st::adapters::fromEnu(m->accel.linear);
          if (a.allFinite()) accel_ned_ = a;
        }, ros::VoidConstPtr(), hints);
    pub_hb_ = nh.advertise<st::Heartbeat>("attitude_status", 4);
  }

  int run() {
    st::ros_util::PeriodicLoop loop({"attitude", static_cast<double>(ctx_.sc.rates.attitude_hz), ctx_.realtime, ctx_.priority});
    const auto lockstep = st::ros_util::makeLockstepClock(ctx_.pnh, *lcm_, ctx_.id, "attitude");  // after the rotor command
    loop.setClock(lockstep.get());
    st::ros_util::LoopDiagnosticsPublisher diag(ctx_.pnh, "uav" + st::core::to_string(ctx_.id));
    diag.add(loop);
    diag.start();
    ROS_INFO("attitude_node uav%d: %d Hz, LCM %s, filter %s", ctx_.id.value(), ctx_.sc.rates.attitude_hz,
             ll::channelName(ll::Link::kImu, ctx_.id).c_str(), ctx_.sc.filter_aided ? "aided" : "paper");
    t0_ = ros::Time::now();
    loop.run([this, &loop](const ros::Time&, const ros::Time& now) { step(now, loop.achievedRate_hz()); });
    printSummary();
    return 0;
  }

 private:
  // ---- inputs: callbacks only store the newest value (single thread: drained in the loop).
  void onImu(const lcm::ReceiveBuffer* rb) {
    swarm_teleop_lcm::imu_t m;
    st::wire::ImuSample s;
    if (!ll::decodeLcm(rb->data, rb->data_size, &m)) return imu_in_.countMalformed();
    const auto r = ll::fromLcm(m, ctx_.id, ctx_.sc.imu_limits, &s);
    if (r == st::core::Rejection::kNone && !wire::usableByAttitudeLoop(s)) {  // a gyro at full scale: no sample
      ++imu_saturated_;
      return;
    }
    imu_in_.offer(r, static_cast<std::uint64_t>(m.seq), s, st::ros_util::since(ros::Time::now(), t0_));
  }
  void onSetpoint(const st::AttitudeSetpoint& m) {
    st::core::AttitudeSetpoint v;
    bool en = false;
    const auto r = st::adapters::fromMsg(m, &v, &en);
    sp_health_.count(r);
    if (r == st::core::Rejection::kNone) layer_.observeSetpoint(st::ros_util::since(ros::Time::now(), t0_), v, en);
  }
  void onOdom(const nav_msgs::Odometry& m) {
    st::core::UavState s;
    const auto r = st::adapters::fromOdometry(m, &s);
    odom_health_.count(r);
    if (r == st::core::Rejection::kNone) yaw_rad_ = s.yaw_rad;
  }

  void step(const ros::Time& now, double achieved_rate_hz) {
    if (st::ros_util::drainLcm(*lcm_) < 0) ROS_ERROR_THROTTLE(1.0, "uav%d: LCM receive error", ctx_.id.value());
    st::ros_util::drainRos(ctx_.nh);
    const double t = st::ros_util::since(now, t0_);
    // t is the iteration's scheduled time and a sample drained in it was received a little
    // after it (on the wall clock): such an age is 0, not negative (the Safe Module refuses
    // negative ages as malformed).
    const double imu_age_s =
        imu_in_.has() ? std::max(0.0, t - imu_in_.receivedAt_s()) : std::numeric_limits<double>::infinity();
    st::stack::ImuReading imu{imu_age_s, Vec3::Zero(), Vec3::Zero()};
    if (imu_in_.has()) {
      imu.gyro_body_rps = imu_in_.value().gyro_body_rps;
      imu.accel_body_mps2 = imu_in_.value().accel_body_mps2;
      imu.stamp_s = imu_in_.value().stamp_s;  // the board's sample time
    }
    const st::stack::AttitudeLayerOutput& o = layer_.step(t, imu, yaw_rad_, accel_ned_);
    logChanges(o);
    ll::RotorCommand cmd;
    cmd.stamp_s = imu_in_.has() ? imu_in_.value().stamp_s : 0.0;
    cmd.seq = ++seq_;
    cmd.rotor_force_N = o.rotor_force_N;
    const auto out = ll::toLcm(cmd, ctx_.id);
    lcm_tx_->publish(ll::channelName(ll::Link::kRotorCommand, ctx_.id), &out);
    if (++iter_ % layer_.params().heartbeat_divider == 0) {  // the heartbeat (config::kHeartbeatHz)
      st::Heartbeat hb;
      hb.header.stamp = now;
      hb.id = static_cast<std::uint32_t>(ctx_.id.value());
      hb.imu_fresh = o.imu_fresh;
      hb.imu_age_s = std::isfinite(imu_age_s) ? imu_age_s : 1e9;  // 1e9: no sample yet
      hb.loop_rate_hz = achieved_rate_hz;
      hb.rotor_fault = o.rotor_fault;
      const Vec3 rpy_enu = st::adapters::rpyNedToEnu(Vec3(o.estimate.roll_rad, o.estimate.pitch_rad, 0.0));
      hb.roll_rad = rpy_enu.x();
      hb.pitch_rad = rpy_enu.y();
      pub_hb_.publish(hb);
    }
  }
  /// A fallback after normal flight is news; before the first setpoint it is the start.
  void logChanges(const st::stack::AttitudeLayerOutput& o) {
    if (o.rotor_fault && !rotor_fault_logged_) {
      const Vec3& r = layer_.rotorFault().residual_Nm();
      ROS_ERROR("uav%d attitude: lost rotor (residual %.2f N m): motors off", ctx_.id.value(), std::max(std::abs(r.x()), std::abs(r.y())));
      rotor_fault_logged_ = true;
    }
    if (o.mode == last_mode_) return;
    using FM = st::core::AttitudeFallbackMode;
    const bool fallback_mode = o.mode == FM::kBlindDescent || o.mode == FM::kOpenLoop || o.mode == FM::kStopped;
    if (fallback_mode && layer_.fallback().steps(FM::kNormal) > 0) {
      ROS_WARN("uav%d attitude: %s (fallback)", ctx_.id.value(), st::core::toString(o.mode));
    } else {
      ROS_INFO("uav%d attitude: %s", ctx_.id.value(), st::core::toString(o.mode));
    }
    last_mode_ = o.mode;
  }
  void printSummary() const {
    using FM = st::core::AttitudeFallbackMode;
    auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
    const auto& fb = layer_.fallback();
    std::fprintf(stderr, "attitude_node uav%d: stopped; IMU rejected %llu, gyro saturated %llu, iterations open loop (no IMU) %llu, blind %llu, "
                 "stopped %llu, disarmed %llu, setpoints rejected %llu, gain changes %llu (refused %llu), "
                 "rotor fault residual max %.3f N m%s\n", ctx_.id.value(), u(imu_in_.health().rejected()), u(imu_saturated_), u(fb.steps(FM::kOpenLoop)),
                 u(fb.steps(FM::kBlindDescent)), u(fb.steps(FM::kStopped)), u(fb.steps(FM::kDisarmed)),
                 u(sp_health_.rejected()), u(gains_.applied()), u(gains_.refused()), layer_.rotorFault().maxResidual_Nm(),
                 layer_.output().rotor_fault ? " (LOST ROTOR)" : "");
  }

  const st::ros_util::UavNodeContext ctx_;  // first: the parameter check precedes the gain server
  st::stack::AttitudeLayer layer_;
  st::ros_util::GainReconfigure<swarm_teleop::AttitudeGainsConfig> gains_;
  std::unique_ptr<ll::LcmReader> lcm_;
  std::unique_ptr<lcm::LCM> lcm_tx_;
  st::ros_util::LcmHandler imu_handler_;
  ros::Subscriber sub_sp_, sub_odom_, sub_acc_;
  ros::Publisher pub_hb_;
  ros::Time t0_;
  ll::Inbox<st::wire::ImuSample> imu_in_;
  std::uint64_t imu_saturated_ = 0;  ///< samples with a gyro axis at full scale (unusable)
  st::core::InputHealth sp_health_, odom_health_;
  double yaw_rad_ = 0.0;
  Vec3 accel_ned_ = Vec3::Zero();
  std::uint64_t seq_ = 0, iter_ = 0;
  bool rotor_fault_logged_ = false;
  st::core::AttitudeFallbackMode last_mode_ = st::core::AttitudeFallbackMode::kNormal;
};

}  // namespace

int swarm_teleop::nodes::attitudeMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) { return AttitudeNode(nh, pnh).run(); }

