// position_node (per UAV, ~120 Hz): the on-board computer's outer loop of Section III-C, the
// stack's position layer (stack::PositionLayer: the mocap tracker, the VP hold, eqs. (7)-(8)):
//   motion capture (LCM "UAV<i>_MOCAP") -> core::MocapTracker (x, x_dot, x_ddot)
//   VP reference (ROS "vp": p, p_dot, p_ddot) -> eqs. (7)-(8) -> "setpoint" (to the Safe Module)
// and the tracked state for everyone else: "odom" (nav_msgs, world ENU), "accel" (filter aid)
// the raw pose as received ("mocap", for rviz and the bag) and tf world -> uav<i>/base_link. A stale VP (0.2 s) is replaced by a hold of its last
// position with zero velocity and acceleration (counted); the Safe Module watches this node.
#include <geometry_msgs/AccelStamped.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <cstdio>
#include <tf2_ros/transform_broadcaster.h>

#include <lcm/lcm-cpp.hpp>

#include "swarm_teleop/AttitudeSetpoint.h"
#include "swarm_teleop/PositionGainsConfig.h"
#include "swarm_teleop/VpState.h"
#include "swarm_teleop/adapters/ros_conversions.hpp"
#include "swarm_teleop/stack/position_layer.hpp"
#include "swarm_teleop/core/rotation.hpp"
#include "swarm_teleop/ros/gain_reconfigure.hpp"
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

