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
namespace wire = swarm_teleop::wire;
using st::core::Vec3;

namespace {

swarm_teleop::PositionGainsConfig gainsOf(const st::core::PositionControlParams& p) {
  swarm_teleop::PositionGainsConfig g;
  g.kp_xy = p.kp_p.x(), g.kp_z = p.kp_p.z();
  g.kd_xy = p.kd_p.x(), g.kd_z = p.kd_p.z();
  if (p.kp_p.x() != p.kp_p.y() || p.kd_p.x() != p.kd_p.y())
    ROS_WARN("position_node: x and y gains differ; a runtime change sets both to kp_xy / kd_xy");
  return g;
}

/// One UAV's position node: the position layer between its mocap link, its VP topic and its
/// outputs (setpoint, odom, accel, mocap, tf).
class PositionNode {
 public:
  PositionNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : ctx_(nh, pnh, st::ros_util::RtLoop::kPosition, st::ros_util::GainReconfigure<swarm_teleop::PositionGainsConfig>::paramNames()),
        layer_(st::config::positionLayerParams(ctx_.sc), ctx_.sc.startPosition_ned_m(ctx_.id)),
        // Runtime gains of eqs. (7)-(8) (dynamic_reconfigure, cfg/PositionGains.cfg): horizontal x = y.
        gains_(pnh, gainsOf(ctx_.sc.position), [this](const swarm_teleop::PositionGainsConfig& c) {
          layer_.setGains(Vec3(c.kp_xy, c.kp_xy, c.kp_z), Vec3(c.kd_xy, c.kd_xy, c.kd_z));
        }) {
    lcm_ = st::ros_util::openLcm(pnh, ll::Link::kMocap, ctx_.id);
    t0_ = ros::Time::now();
    mocap_handler_ = [this](const lcm::ReceiveBuffer* rb) { onMocap(rb); };
    st::ros_util::subscribeLcm(*lcm_, ll::channelName(ll::Link::kMocap, ctx_.id), &mocap_handler_);
    sub_vp_ = nh.subscribe<st::VpState>("vp", 4, [this](const st::VpState::ConstPtr& m) { onVp(*m); },
                                        ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
    pub_mocap_ = nh.advertise<geometry_msgs::PoseStamped>("mocap", 8);  // the raw pose, for rviz and the bag
    pub_sp_ = nh.advertise<st::AttitudeSetpoint>("setpoint", st::ros_util::kRecordedTopicQueue);
    pub_odom_ = nh.advertise<nav_msgs::Odometry>("odom", st::ros_util::kRecordedTopicQueue);
    pub_acc_ = nh.advertise<geometry_msgs::AccelStamped>("accel", 4);
  }

  int run() {
    st::ros_util::PeriodicLoop loop({"position", static_cast<double>(ctx_.sc.rates.position_hz), ctx_.realtime, ctx_.priority});
    const auto lockstep = st::ros_util::makeLockstepClock(ctx_.pnh, *lcm_, ctx_.id, "position");
    loop.setClock(lockstep.get());
    st::ros_util::LoopDiagnosticsPublisher diag(ctx_.pnh, "uav" + st::core::to_string(ctx_.id));
    diag.add(loop);
    diag.start();
    ROS_INFO("position_node uav%d: %d Hz, mocap on %s", ctx_.id.value(), ctx_.sc.rates.position_hz,
             ll::channelName(ll::Link::kMocap, ctx_.id).c_str());
    t0_ = ros::Time::now();
    loop.run([this](const ros::Time&, const ros::Time& now) { step(now); });
    std::fprintf(stderr, "position_node uav%d: stopped; mocap rejected %llu, VP rejected %llu, VP-hold iterations %llu, "
                 "gain changes %llu (refused %llu)\n",
                 ctx_.id.value(), static_cast<unsigned long long>(mocap_health_.rejected()),
                 static_cast<unsigned long long>(vp_health_.rejected()), static_cast<unsigned long long>(layer_.vpHoldSteps()),
                 static_cast<unsigned long long>(gains_.applied()), static_cast<unsigned long long>(gains_.refused()));
    return 0;
  }

 private:
  /// Every accepted pose goes into the tracker at once (sampling stamps), and out as "mocap".
  void onMocap(const lcm::ReceiveBuffer* rb) {
    st::wire::MocapSample s;
    auto r = ll::receiveMocap(rb->data, rb->data_size, ctx_.id, mocap_limits_, &mocap_seq_, &s);
    if (r == st::core::Rejection::kNone && !layer_.observeMocap(s.stamp_s, s.pos_ned_m, s.rpy_rad))
      r = layer_.tracker().health().last;
    mocap_health_.count(r);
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
    pub_mocap_.publish(pose);
  }
  void onVp(const st::VpState& m) {
    st::core::PositionReference r;
    const auto v = st::adapters::fromMsg(m, &r);
    vp_health_.count(v);
    if (v == st::core::Rejection::kNone) layer_.observeReference(st::ros_util::since(ros::Time::now(), t0_), r);
  }
  void step(const ros::Time& now) {
    if (st::ros_util::drainLcm(*lcm_) < 0) ROS_ERROR_THROTTLE(1.0, "uav%d: LCM receive error", ctx_.id.value());
    st::ros_util::drainRos(ctx_.nh);
    const st::stack::PositionLayerOutput& o = layer_.step(st::ros_util::since(now, t0_));
    if (!o.valid) return;  // nothing to control with yet: publish nothing (the Safe Module waits)
    const st::core::UavState& x = o.state;
    pub_sp_.publish(st::adapters::toMsg(o.setpoint, true, now));
    const st::core::Mat3 R = st::core::rotationFromEuler(Vec3(x.roll_rad, x.pitch_rad, x.yaw_rad));
    const nav_msgs::Odometry odom = st::adapters::toOdometry(x.pos_ned_m, x.vel_ned_mps, R, ctx_.id, now);
    pub_odom_.publish(odom);
    geometry_msgs::AccelStamped acc;
    acc.header = odom.header;
    acc.accel.linear = st::adapters::toVector3Enu(layer_.tracker().acceleration_ned_mps2());
    pub_acc_.publish(acc);
    geometry_msgs::TransformStamped tr;
    tr.header = odom.header;
    tr.child_frame_id = base_frame_;
    tr.transform.translation.x = odom.pose.pose.position.x;
    tr.transform.translation.y = odom.pose.pose.position.y;
    tr.transform.translation.z = odom.pose.pose.position.z;
    tr.transform.rotation = odom.pose.pose.orientation;
    if (tf_tick_++ % tf_div_ == 0) tf_.sendTransform(tr);  // ~30 Hz (node_support.hpp kTfRate_hz)
  }

  const st::ros_util::UavNodeContext ctx_;  // first: the parameter check precedes the gain server
  st::stack::PositionLayer layer_;
  st::ros_util::GainReconfigure<swarm_teleop::PositionGainsConfig> gains_;
  std::unique_ptr<ll::LcmReader> lcm_;
  st::ros_util::LcmHandler mocap_handler_;
  ros::Subscriber sub_vp_;
  ros::Publisher pub_mocap_, pub_sp_, pub_odom_, pub_acc_;
  tf2_ros::TransformBroadcaster tf_;
  ros::Time t0_;
  const wire::MocapLimits mocap_limits_{};
  ll::SeqFilter mocap_seq_;
  st::core::InputHealth mocap_health_, vp_health_;
  const int tf_div_ = st::ros_util::tfDivider(ctx_.sc.rates.position_hz);
  std::uint64_t tf_tick_ = 0;
  const std::string base_frame_ = st::adapters::uavFrame(ctx_.id, "base_link");
};

}  // namespace

int swarm_teleop::nodes::positionMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) { return PositionNode(nh, pnh).run(); }

