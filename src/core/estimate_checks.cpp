#include "swarm_teleop/core/estimate_checks.hpp"

#include <algorithm>
#include <cmath>

#include "swarm_teleop/core/rotation.hpp"

namespace swarm_teleop {
namespace core {

void EstimateChecks::observeEstimate(double t_s, double roll_rad, double pitch_rad) {
  have_estimate_ = true;
  t_estimate_ = t_s;
  est_roll_ = roll_rad;
  est_pitch_ = pitch_rad;
}

bool EstimateChecks::observeMocap(double t_s, double stamp_s, const UavState& s, bool motors_on) {
  bool jump = false;
  const bool newer = have_mocap_ && stamp_s > stamp_last_;
  if (newer && t_s - t_last_ <= p_.mocap_timeout_s) {
    const double predicted_err = (s.pos_ned_m - (last_.pos_ned_m + last_.vel_ned_mps * (stamp_s - stamp_last_))).norm();
    max_innovation_m_ = std::max(max_innovation_m_, predicted_err);
    jump = predicted_err > p_.mocap_max_jump_m;
    if (jump && !jumped_) {
      jumped_ = true;
      t_jump_ = t_s;
    }
  }
  if (!motors_on || !have_estimate_ || t_s - t_estimate_ > p_.estimate_timeout_s) {
    filtering_ = false;
  } else if (!filtering_) {  // (re)starts from zero: one sample alone cannot fire the rule
    err_roll_ = err_pitch_ = 0.0;
    filtering_ = true;
  } else if (newer) {
    const double a = 1.0 - std::exp(-std::min(stamp_s - stamp_last_, 1.0) / p_.attitude_error_tau_s);
    err_roll_ += a * (wrapAngle(est_roll_ - s.roll_rad) - err_roll_);
    err_pitch_ += a * (wrapAngle(est_pitch_ - s.pitch_rad) - err_pitch_);
  }
  const double err = filtering_ ? std::max(std::abs(err_roll_), std::abs(err_pitch_)) : 0.0;
  max_attitude_error_rad_ = std::max(max_attitude_error_rad_, err);
  const bool mismatch = err > p_.max_attitude_error_rad;
  if (mismatch && !mismatch_) t_mismatch_ = t_s;
  mismatch_ = mismatch;
  have_mocap_ = true;
  last_ = s;
  t_last_ = t_s;
  stamp_last_ = stamp_s;
  return jump;
}

void EstimateChecks::reset() {
  have_mocap_ = jumped_ = have_estimate_ = filtering_ = mismatch_ = false;
  last_ = UavState{};
  t_last_ = stamp_last_ = t_jump_ = t_estimate_ = est_roll_ = est_pitch_ = 0.0;
  err_roll_ = err_pitch_ = t_mismatch_ = 0.0;
}

}  // namespace core
}  // namespace swarm_teleop
