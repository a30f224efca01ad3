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
using st::core::Vec3;
using st::core::Vec4;

int swarm_teleop::nodes::attitudeMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
  const st::config::SystemConfig sc = st::ros_util::loadNodeSystem(pnh);
  const int id = st::ros_util::loadUavId(pnh, sc.formation.num_agents);
  const bool realtime = st::ros_util::optionalBoolParam(pnh, "realtime", true);
  const int priority = st::ros_util::loopPriority(pnh, st::ros_util::RtLoop::kAttitude);  // its loop and LCM thread (priorities.hpp)
  st::ros_util::rejectUnknownParams(pnh, st::ros_util::commonParams({}));

  st::stack::AttitudeLayer layer(st::config::attitudeLayerParams(sc));
  // Runtime gains of eq. (9) (dynamic_reconfigure, cfg/AttitudeGains.cfg): roll = pitch.
  swarm_teleop::AttitudeGainsConfig gains0;
  gains0.kp_roll_pitch = sc.attitude.kp_A.x(), gains0.kp_yaw = sc.attitude.kp_A.z();
  gains0.kd_roll_pitch = sc.attitude.kd_A.x(), gains0.kd_yaw = sc.attitude.kd_A.z();
  if (sc.attitude.kp_A.x() != sc.attitude.kp_A.y() || sc.attitude.kd_A.x() != sc.attitude.kd_A.y())
    ROS_WARN("attitude_node: roll and pitch gains differ; a runtime change sets both to the roll_pitch value");
  st::ros_util::GainReconfigure<swarm_teleop::AttitudeGainsConfig> gains(
      pnh, gains0, [&](const swarm_teleop::AttitudeGainsConfig& c) {
        layer.setGains(Vec3(c.kp_roll_pitch, c.kp_roll_pitch, c.kp_yaw), Vec3(c.kd_roll_pitch, c.kd_roll_pitch, c.kd_yaw));
      });
  auto lcm = st::ros_util::openLcm(pnh, ll::Link::kImu, id, realtime ? priority : 0);  // LCM receive thread at the loop's priority
  auto lcm_tx = st::ros_util::openLcmTx(pnh, ll::Port::kUavUp, id);  // the rotor commands (write only)

  // ---- inputs: callbacks only store the newest value (single thread: drained in the loop).
  ll::Inbox<st::links::ImuSample> imu_in;
  const ll::ImuLimits imu_limits = sc.imu_limits;
  ros::Time t0 = ros::Time::now();
  st::ros_util::LcmHandler imu_handler = [&](const lcm::ReceiveBuffer* rb) {
    swarm_teleop_lcm::imu_t m;
    st::links::ImuSample s;
    if (!ll::decodeLcm(rb->data, rb->data_size, &m)) return imu_in.countMalformed();
    const auto r = ll::fromLcm(m, id, imu_limits, &s);
    imu_in.offer(r, static_cast<std::uint64_t>(m.seq), s, st::ros_util::since(ros::Time::now(), t0));
  };
  st::ros_util::subscribeLcm(*lcm, ll::channelName(ll::Link::kImu, id), &imu_handler);

  st::core::InputHealth sp_health, odom_health;
  double yaw_rad = 0.0;
  Vec3 accel_ned = Vec3::Zero();
  ros::Subscriber sub_sp = nh.subscribe<st::AttitudeSetpoint>(
      "safe_setpoint", 4, [&](const st::AttitudeSetpoint::ConstPtr& m) {
        st::core::AttitudeSetpoint v;
        bool en = false;
        const auto r = st::adapters::fromMsg(*m, &v, &en);
        sp_health.count(r);
        if (r != st::core::Rejection::kNone) return;
        layer.observeSetpoint(st::ros_util::since(ros::Time::now(), t0), v, en);
      }, ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  ros::Subscriber sub_odom = nh.subscribe<nav_msgs::Odometry>("odom", 2, [&](const nav_msgs::Odometry::ConstPtr& m) {
    st::core::UavState s;
    const auto r = st::adapters::fromOdometry(*m, &s);
    odom_health.count(r);
    if (r == st::core::Rejection::kNone) yaw_rad = s.yaw_rad;
  }, ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  ros::Subscriber sub_acc = nh.subscribe<geometry_msgs::AccelStamped>("accel", 2, [&](const geometry_msgs::AccelStamped::ConstPtr& m) {
    const Vec3 a = st::adapters::fromEnu(m->accel.linear);
    if (a.allFinite()) accel_ned = a;
  }, ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  ros::Publisher pub_hb = nh.advertise<st::Heartbeat>("attitude_status", 4);

  st::ros_util::PeriodicLoop loop({"attitude", static_cast<double>(sc.rates.attitude_hz), realtime, priority});
  const auto lockstep = st::ros_util::makeLockstepClock(pnh, *lcm, id, "attitude");  // after the rotor command
  loop.setClock(lockstep.get());
  st::ros_util::LoopDiagnosticsPublisher diag(pnh, "uav" + std::to_string(id));
  diag.add(loop);
  diag.start();

  std::uint64_t seq = 0, iter = 0;
  bool rotor_fault_logged = false;
  st::core::AttitudeFallbackMode last_mode = st::core::AttitudeFallbackMode::kNormal;
  const int hb_div = std::max(1, sc.rates.attitude_hz / 100);  // heartbeat at 100 Hz
  ROS_INFO("attitude_node uav%d: %d Hz, LCM %s, filter %s", id, sc.rates.attitude_hz,
           ll::channelName(ll::Link::kImu, id).c_str(), sc.filter_aided ? "aided" : "paper");
  t0 = ros::Time::now();
  loop.run([&](const ros::Time&, const ros::Time& now) {
    if (st::ros_util::drainLcm(*lcm) < 0) ROS_ERROR_THROTTLE(1.0, "uav%d: LCM receive error", id);
    st::ros_util::drainRos(nh);
    const double t = st::ros_util::since(now, t0);
    // t is the iteration's scheduled time and a sample drained in it was received a little
    // after it (on the wall clock): such an age is 0, not negative (the Safe Module refuses
    // negative ages as malformed).
    const double imu_age_s =
        imu_in.has() ? std::max(0.0, t - imu_in.receivedAt_s()) : std::numeric_limits<double>::infinity();
    st::stack::ImuReading imu{imu_age_s, Vec3::Zero(), Vec3::Zero()};
    if (imu_in.has()) {
      imu.gyro_body_rps = imu_in.value().gyro_body_rps;
      imu.accel_body_mps2 = imu_in.value().accel_body_mps2;
      imu.stamp_s = imu_in.value().stamp_s;  // the board's sample time
    }
    const st::stack::AttitudeLayerOutput& o = layer.step(t, imu, yaw_rad, accel_ned);
    const bool imu_fresh = o.imu_fresh;
    if (o.rotor_fault && !rotor_fault_logged) {
      ROS_ERROR("uav%d attitude: lost rotor (residual %.2f N m): motors off", id,
                std::max(std::abs(layer.rotorFault().residual_Nm().x()), std::abs(layer.rotorFault().residual_Nm().y())));
      rotor_fault_logged = true;
    }
    if (o.mode != last_mode) {  // a fallback after normal flight is news; before the first setpoint it is the start
      using FM = st::core::AttitudeFallbackMode;
      const bool fallback_mode = o.mode == FM::kBlindDescent || o.mode == FM::kOpenLoop || o.mode == FM::kStopped;
      if (fallback_mode && layer.fallback().steps(FM::kNormal) > 0) {
        ROS_WARN("uav%d attitude: %s (fallback)", id, st::core::toString(o.mode));
      } else {
        ROS_INFO("uav%d attitude: %s", id, st::core::toString(o.mode));
      }
      last_mode = o.mode;
    }
    const Vec4 f_cmd = o.rotor_force_N;
    ll::RotorCommand cmd;
    cmd.stamp_s = imu_in.has() ? imu_in.value().stamp_s : 0.0;
    cmd.seq = ++seq;
    cmd.rotor_force_N = f_cmd;
    const auto out = ll::toLcm(cmd, id);
    lcm_tx->publish(ll::channelName(ll::Link::kRotorCommand, id), &out);
    if (++iter % hb_div == 0) {
      st::Heartbeat hb;
      hb.header.stamp = now;
      hb.id = static_cast<std::uint32_t>(id);
      hb.imu_fresh = imu_fresh;
      hb.imu_age_s = std::isfinite(imu_age_s) ? imu_age_s : 1e9;  // 1e9: no sample yet
      hb.loop_rate_hz = loop.achievedRate_hz();
      hb.rotor_fault = o.rotor_fault;
      pub_hb.publish(hb);
    }
  });
  using FM = st::core::AttitudeFallbackMode;
  std::fprintf(stderr, "attitude_node uav%d: stopped; IMU rejected %llu, iterations open loop (no IMU) %llu, blind %llu, "
           "stopped %llu, disarmed %llu, setpoints rejected %llu, gain changes %llu (refused %llu), "
           "rotor fault residual max %.3f N m%s\n", id,
           static_cast<unsigned long long>(imu_in.health().rejected()),
           static_cast<unsigned long long>(layer.fallback().steps(FM::kOpenLoop)),
           static_cast<unsigned long long>(layer.fallback().steps(FM::kBlindDescent)),
           static_cast<unsigned long long>(layer.fallback().steps(FM::kStopped)),
           static_cast<unsigned long long>(layer.fallback().steps(FM::kDisarmed)),
           static_cast<unsigned long long>(sp_health.rejected()), static_cast<unsigned long long>(gains.applied()),
           static_cast<unsigned long long>(gains.refused()), layer.rotorFault().maxResidual_Nm(),
           layer.output().rotor_fault ? " (LOST ROTOR)" : "");
  return 0;
}

