#include "swarm_teleop/core/mocap_tracker.hpp"

namespace swarm_teleop {
namespace core {

void MocapTrackerParams::validate() const {
  requireInRange("mocap_tracker.theta", theta, 0.05, 0.99);
  requireInRange("mocap_tracker.latency_s", latency_s, 0.0, 1.0);
  requireAbove("mocap_tracker.max_gap_s", max_gap_s, 0.0, 10.0);
  requireAbove("mocap_tracker.max_speed_mps", max_speed_mps, 0.0, 1e4);
  requireAbove("mocap_tracker.max_accel_mps2", max_accel_mps2, 0.0, 1e5);
}

MocapTracker::MocapTracker(const MocapTrackerParams& params) : p_((params.validate(), params)) {
  const double th = p_.theta;
  alpha_ = 1.0 - th * th * th;
  beta_ = 1.5 * (1.0 - th) * (1.0 - th) * (1.0 + th);
  gamma_ = 0.5 * (1.0 - th) * (1.0 - th) * (1.0 - th);
}

bool MocapTracker::update(double stamp_s, const Vec3& z) {
  if (!std::isfinite(stamp_s) || !allFinite(z)) {
    health_.count(Rejection::kNonFinite);
    return false;
  }
  if (n_ > 0 && stamp_s <= last_stamp_s_) {
    health_.count(Rejection::kStale);
    return false;
  }
  const double h = stamp_s - last_stamp_s_;
  if (n_ > 0 && h > p_.max_gap_s) {
    n_ = 0;
    ++reinits_;
  }
  if (n_ == 0) {  // first sample: position only
    x_ = z;
    v_.setZero();
    a_.setZero();
  } else if (n_ == 1) {  // second: the first difference
    v_ = (z - x_) / h;
    x_ = z;
  } else {
    x_ += v_ * h + 0.5 * a_ * h * h;
    v_ += a_ * h;
    const Vec3 r = z - x_;
    x_ += alpha_ * r;
    v_ += (beta_ / h) * r;
    a_ += (2.0 * gamma_ / (h * h)) * r;
    v_ = clampNorm(v_, p_.max_speed_mps);
    a_ = clampNorm(a_, p_.max_accel_mps2);
  }
  last_stamp_s_ = stamp_s;
  ++n_;
  health_.count(Rejection::kNone);
  output();
  return true;
}

void MocapTracker::output() {
  const double L = p_.latency_s;
  x_out_ = x_ + v_ * L + 0.5 * a_ * L * L;
  v_out_ = v_ + a_ * L;
  a_out_ = a_;
}

}  // namespace core
}  // namespace swarm_teleop
