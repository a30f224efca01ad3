// Two of the Safe Module's rules (core/safe_module.hpp), which judge the estimates rather than
// the timing of the streams:
//   mocap jump         a mocap sample farther than mocap_max_jump_m from where the previous one
//                      and its velocity put the UAV at the new sample's stamp (only when the
//                      previous sample is younger than the mocap timeout): a tracker that swapped
//                      markers or re-identified a body. Latched (jumped()): the position is not
//                      trusted any more;
//   attitude mismatch  the attitude loop's roll/pitch estimate (observeEstimate) against the
//                      mocap's, low-passed with time constant attitude_error_tau_s, beyond
//                      max_attitude_error_rad in roll or pitch (mismatch()). Judged on each mocap
//                      sample while the motors run and the estimate is younger than
//                      estimate_timeout_s; the filter restarts from zero otherwise.
// Times on one clock [s]; NED, SI; angles ZYX [rad].
#pragma once

#include <cstdint>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/position_control.hpp"

namespace swarm_teleop {
namespace core {

struct EstimateCheckParams {
  double mocap_max_jump_m = 0.1;
  double mocap_timeout_s = 0.06;
  double max_attitude_error_rad = 10.0 * kPi / 180.0;
  double attitude_error_tau_s = 0.2;
  double estimate_timeout_s = 0.02;
};

class EstimateChecks {
 public:
  explicit EstimateChecks(const EstimateCheckParams& params) : p_(params) {}

  /// The attitude loop's estimate at t_s [rad] (finite: the caller checks).
  void observeEstimate(double t_s, double roll_rad, double pitch_rad);
  /// A valid mocap sample received at t_s, taken at stamp_s; motors_on: the UAV is flying.
  /// Returns true when this sample is a jump.
  bool observeMocap(double t_s, double stamp_s, const UavState& s, bool motors_on);
  /// Runtime state cleared (a re-armed module); the largest figures and counts stay.
  void reset();

  bool jumped() const { return jumped_; }
  double jumpAt_s() const { return t_jump_; }
  bool mismatch() const { return mismatch_; }
  double mismatchSince_s() const { return t_mismatch_; }
  /// Largest prediction error [m] and low-passed attitude error [rad] seen (the rules' margins).
  double maxInnovation_m() const { return max_innovation_m_; }
  double maxAttitudeError_rad() const { return max_attitude_error_rad_; }

 private:
  EstimateCheckParams p_;
  bool have_mocap_ = false;
  UavState last_;
  double t_last_ = 0.0, stamp_last_ = 0.0;
  bool jumped_ = false;
  double t_jump_ = 0.0;
  bool have_estimate_ = false;
  double t_estimate_ = 0.0, est_roll_ = 0.0, est_pitch_ = 0.0;
  bool filtering_ = false, mismatch_ = false;
  double err_roll_ = 0.0, err_pitch_ = 0.0, t_mismatch_ = 0.0;
  double max_innovation_m_ = 0.0, max_attitude_error_rad_ = 0.0;
};

}  // namespace core
}  // namespace swarm_teleop
