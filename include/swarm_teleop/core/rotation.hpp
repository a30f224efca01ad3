// Attitude kinematics of Section II-B: RPY (ZYX) Euler angles eta = (phi, theta, psi) of the
// body NED frame w.r.t. the inertial NED frame, R(eta) = Re3(psi) Re2(theta) Re1(phi) (after
// eq. (5)), the Euler-rate map T(eta) of eq. (4) (eta_dot = T(eta) w, w body rate), and the
// skew operator S(a) of eq. (2) (S(a) b = a x b).
#pragma once

#include <cmath>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace core {

/// Smallest |cos(theta)| used by eulerRateMatrix() [-]. Near theta = +-pi/2 (gimbal lock) the
/// true T(eta) is unbounded; clamping |cos(theta)| from below to 1e-3 (theta within 0.057 deg of
/// +-pi/2) keeps every entry below 1e3 in magnitude, so no NaN/Inf can appear, at the price of a
/// wrong (but finite) Euler rate inside that tiny band. The controllers limit tilt far below.
constexpr double kMinCosPitch = 1e-3;

/// Wraps an angle [rad] to (-pi, pi]. Non-finite input is returned unchanged.
double wrapAngle(double angle_rad);

/// Skew-symmetric matrix S(a) with S(a) b = a x b (eq. (2)).
Mat3 skew(const Vec3& a);

/// Elementary rotations R_{e1}(phi), R_{e2}(theta), R_{e3}(psi) [rad] (active, right-handed).
Mat3 rotX(double phi_rad);
Mat3 rotY(double theta_rad);
Mat3 rotZ(double psi_rad);

/// R(eta) = Re3(psi) Re2(theta) Re1(phi): body NED frame -> inertial NED frame (after eq. (5)).
/// eta = (roll phi, pitch theta, yaw psi) [rad], any finite values.
Mat3 rotationFromEuler(const Vec3& eta_rad);

/// The sines and cosines of roll phi and pitch theta [rad], computed once and shared by the
/// functions below that take them: a step that needs R(eta), T(eta) and T^{-1}(eta) at the same
/// angles pays two sin/cos pairs instead of one pair per use. The overloads taking a Vec3 compute
/// the same values and call these, so both give bit-identical results.
struct RollPitchTrig {
  double s_phi, c_phi, s_theta, c_theta;
  RollPitchTrig(double phi_rad, double theta_rad)
      : s_phi(std::sin(phi_rad)), c_phi(std::cos(phi_rad)),
        s_theta(std::sin(theta_rad)), c_theta(std::cos(theta_rad)) {}
};

/// rotationFromEuler with roll and pitch given by their sines and cosines.
Mat3 rotationFromEuler(const RollPitchTrig& rp, double psi_rad);

/// Inverse of rotationFromEuler for R in SO(3): returns phi in (-pi, pi], theta in [-pi/2, pi/2],
/// psi in (-pi, pi]. At gimbal lock (|R(2,0)| ~ 1) roll is set to 0 and the whole rotation
/// about the vertical is put into yaw (the split is not unique there).
Vec3 eulerFromRotation(const Mat3& R_body_to_ned);

/// Roll and pitch of eulerFromRotation(R) (the same values, gimbal-lock rule included), without
/// the yaw's atan2: (phi, theta) [rad].
Eigen::Vector2d rollPitchFromRotation(const Mat3& R_body_to_ned);

/// T(eta) of eq. (4): eta_dot = T(eta) w with w the body angular rate [rad/s]:
///   [1  sin(phi) tan(theta)  cos(phi) tan(theta)]
///   [0  cos(phi)             -sin(phi)          ]
///   [0  sin(phi)/cos(theta)  cos(phi)/cos(theta)]
/// Singular at cos(theta) = 0: |cos(theta)| is clamped from below to kMinCosPitch (sign kept).
Mat3 eulerRateMatrix(const Vec3& eta_rad);
Mat3 eulerRateMatrix(const RollPitchTrig& rp);

/// T^{-1}(eta): w = T^{-1}(eta) eta_dot. Exact and bounded for every eta (no singularity):
///   [1  0          -sin(theta)         ]
///   [0  cos(phi)   sin(phi) cos(theta) ]
///   [0  -sin(phi)  cos(phi) cos(theta) ]
Mat3 eulerRateMatrixInverse(const Vec3& eta_rad);
Mat3 eulerRateMatrixInverse(const RollPitchTrig& rp);

/// Projects a near-orthonormal matrix back onto SO(3) (via a normalised quaternion).
Mat3 reorthonormalize(const Mat3& R);

}  // namespace core
}  // namespace swarm_teleop
