#include "swarm_teleop/core/rotation.hpp"

#include <algorithm>

namespace swarm_teleop {
namespace core {

double wrapAngle(double a) {
  if (!std::isfinite(a)) return a;
  if (a > -kPi && a <= kPi) return a;
  double w = std::fmod(a + kPi, 2.0 * kPi);  // in (-2pi, 2pi)
  if (w <= 0.0) w += 2.0 * kPi;               // in (0, 2pi]
  return w - kPi;                             // in (-pi, pi]
}

Mat3 skew(const Vec3& a) {
  Mat3 S;
  S << 0.0, -a.z(), a.y(),  //
      a.z(), 0.0, -a.x(),   //
      -a.y(), a.x(), 0.0;
  return S;
}

namespace {

Mat3 rotXFrom(double c, double s) {
  Mat3 R;
  R << 1, 0, 0, 0, c, -s, 0, s, c;
  return R;
}

Mat3 rotYFrom(double c, double s) {
  Mat3 R;
  R << c, 0, s, 0, 1, 0, -s, 0, c;
  return R;
}

}  // namespace

Mat3 rotX(double phi) { return rotXFrom(std::cos(phi), std::sin(phi)); }

Mat3 rotY(double theta) { return rotYFrom(std::cos(theta), std::sin(theta)); }

Mat3 rotZ(double psi) {
  const double c = std::cos(psi), s = std::sin(psi);
  Mat3 R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}

Mat3 rotationFromEuler(const RollPitchTrig& rp, double psi) {
  // After eq. (5): R(eta) = Re3(psi) Re2(theta) Re1(phi).
  return rotZ(psi) * rotYFrom(rp.c_theta, rp.s_theta) * rotXFrom(rp.c_phi, rp.s_phi);
}

Mat3 rotationFromEuler(const Vec3& eta) { return rotationFromEuler(RollPitchTrig(eta(0), eta(1)), eta(2)); }

Eigen::Vector2d rollPitchFromRotation(const Mat3& R) {
  // R(2,0) = -sin(theta); R(2,1) = sin(phi)cos(theta); R(2,2) = cos(phi)cos(theta).
  const double s_theta = std::clamp(-R(2, 0), -1.0, 1.0);
  const double theta = std::asin(s_theta);
  // Gimbal lock: only psi -/+ phi is defined; choose phi = 0.
  if (std::abs(s_theta) > 1.0 - 1e-12) return Eigen::Vector2d(0.0, theta);
  return Eigen::Vector2d(wrapAngle(std::atan2(R(2, 1), R(2, 2))), theta);
}

Vec3 eulerFromRotation(const Mat3& R) {
  const Eigen::Vector2d rp = rollPitchFromRotation(R);
  // R(1,0) = cos(theta)sin(psi), R(0,0) = cos(theta)cos(psi); at gimbal lock (phi = 0)
  // R(0,1) = -sin(psi), R(1,1) = cos(psi).
  const bool lock = std::abs(std::clamp(-R(2, 0), -1.0, 1.0)) > 1.0 - 1e-12;
  const double psi = lock ? std::atan2(-R(0, 1), R(1, 1)) : std::atan2(R(1, 0), R(0, 0));
  return Vec3(rp.x(), rp.y(), wrapAngle(psi));
}

Mat3 eulerRateMatrix(const RollPitchTrig& rp) {
  const double sp = rp.s_phi, cp = rp.c_phi;
  double ct = rp.c_theta;
  const double st = rp.s_theta;
  // Singularity guard (see kMinCosPitch): keep the sign, bound the magnitude from below.
  if (std::abs(ct) < kMinCosPitch) ct = (ct < 0.0 ? -kMinCosPitch : kMinCosPitch);
  const double tt = st / ct;
  Mat3 T;
  T << 1.0, sp * tt, cp * tt,  //
      0.0, cp, -sp,            //
      0.0, sp / ct, cp / ct;
  return T;
}

Mat3 eulerRateMatrix(const Vec3& eta) { return eulerRateMatrix(RollPitchTrig(eta(0), eta(1))); }

Mat3 eulerRateMatrixInverse(const RollPitchTrig& rp) {
  const double sp = rp.s_phi, cp = rp.c_phi;
  const double st = rp.s_theta, ct = rp.c_theta;
  Mat3 Ti;
  Ti << 1.0, 0.0, -st,  //
      0.0, cp, sp * ct,  //
      0.0, -sp, cp * ct;
  return Ti;
}

Mat3 eulerRateMatrixInverse(const Vec3& eta) { return eulerRateMatrixInverse(RollPitchTrig(eta(0), eta(1))); }

Mat3 reorthonormalize(const Mat3& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  return q.toRotationMatrix();
}

}  // namespace core
}  // namespace swarm_teleop