int swarm_teleop::nodes::positionMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
  const st::config::SystemConfig sc = st::ros_util::loadNodeSystem(pnh);
  const int id = st::ros_util::loadUavId(pnh, sc.formation.num_agents);
  const bool realtime = st::ros_util::optionalBoolParam(pnh, "realtime", true);
  const int priority = st::ros_util::loopPriority(pnh, st::ros_util::RtLoop::kPosition);  // its loop and LCM thread (priorities.hpp)
  st::ros_util::rejectUnknownParams(pnh, st::ros_util::commonParams({}));

  st::stack::PositionLayer layer(st::config::positionLayerParams(sc), sc.startPosition_ned_m(id));
  // Runtime gains of eqs. (7)-(8) (dynamic_reconfigure, cfg/PositionGains.cfg): horizontal x = y.
  swarm_teleop::PositionGainsConfig gains0;
  gains0.kp_xy = sc.position.kp_p.x(), gains0.kp_z = sc.position.kp_p.z();
  gains0.kd_xy = sc.position.kd_p.x(), gains0.kd_z = sc.position.kd_p.z();
  if (sc.position.kp_p.x() != sc.position.kp_p.y() || sc.position.kd_p.x() != sc.position.kd_p.y())
    ROS_WARN("position_node: x and y gains differ; a runtime change sets both to kp_xy / kd_xy");
  st::ros_util::GainReconfigure<swarm_teleop::PositionGainsConfig> gains(
      pnh, gains0, [&](const swarm_teleop::PositionGainsConfig& c) {
        layer.setGains(Vec3(c.kp_xy, c.kp_xy, c.kp_z), Vec3(c.kd_xy, c.kd_xy, c.kd_z));
      });
  auto lcm = st::ros_util::openLcm(pnh, ll::Link::kMocap, id, realtime ? priority : 0);  // LCM receive thread at the loop's priority

  ros::Time t0 = ros::Time::now();
  // ---- mocap: every accepted sample goes into the tracker at once (sampling stamps).
  ll::MocapLimits mocap_limits;
  st::core::InputHealth mocap_health;
  ll::SeqFilter mocap_seq;
  // The raw tracker pose as received (for rviz and the recording).
  ros::Publisher pub_mocap = nh.advertise<geometry_msgs::PoseStamped>("mocap", 8);
  st::ros_util::LcmHandler mocap_handler = [&](const lcm::ReceiveBuffer* rb) {
    st::links::MocapSample s;
    auto r = ll::receiveMocap(rb->data, rb->data_size, id, mocap_limits, &mocap_seq, &s);
    if (r == st::core::Rejection::kNone && !layer.observeMocap(s.stamp_s, s.pos_ned_m, s.rpy_rad))
      r = layer.tracker().health().last;
    mocap_health.count(r);
    if (r != st::core::Rejection::kNone) return;
    geometry_msgs::PoseStamped pose;
    pose.header.stamp = ros::Time::now();
    pose.header.frame_id = st::adapters::kWorldFrame;
    pose.pose.position = st::adapters::toPointEnu(s.pos_ned_m);
    const Eigen::Quaterniond q = st::adapters::quaternionEnuFlu(st::core::rotationFromEuler(s.rpy_rad));
    pose.pose.orientation.w = q.w();
    pose.pose.orientation.x = q.x();
    pose.pose.orientation.y = q.y();
    pose.pose.orientation.z = q.z();
    pub_mocap.publish(pose);
  };
  st::ros_util::subscribeLcm(*lcm, ll::channelName(ll::Link::kMocap, id), &mocap_handler);

  // ---- the VP reference.
  st::core::InputHealth vp_health;
  ros::Subscriber sub_vp = nh.subscribe<st::VpState>("vp", 4, [&](const st::VpState::ConstPtr& m) {
    st::core::PositionReference r;
    const auto v = st::adapters::fromMsg(*m, &r);
    vp_health.count(v);
    if (v != st::core::Rejection::kNone) return;
    layer.observeReference(st::ros_util::since(ros::Time::now(), t0), r);
  }, ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());

  ros::Publisher pub_sp = nh.advertise<st::AttitudeSetpoint>("setpoint", st::ros_util::kRecordedTopicQueue);
  ros::Publisher pub_odom = nh.advertise<nav_msgs::Odometry>("odom", st::ros_util::kRecordedTopicQueue);
  ros::Publisher pub_acc = nh.advertise<geometry_msgs::AccelStamped>("accel", 4);
  tf2_ros::TransformBroadcaster tf;

  st::ros_util::PeriodicLoop loop({"position", static_cast<double>(sc.rates.position_hz), realtime, priority});
  const auto lockstep = st::ros_util::makeLockstepClock(pnh, *lcm, id, "position");
  loop.setClock(lockstep.get());
  st::ros_util::LoopDiagnosticsPublisher diag(pnh, "uav" + std::to_string(id));
  diag.add(loop);
  diag.start();
  const int tf_div = st::ros_util::tfDivider(sc.rates.position_hz);
  std::uint64_t tf_tick = 0;
  const std::string base_frame = st::adapters::uavFrame(id, "base_link");
  ROS_INFO("position_node uav%d: %d Hz, mocap on %s", id, sc.rates.position_hz,
           ll::channelName(ll::Link::kMocap, id).c_str());
  t0 = ros::Time::now();
  loop.run([&](const ros::Time&, const ros::Time& now) {
    if (st::ros_util::drainLcm(*lcm) < 0) ROS_ERROR_THROTTLE(1.0, "uav%d: LCM receive error", id);
    st::ros_util::drainRos(nh);
    const double t = st::ros_util::since(now, t0);
    const st::stack::PositionLayerOutput& o = layer.step(t);
    if (!o.valid) return;  // nothing to control with yet: publish nothing (the Safe Module waits)
    const st::core::UavState& x = o.state;
    pub_sp.publish(st::adapters::toMsg(o.setpoint, true, now));
    const st::core::Mat3 R = st::core::rotationFromEuler(Vec3(x.roll_rad, x.pitch_rad, x.yaw_rad));
    const nav_msgs::Odometry odom = st::adapters::toOdometry(x.pos_ned_m, x.vel_ned_mps, R, id, now);
    pub_odom.publish(odom);
    geometry_msgs::AccelStamped acc;
    acc.header = odom.header;
    acc.accel.linear = st::adapters::toVector3Enu(layer.tracker().acceleration_ned_mps2());
    pub_acc.publish(acc);
    geometry_msgs::TransformStamped tr;
    tr.header = odom.header;
    tr.child_frame_id = base_frame;
    tr.transform.translation.x = odom.pose.pose.position.x;
    tr.transform.translation.y = odom.pose.pose.position.y;
    tr.transform.translation.z = odom.pose.pose.position.z;
    tr.transform.rotation = odom.pose.pose.orientation;
    if (tf_tick++ % tf_div == 0) tf.sendTransform(tr);  // ~30 Hz (node_support.hpp kTfRate_hz)
  });
  std::fprintf(stderr, "position_node uav%d: stopped; mocap rejected %llu, VP rejected %llu, VP-hold iterations %llu, "
               "gain changes %llu (refused %llu)\n",
           id, static_cast<unsigned long long>(mocap_health.rejected()),
           static_cast<unsigned long long>(vp_health.rejected()), static_cast<unsigned long long>(layer.vpHoldSteps()),
           static_cast<unsigned long long>(gains.applied()), static_cast<unsigned long long>(gains.refused()));
  return 0;
}

