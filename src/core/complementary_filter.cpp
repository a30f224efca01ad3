#include "swarm_teleop/core/complementary_filter.hpp"

#include <algorithm>

#include "swarm_teleop/core/rotation.hpp"

namespace swarm_teleop {
namespace core {

void ComplementaryFilterParams::validate() const {
  requireAbove("complementary_filter.gain_k_per_s", gain_k_per_s, 0.0, 100.0);
  requireAbove("complementary_filter.dt_s", dt_s, 0.0, 0.1);
  requireInRange("complementary_filter.accel_trust_full_dev", accel_trust_full_dev, 0.0, 0.999);
  requireAbove("complementary_filter.accel_trust_zero_dev", accel_trust_zero_dev,
               accel_trust_full_dev, 10.0);
  requireAbove("complementary_filter.accel_saturation_mps2", accel_saturation_mps2, 0.0, 1000.0);
  requireAbove("complementary_filter.max_rate_rps", max_rate_rps, 0.0, 1000.0);
  requireAbove("complementary_filter.max_accel_mps2", max_accel_mps2, 0.0, 1e4);
}

ComplementaryFilter::ComplementaryFilter(const ComplementaryFilterParams& params) : p_(params) {
  p_.validate();
}

double ComplementaryFilter::accelRoll(const Vec3& a) { return std::atan2(-a.y(), -a.z()); }

double ComplementaryFilter::accelPitch(const Vec3& a) {
  return std::atan2(a.x(), std::hypot(a.y(), a.z()));
}

double ComplementaryFilter::accelTrust(const Vec3& a) const {
  // A clipped axis means the measured direction is wrong: no trust at all.
  if (a.cwiseAbs().maxCoeff() >= 0.995 * p_.accel_saturation_mps2) return 0.0;
  const double dev = std::abs(a.norm() / kGravity_mps2 - 1.0);
  if (dev <= p_.accel_trust_full_dev) return 1.0;
  if (dev >= p_.accel_trust_zero_dev) return 0.0;
  return (p_.accel_trust_zero_dev - dev) / (p_.accel_trust_zero_dev - p_.accel_trust_full_dev);
}

void ComplementaryFilter::reset(double roll_rad, double pitch_rad) {
  if (!std::isfinite(roll_rad) || !std::isfinite(pitch_rad)) {
    health_.count(Rejection::kNonFinite);
    return;
  }
  est_.roll_rad = wrapAngle(roll_rad);
  est_.pitch_rad = std::clamp(pitch_rad, -kPi / 2.0, kPi / 2.0);
  initialised_ = true;
}

bool ComplementaryFilter::accept(const Vec3& w, const Vec3& a) {
  if (!allFinite(w) || !allFinite(a)) {
    health_.count(Rejection::kNonFinite);
    return false;  // estimate held
  }
  if (w.cwiseAbs().maxCoeff() > p_.max_rate_rps || a.cwiseAbs().maxCoeff() > p_.max_accel_mps2) {
    health_.count(Rejection::kOutOfRange);
    return false;  // estimate held
  }
  return true;
}

RollPitchEstimate ComplementaryFilter::update(const Vec3& w, const Vec3& a) {
  if (!accept(w, a)) return est_;
  health_.count(Rejection::kNone);
  return step(w, a, accelTrust(a), RollPitchTrig(est_.roll_rad, est_.pitch_rad));
}

RollPitchEstimate ComplementaryFilter::updateCompensated(const Vec3& w, const Vec3& a,
                                                         const Vec3& accel_ned, double yaw) {
  if (!accept(w, a)) return est_;
  if (!allFinite(accel_ned) || !std::isfinite(yaw)) {
    health_.count(Rejection::kNonFinite);
    return est_;
  }
  if (accel_ned.norm() > p_.max_accel_mps2) {
    health_.count(Rejection::kOutOfRange);
    return est_;
  }
  health_.count(Rejection::kNone);
  const RollPitchTrig rp(est_.roll_rad, est_.pitch_rad);
  const Mat3 R_hat = rotationFromEuler(rp, yaw);
  const Vec3 a_gravity = a - R_hat.transpose() * accel_ned;  // = -g R^T e3 when exact
  // A clipped raw axis still means no trust; otherwise judge the compensated vector.
  const bool clipped = a.cwiseAbs().maxCoeff() >= 0.995 * p_.accel_saturation_mps2;
  const double trust = clipped ? 0.0 : accelTrust(a_gravity);
  return step(w, a_gravity, trust, rp);
}

RollPitchEstimate ComplementaryFilter::step(const Vec3& w, const Vec3& a, double trust,
                                            const RollPitchTrig& rp) {
  last_trust_ = trust;
  const double a_phi = accelRoll(a);
  const double a_theta = accelPitch(a);
  if (!initialised_ && p_.init_from_accel && trust >= 1.0) {
    est_.roll_rad = a_phi;
    est_.pitch_rad = a_theta;
    initialised_ = true;
    return est_;
  }
  initialised_ = true;

  // First two rows of eq. (4): Euler rates of roll and pitch at the current estimate.
  const Vec3 eta_dot = eulerRateMatrix(rp) * w;

  // Exact zero-order-hold step of x' = w_eta + k_eff (a_eta - x).
  const double k = p_.gain_k_per_s * trust;
  const double one_minus_alpha = -std::expm1(-k * p_.dt_s);  // 1 - e^{-k dt}, exact for small k
  const double rate_gain = (k > 1e-12) ? one_minus_alpha / k : p_.dt_s;

  const double roll =
      est_.roll_rad + one_minus_alpha * wrapAngle(a_phi - est_.roll_rad) + rate_gain * eta_dot(0);
  const double pitch =
      est_.pitch_rad + one_minus_alpha * (a_theta - est_.pitch_rad) + rate_gain * eta_dot(1);

  // Pitch stays in the Euler range; eta_dot is bounded (T is guarded) so both are finite.
  est_.roll_rad = wrapAngle(roll);
  est_.pitch_rad = std::clamp(pitch, -kPi / 2.0, kPi / 2.0);
  return est_;
}

}  // namespace core
}  // namespace swarm_teleop
