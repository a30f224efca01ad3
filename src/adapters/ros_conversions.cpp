#include "swarm_teleop/adapters/ros_conversions.hpp"

#include <cmath>
#include <string>

namespace swarm_teleop {
namespace adapters {

namespace {
using core::Rejection;
using core::Vec3;

bool finite(const geometry_msgs::Vector3& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
bool finite(const geometry_msgs::Point& v) {
  return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
}  // namespace

std::string uavFrame(core::UavId id, const char* child) { return "uav" + core::to_string(id) + "/" + child; }

geometry_msgs::Vector3 toVector3Enu(const Vec3& v_ned) {
  const Vec3 e = nedToEnu(v_ned);
  geometry_msgs::Vector3 m;
  m.x = e.x();
  m.y = e.y();
  m.z = e.z();
  return m;
}
geometry_msgs::Point toPointEnu(const Vec3& p_ned) {
  const Vec3 e = nedToEnu(p_ned);
  geometry_msgs::Point m;
  m.x = e.x();
  m.y = e.y();
  m.z = e.z();
  return m;
}
Vec3 fromEnu(const geometry_msgs::Vector3& v) { return enuToNed(Vec3(v.x, v.y, v.z)); }
Vec3 fromEnu(const geometry_msgs::Point& p) { return enuToNed(Vec3(p.x, p.y, p.z)); }

VpState toMsg(const core::VpState& vp, core::UavId id, std::uint64_t seq, const ros::Time& stamp) {
  VpState m;
  m.header.stamp = stamp;
  m.header.frame_id = kWorldFrame;
  m.id = static_cast<std::uint32_t>(id.value());
  m.seq = seq;
  m.position = toPointEnu(vp.p_ned_m);
  m.velocity = toVector3Enu(vp.dp_ned_mps);
  m.acceleration = toVector3Enu(vp.ddp_ned_mps2);
  m.u_t = toVector3Enu(vp.ut_ned_mps);
  m.u_c = toVector3Enu(vp.uc_ned_mps);
  m.u_o = toVector3Enu(vp.uo_ned_mps);
  return m;
}

Rejection fromMsg(const VpState& m, core::PositionReference* out) {
  if (!finite(m.position) || !finite(m.velocity) || !finite(m.acceleration)) return Rejection::kNonFinite;
  out->p_ned_m = fromEnu(m.position);
  out->dp_ned_mps = fromEnu(m.velocity);
  out->ddp_ned_mps2 = fromEnu(m.acceleration);
  return Rejection::kNone;
}

Rejection vpPositionFromMsg(const VpState& m, Vec3* p) {
  if (!finite(m.position)) return Rejection::kNonFinite;
  *p = fromEnu(m.position);
  return Rejection::kNone;
}

HapticFeedback toMsg(const core::HapticFeedbackSample& y, const ros::Time& stamp) {
  HapticFeedback m;
  m.header.stamp = stamp;
  m.header.frame_id = kWorldFrame;
  m.id = static_cast<std::uint32_t>(y.id.value());
  m.seq = y.seq;
  m.velocity = toVector3Enu(y.vel_ned_mps);
  m.obstacle_action = toVector3Enu(y.obstacle_ned_mps);
  return m;
}

Rejection fromMsg(const HapticFeedback& m, int num_agents, core::HapticFeedbackSample* out) {
  if (!finite(m.velocity) || !finite(m.obstacle_action)) return Rejection::kNonFinite;
  // Compared unsigned: an id >= 2^31 cast to int first would turn negative and pass (found by
  // the fuzz harness test/fuzz/fuzz_ros_adapters.cpp).
  if (num_agents < 1 || m.id < 1 || m.id > static_cast<std::uint32_t>(num_agents) || m.seq == 0)
    return Rejection::kMalformed;
  out->id = core::UavId(static_cast<int>(m.id));
  out->seq = m.seq;
  out->vel_ned_mps = fromEnu(m.velocity);
  out->obstacle_ned_mps = fromEnu(m.obstacle_action);
  return Rejection::kNone;
}

MasterCommand toMasterMsg(const Vec3& q_ned_m, std::uint64_t seq, const ros::Time& stamp) {
  MasterCommand m;
  m.header.stamp = stamp;
  m.header.frame_id = kWorldFrame;
  m.seq = seq;
  m.q = toVector3Enu(q_ned_m);
  return m;
}

Rejection fromMsg(const MasterCommand& m, Vec3* q) {
  if (!finite(m.q)) return Rejection::kNonFinite;
  *q = fromEnu(m.q);
  return Rejection::kNone;
}

AttitudeSetpoint toMsg(const core::AttitudeSetpoint& sp, bool motors_enabled, const ros::Time& stamp) {
  AttitudeSetpoint m;
  m.header.stamp = stamp;
  m.header.frame_id = kWorldFrame;
  const Vec3 rpy = rpyNedToEnu(Vec3(sp.roll_rad, sp.pitch_rad, sp.yaw_rad));
  m.thrust_N = sp.thrust_N;
  m.roll_rad = rpy.x();
  m.pitch_rad = rpy.y();
  m.yaw_rad = rpy.z();
  m.motors_enabled = motors_enabled;
  return m;
}

Rejection fromMsg(const AttitudeSetpoint& m, core::AttitudeSetpoint* out, bool* motors_enabled) {
  if (!std::isfinite(m.thrust_N) || !std::isfinite(m.roll_rad) || !std::isfinite(m.pitch_rad) ||
      !std::isfinite(m.yaw_rad))
    return Rejection::kNonFinite;
  const Vec3 rpy = rpyEnuToNed(Vec3(m.roll_rad, m.pitch_rad, m.yaw_rad));
  out->thrust_N = m.thrust_N;
  out->roll_rad = rpy.x();
  out->pitch_rad = rpy.y();
  out->yaw_rad = rpy.z();
  *motors_enabled = m.motors_enabled;
  return Rejection::kNone;
}

nav_msgs::Odometry toOdometry(const Vec3& pos_ned_m, const Vec3& vel_ned_mps, const core::Mat3& R_ned_frd,
                              core::UavId id, const ros::Time& stamp) {
  nav_msgs::Odometry m;
  m.header.stamp = stamp;
  m.header.frame_id = kWorldFrame;
  m.child_frame_id = uavFrame(id, "base_link");
  m.pose.pose.position = toPointEnu(pos_ned_m);
  const Eigen::Quaterniond q = quaternionEnuFlu(R_ned_frd);
  m.pose.pose.orientation.w = q.w();
  m.pose.pose.orientation.x = q.x();
  m.pose.pose.orientation.y = q.y();
  m.pose.pose.orientation.z = q.z();
  m.twist.twist.linear = toVector3Enu(vel_ned_mps);
  return m;
}

Rejection fromOdometry(const nav_msgs::Odometry& m, core::UavState* out) {
  const auto& o = m.pose.pose.orientation;
  if (!finite(m.pose.pose.position) || !finite(m.twist.twist.linear) || !std::isfinite(o.w) ||
      !std::isfinite(o.x) || !std::isfinite(o.y) || !std::isfinite(o.z))
    return Rejection::kNonFinite;
  const Eigen::Quaterniond q(o.w, o.x, o.y, o.z);
  if (q.norm() < 0.5 || q.norm() > 1.5) return Rejection::kMalformed;
  const Vec3 rpy = core::eulerFromRotation(rotationNedFrdFromQuaternion(q));
  out->pos_ned_m = fromEnu(m.pose.pose.position);
  out->vel_ned_mps = fromEnu(m.twist.twist.linear);
  out->roll_rad = rpy.x();
  out->pitch_rad = rpy.y();
  out->yaw_rad = rpy.z();
  return Rejection::kNone;
}

}  // namespace adapters
}  // namespace swarm_teleop
