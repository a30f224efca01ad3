// The one place where ROS's frames meet the paper's (docs/ros.md, frames).
//
//   ROS (REP-103/105):  world ENU (x East, y North, z Up), body FLU (x forward, y left, z up)
//   core (the paper):   world NED (x North, y East, z Down), body FRD (x forward, y right, z down)
//
// Both world changes and both body changes are the same involution-like permutations:
//   v_enu = T v_ned with T = [[0,1,0],[1,0,0],[0,0,-1]]  (T = T^T = T^-1)
//   v_flu = B v_frd with B = diag(1, -1, -1)              (B = B^T = B^-1)
// so a rotation body -> world converts as R_enu_flu = T R_ned_frd B. Everything here is plain
// Eigen: the ROS message conversions (ros_conversions.hpp) call these and nothing else converts.
#pragma once

#include <Eigen/Geometry>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/rotation.hpp"

namespace swarm_teleop {
namespace adapters {

using core::Mat3;
using core::Vec3;

/// T: NED <-> ENU (its own inverse).
inline Mat3 nedEnuSwap() {
  Mat3 T;
  T << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  return T;
}
/// B: FRD <-> FLU (its own inverse).
inline Mat3 frdFluSwap() { return Vec3(1, -1, -1).asDiagonal(); }

/// World vectors (positions, velocities, accelerations, forces).
inline Vec3 nedToEnu(const Vec3& v_ned) { return Vec3(v_ned.y(), v_ned.x(), -v_ned.z()); }
inline Vec3 enuToNed(const Vec3& v_enu) { return Vec3(v_enu.y(), v_enu.x(), -v_enu.z()); }
/// Body vectors (rates, specific forces, torques).
inline Vec3 frdToFlu(const Vec3& v_frd) { return Vec3(v_frd.x(), -v_frd.y(), -v_frd.z()); }
inline Vec3 fluToFrd(const Vec3& v_flu) { return frdToFlu(v_flu); }

/// Rotations body -> world.
inline Mat3 rotationNedFrdToEnuFlu(const Mat3& R_ned_frd) { return nedEnuSwap() * R_ned_frd * frdFluSwap(); }
inline Mat3 rotationEnuFluToNedFrd(const Mat3& R_enu_flu) { return nedEnuSwap() * R_enu_flu * frdFluSwap(); }

/// Roll, pitch, yaw (ZYX, rotation.hpp) of the paper's NED/FRD attitude -> the ROS ENU/FLU one.
/// For the ZYX convention this is roll' = roll, pitch' = -pitch, yaw' = pi/2 - yaw (wrapped).
inline Vec3 rpyNedToEnu(const Vec3& rpy_ned) {
  return Vec3(rpy_ned.x(), -rpy_ned.y(), core::wrapAngle(0.5 * core::kPi - rpy_ned.z()));
}
inline Vec3 rpyEnuToNed(const Vec3& rpy_enu) { return rpyNedToEnu(rpy_enu); }  // involution

/// Quaternion of the ENU/FLU attitude (for tf and geometry_msgs) from the NED/FRD rotation.
inline Eigen::Quaterniond quaternionEnuFlu(const Mat3& R_ned_frd) {
  return Eigen::Quaterniond(rotationNedFrdToEnuFlu(R_ned_frd)).normalized();
}
/// NED/FRD rotation from an ENU/FLU quaternion (normalised first; a zero quaternion gives I).
inline Mat3 rotationNedFrdFromQuaternion(const Eigen::Quaterniond& q_enu_flu) {
  if (q_enu_flu.norm() < 1e-9) return Mat3::Identity();
  return rotationEnuFluToNedFrd(q_enu_flu.normalized().toRotationMatrix());
}

}  // namespace adapters
}  // namespace swarm_teleop
