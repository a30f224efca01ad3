#include "swarm_teleop/core/mocap_velocity.hpp"

#include <cmath>

namespace swarm_teleop {
namespace core {

void MocapVelocityParams::validate() const {
  requireInRange("mocap_velocity.tau_s", tau_s, 0.0, 1.0);
  requireInRange("mocap_velocity.accel_tau_s", accel_tau_s, 0.0, 1.0);
  requireAbove("mocap_velocity.max_gap_s", max_gap_s, 0.0, 10.0);
  requireAbove("mocap_velocity.max_speed_mps", max_speed_mps, 0.0, 1000.0);
  requireAbove("mocap_velocity.max_accel_mps2", max_accel_mps2, 0.0, 1e4);
}

MocapVelocityEstimator::MocapVelocityEstimator(const MocapVelocityParams& params) : p_(params) {
  p_.validate();
}

double MocapVelocityEstimator::lowPassGain(double dt_s, double tau_s) {
  // Exact ZOH step of tau y' = u - y; tau = 0 means no filtering (gain 1). -expm1 keeps the
  // gain accurate when dt << tau.
  return (tau_s > 0.0) ? -std::expm1(-dt_s / tau_s) : 1.0;
}

void MocapVelocityEstimator::initialise(double stamp_s, const Vec3& pos_ned_m) {
  last_pos_ = pos_ned_m;
  last_stamp_s_ = stamp_s;
  v_.setZero();
  a_.setZero();
  delay_s_ = 0.0;
  n_ = 1;
}

void MocapVelocityEstimator::reset() {
  last_pos_.setZero();
  last_stamp_s_ = 0.0;
  v_.setZero();
  a_.setZero();
  delay_s_ = 0.0;
  n_ = 0;
}

bool MocapVelocityEstimator::update(double stamp_s, const Vec3& pos_ned_m) {
  if (!std::isfinite(stamp_s) || !allFinite(pos_ned_m)) {
    health_.count(Rejection::kNonFinite);
    return false;
  }
  if (n_ == 0) {
    initialise(stamp_s, pos_ned_m);
    health_.count(Rejection::kNone);
    return true;
  }
  if (stamp_s == last_stamp_s_) {  // the same sample delivered twice
    health_.count(Rejection::kMalformed);
    return false;
  }
  if (stamp_s < last_stamp_s_) {  // out of order: older than what we already used
    health_.count(Rejection::kStale);
    return false;
  }
  health_.count(Rejection::kNone);
  const double dt = stamp_s - last_stamp_s_;
  if (dt > p_.max_gap_s) {
    ++reinits_;
    initialise(stamp_s, pos_ned_m);
    return true;
  }

  const Vec3 v_raw = (pos_ned_m - last_pos_) / dt;
  const double alpha = lowPassGain(dt, p_.tau_s);
  Vec3 v_new = (n_ == 1) ? v_raw : Vec3(v_ + alpha * (v_raw - v_));
  if (v_new.norm() > p_.max_speed_mps) {
    v_new = clampNorm(v_new, p_.max_speed_mps);
    ++clamps_;
  }
  if (n_ >= 2) {
    // The first velocity (n_ == 1 -> 2) has no predecessor, so a stays 0 until the third sample.
    const Vec3 a_raw = (v_new - v_) / dt;
    const double beta = lowPassGain(dt, p_.accel_tau_s);
    a_ += beta * (a_raw - a_);
    if (a_.norm() > p_.max_accel_mps2) {
      a_ = clampNorm(a_, p_.max_accel_mps2);
      ++clamps_;
    }
  }
  v_ = v_new;
  // dt/2 (midpoint of the difference) + dt (1 - alpha) / alpha (first-order lag on a ramp).
  delay_s_ = 0.5 * dt + dt * (1.0 - alpha) / alpha;
  last_pos_ = pos_ned_m;
  last_stamp_s_ = stamp_s;
  if (n_ < 3) ++n_;
  return true;
}

}  // namespace core
}  // namespace swarm_teleop
