// ROS messages <-> core structs. Every conversion between a ROS topic (ENU/FLU, REP-103) and
// the core (NED/FRD, the paper) goes through here and through frames.hpp, nowhere else.
// fromMsg() functions validate: a message with a NaN/Inf field (or a bad id) is rejected
// (the returned Rejection says why) and *out is left untouched, so nothing bad reaches a core
// object; the caller counts the rejection in its InputHealth.
#pragma once

#include <geometry_msgs/Point.h>
#include <geometry_msgs/Vector3.h>
#include <nav_msgs/Odometry.h>
#include <ros/time.h>

#include "swarm_teleop/AttitudeSetpoint.h"
#include "swarm_teleop/HapticFeedback.h"
#include "swarm_teleop/MasterCommand.h"
#include "swarm_teleop/VpState.h"
#include "swarm_teleop/adapters/frames.hpp"
#include "swarm_teleop/core/attitude_control.hpp"
#include "swarm_teleop/core/haptic_feedback.hpp"
#include "swarm_teleop/core/position_control.hpp"
#include "swarm_teleop/core/rigid_body_model.hpp"
#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/core/vp_integrator.hpp"

namespace swarm_teleop {
namespace adapters {

/// The world frame id of every ROS topic and of tf.
constexpr const char* kWorldFrame = "world";
/// "uav<id>/base_link", "uav<id>/vp".
std::string uavFrame(core::UavId id, const char* child);

// ---- primitives (NED core vector <-> ENU message field)
geometry_msgs::Vector3 toVector3Enu(const core::Vec3& v_ned);
geometry_msgs::Point toPointEnu(const core::Vec3& p_ned);
core::Vec3 fromEnu(const geometry_msgs::Vector3& v_enu);
core::Vec3 fromEnu(const geometry_msgs::Point& p_enu);

// ---- VP state (vp_node -> neighbours, position_node)
VpState toMsg(const core::VpState& vp, core::UavId id, std::uint64_t seq, const ros::Time& stamp);
/// The reference of eq. (7) from a VP message. Rejects non-finite fields.
core::Rejection fromMsg(const VpState& msg, core::PositionReference* out);
/// Only the VP position (neighbour exchange, eq. (11)).
core::Rejection vpPositionFromMsg(const VpState& msg, core::Vec3* p_ned_m);

// ---- y_i (vp_node -> master)
HapticFeedback toMsg(const core::HapticFeedbackSample& y, const ros::Time& stamp);
core::Rejection fromMsg(const HapticFeedback& msg, int num_agents, core::HapticFeedbackSample* out);

// ---- q(k) (master -> vp_node)
MasterCommand toMasterMsg(const core::Vec3& q_ned_m, std::uint64_t seq, const ros::Time& stamp);
core::Rejection fromMsg(const MasterCommand& msg, core::Vec3* q_ned_m);

// ---- attitude setpoint (position_node -> safe_module -> attitude_node)
AttitudeSetpoint toMsg(const core::AttitudeSetpoint& sp, bool motors_enabled, const ros::Time& stamp);
core::Rejection fromMsg(const AttitudeSetpoint& msg, core::AttitudeSetpoint* out, bool* motors_enabled);

// ---- UAV state from the tracker (position_node -> safe_module, attitude_node, rviz)
/// Odometry in "world" ENU with child frame uav<i>/base_link (FLU); twist in the world frame
/// (documented deviation from REP-105's child-frame twist, so that velocities read directly).
nav_msgs::Odometry toOdometry(const core::Vec3& pos_ned_m, const core::Vec3& vel_ned_mps,
                              const core::Mat3& R_ned_frd, core::UavId id, const ros::Time& stamp);
core::Rejection fromOdometry(const nav_msgs::Odometry& msg, core::UavState* out);

}  // namespace adapters
}  // namespace swarm_teleop
