#include "swarm_teleop/core/safe_module.hpp"

#include <algorithm>
#include <cmath>

namespace swarm_teleop {
namespace core {

const char* toString(SafeMode m) {
  switch (m) {
    case SafeMode::kWaitingForSetpoints: return "waiting_for_setpoints";
    case SafeMode::kPassThrough: return "pass_through";
    case SafeMode::kHover: return "hover";
    case SafeMode::kLanding: return "landing";
    case SafeMode::kBlindDescent: return "blind_descent";
    case SafeMode::kLanded: return "landed";
  }
  return "unknown";
}

const char* toString(SafeReason r) {
  switch (r) {
    case SafeReason::kNone: return "none";
    case SafeReason::kSetpointStale: return "setpoint_stale";
    case SafeReason::kSetpointNonFinite: return "setpoint_non_finite";
    case SafeReason::kSetpointOutOfRange: return "setpoint_out_of_range";
    case SafeReason::kSetpointRateLow: return "setpoint_rate_low";
    case SafeReason::kSetpointJitter: return "setpoint_jitter";
    case SafeReason::kMocapStale: return "mocap_stale";
    case SafeReason::kMocapFrozen: return "mocap_frozen";
    case SafeReason::kImuStale: return "imu_stale";
    case SafeReason::kManual: return "manual";
    case SafeReason::kRotorFault: return "rotor_fault";
    case SafeReason::kMocapJump: return "mocap_jump";
    case SafeReason::kAttitudeMismatch: return "attitude_mismatch";
    case SafeReason::kClockJump: return "clock_jump";
  }
  return "unknown";
}

namespace {
std::size_t idx(SafeReason r) { return static_cast<std::size_t>(r); }

// The setpoint monitor's view of the parameters: its own fields and the hover controller's
// setpoint limits.
SetpointStreamParams setpointStreamParams(const SafeModuleParams& p) {
  SetpointStreamParams s;
  s.setpoint_timeout_s = p.setpoint_timeout_s;
  s.setpoint_nominal_rate_hz = p.setpoint_nominal_rate_hz;
  s.min_rate_fraction = p.min_rate_fraction;
  s.rate_window_s = p.rate_window_s;
  s.max_jitter_s = p.max_jitter_s;
  s.jitter_window_samples = p.jitter_window_samples;
  s.startup_grace_s = p.startup_grace_s;
  s.min_thrust_N = p.hover_controller.min_thrust_N;
  s.max_thrust_N = p.hover_controller.max_thrust_N;
  s.max_tilt_rad = p.hover_controller.max_tilt_rad;
  return s;
}
}  // namespace

void SafeModuleParams::validate() const {
  hover_controller.validate();
  setpointStreamParams(*this).validate();  // the setpoint_* / rate / jitter keys, in this order
  requireAbove("safe_module.mocap_timeout_s", mocap_timeout_s, 0.0, 10.0);
  requireAbove("safe_module.mocap_frozen_s", mocap_frozen_s, 0.0, 10.0);
  requireAbove("safe_module.imu_timeout_s", imu_timeout_s, 0.0, 10.0);
  requireAbove("safe_module.mocap_max_jump_m", mocap_max_jump_m, 0.0, 100.0);
  requireAbove("safe_module.max_attitude_error_rad", max_attitude_error_rad, 0.0, kPi);
  requireAbove("safe_module.attitude_error_tau_s", attitude_error_tau_s, 0.0, 10.0);
  requireAbove("safe_module.clock_jump_tolerance_s", clock_jump_tolerance_s, 0.0, 10.0);
  requireInRange("safe_module.startup_grace_s", startup_grace_s, 0.0, 60.0);
  requireInRange("safe_module.hover_s", hover_s, 0.0, 600.0);
  requireAbove("safe_module.landing_speed_mps", landing_speed_mps, 0.0, 5.0);
  requireInRange("safe_module.land_altitude_m", land_altitude_m, 0.0, 10.0);
  requireAbove("safe_module.landing_extra_s", landing_extra_s, 0.0, 600.0);
  requireInRange("safe_module.blind_descent_thrust_fraction", blind_descent_thrust_fraction, 0.5,
                 0.999);
  requireAbove("safe_module.blind_descent_max_s", blind_descent_max_s, 0.0, 60.0);
  const double mg = hover_controller.quad.hoverThrust_N();
  // The level commands (waiting without mocap, blind descent) must be inside the setpoint limits.
  requireInRange("safe_module.hover_controller (m g vs position.min/max_thrust_N)", mg,
                 hover_controller.min_thrust_N, hover_controller.max_thrust_N);
  requireInRange("safe_module.blind_descent_thrust_fraction (* m g, vs position.min_thrust_N)",
                 blind_descent_thrust_fraction * mg, hover_controller.min_thrust_N,
                 hover_controller.max_thrust_N);
}

SafeModule::SafeModule(const SafeModuleParams& params)
    : p_(params),
      ctrl_((params.validate(), params.hover_controller)),
      setpoints_(setpointStreamParams(params)),
      checks_(EstimateCheckParams{params.mocap_max_jump_m, params.mocap_timeout_s, params.max_attitude_error_rad,
                                  params.attitude_error_tau_s, params.imu_timeout_s}),
      clock_(params.clock_jump_tolerance_s) {
  clearRuntime();
}

void SafeModule::clearRuntime() {
  ctrl_ = PositionController(p_.hover_controller);
  started_ = false;
  t0_ = t_last_update_ = 0.0;
  setpoints_.reset();
  pending_ = false;
  pending_reason_ = SafeReason::kNone;
  pending_t_ = 0.0;
  rotor_fault_ = false;
  t_rotor_fault_ = 0.0;
  have_mocap_ = false;
  mocap_ = UavState{};
  t_mocap_ = t_mocap_change_ = 0.0;
  mocap_repeated_ = false;
  checks_.reset();
  clock_jumped_ = false;
  t_clock_jump_ = 0.0;
  have_imu_ = false;
  t_imu_ = 0.0;
  have_wait_point_ = false;
  wait_point_ = Vec3::Zero();
  wait_yaw_ = 0.0;
  hold_yaw_ = 0.0;
  landing_deadline_s_ = 0.0;
  status_ = SafeStatus{};
  active_.fill(false);
  out_ = SafeOutput{};
  out_.setpoint = levelCommand(p_.hover_controller.quad.hoverThrust_N());
}

double SafeModule::clockIn(double t_s) {
  const std::uint64_t before = clock_.jumps();
  const double t = clock_.toInternal(t_s);
  if (clock_.jumps() != before) observeClockJump(t);
  return t;
}

void SafeModule::observeClockJump(double t_internal_s) {
  ++verdicts_[idx(SafeReason::kClockJump)];
  if (!clock_jumped_) {
    clock_jumped_ = true;
    t_clock_jump_ = t_internal_s;
  }
}

void SafeModule::observeSetpoint(double t_in_s, const AttitudeSetpoint& sp) {
  const double t_s = clockIn(t_in_s);
  switch (setpoints_.observe(t_s, sp)) {
    case SetpointInput::kAccepted: break;
    case SetpointInput::kTimeNonFinite: time_health_.count(Rejection::kNonFinite); break;
    case SetpointInput::kTimeBackward: time_health_.count(Rejection::kMalformed); break;
    // Flag for the next update(): the bad value itself is never stored, so it cannot pass.
    case SetpointInput::kNonFinite: request(SafeReason::kSetpointNonFinite, t_s); break;
    case SetpointInput::kOutOfRange: request(SafeReason::kSetpointOutOfRange, t_s); break;
  }
}

void SafeModule::request(SafeReason r, double t) {
  ++verdicts_[idx(r)];
  if (!status_.taken_over && !pending_) {
    pending_ = true;
    pending_reason_ = r;
    pending_t_ = t;
  }
}

void SafeModule::observeMocap(double t_in_s, const UavState& s, double stamp_s) {
  const double t_s = clockIn(t_in_s);
  if (!std::isfinite(t_s)) {
    time_health_.count(Rejection::kNonFinite);
    return;
  }
  if (have_mocap_ && t_s < t_mocap_) {
    time_health_.count(Rejection::kMalformed);
    return;
  }
  const PositionControlParams& h = p_.hover_controller;
  if (!allFinite(s.pos_ned_m) || !allFinite(s.vel_ned_mps) || !std::isfinite(s.roll_rad) ||
      !std::isfinite(s.pitch_rad) || !std::isfinite(s.yaw_rad)) {
    mocap_health_.count(Rejection::kNonFinite);
    return;
  }
  if (s.pos_ned_m.norm() > h.max_position_m || s.vel_ned_mps.norm() > h.max_velocity_mps) {
    mocap_health_.count(Rejection::kOutOfRange);
    return;
  }
  mocap_health_.count(Rejection::kNone);
  const double stamp = std::isfinite(stamp_s) ? clock_.shift(stamp_s) : t_s;  // same clock, same offset
  if (checks_.observeMocap(t_s, stamp, s, started_ && out_.motors_enabled)) ++verdicts_[idx(SafeReason::kMocapJump)];
  // Exact comparison on purpose: a live tracker never repeats a position bit for bit (noise),
  // a dead one re-sends its last buffer.
  if (have_mocap_ && s.pos_ned_m == mocap_.pos_ned_m) {
    mocap_repeated_ = true;
  } else {
    mocap_repeated_ = false;
    t_mocap_change_ = t_s;
  }
  mocap_ = s;
  t_mocap_ = t_s;
  have_mocap_ = true;
  if (!have_wait_point_) {
    have_wait_point_ = true;
    wait_point_ = s.pos_ned_m;
    wait_yaw_ = s.yaw_rad;
  }
}

void SafeModule::observeAttitudeEstimate(double t_in_s, double roll_rad, double pitch_rad) {
  const double t_s = clockIn(t_in_s);
  if (!std::isfinite(t_s) || !std::isfinite(roll_rad) || !std::isfinite(pitch_rad)) {
    time_health_.count(Rejection::kNonFinite);
    return;
  }
  checks_.observeEstimate(t_s, roll_rad, pitch_rad);
}

void SafeModule::observeImuHeartbeat(double t_in_s, double imu_age_s) {
  const double t_s = clockIn(t_in_s);
  const bool none_yet = imu_age_s >= kImuAgeNoneYet_s;  // +inf included
  if (!std::isfinite(t_s) || (!std::isfinite(imu_age_s) && !none_yet)) {
    time_health_.count(Rejection::kNonFinite);
    return;
  }
  if (none_yet) return;  // the loop is alive but has no IMU sample to judge yet
  if (imu_age_s < 0.0 || (have_imu_ && t_s < t_imu_)) {
    time_health_.count(Rejection::kMalformed);
    return;
  }
  // The IMU's newest sample is imu_age_s older than the report: a heartbeat of an IMU that has
  // just gone silent does not extend it. Never moves the IMU time backwards.
  const double t_sample = t_s - imu_age_s;
  if (!have_imu_ || t_sample > t_imu_) t_imu_ = t_sample;
  have_imu_ = true;
}

bool SafeModule::trigger(double t_in_s, SafeReason reason) {
  const double t_s = clockIn(t_in_s);
  if (reason == SafeReason::kNone || !std::isfinite(t_s)) return false;
  request(reason, t_s);
  return true;
}

bool SafeModule::mocapHealthy(double t) const {
  return have_mocap_ && !checks_.jumped() && (t - t_mocap_ <= p_.mocap_timeout_s) &&
         !(mocap_repeated_ && t - t_mocap_change_ >= p_.mocap_frozen_s);
}

void SafeModule::edge(SafeReason r, bool active) {
  if (active && !active_[idx(r)]) ++verdicts_[idx(r)];
  active_[idx(r)] = active;
}

void SafeModule::enterMode(SafeMode m, double t) {
  status_.mode = m;
  status_.t_mode_entered_s = t;
  if (m == SafeMode::kLanding) {
    // Nominal descent time from the hover point to the landed altitude, plus a margin.
    const double dist = std::max(0.0, -p_.land_altitude_m - status_.hover_point_ned_m.z());
    landing_deadline_s_ = t + dist / p_.landing_speed_mps + p_.landing_extra_s;
  }
}

void SafeModule::observeRotorFault(double t_in_s) {
  const double t_s = clockIn(t_in_s);
  if (!std::isfinite(t_s)) {
    time_health_.count(Rejection::kNonFinite);
    return;
  }
  if (rotor_fault_) return;  // also during a takeover: advanceModes() stops the motors
  rotor_fault_ = true;
  t_rotor_fault_ = t_s;
  ++verdicts_[idx(SafeReason::kRotorFault)];
}

void SafeModule::takeOver(double t, SafeReason r, double t_fault) {
  status_.taken_over = true;
  status_.takeover_reason = r;
  status_.t_takeover_s = t;
  status_.t_fault_estimate_s = t_fault;
  status_.detection_latency_s = t - t_fault;
  // Keep the heading the position loop last asked for (no yaw jump), else the measured one.
  hold_yaw_ = setpoints_.haveSetpoint() ? setpoints_.lastSetpoint().yaw_rad
                                        : (have_mocap_ ? mocap_.yaw_rad : 0.0);
  pending_ = false;
  if (r == SafeReason::kRotorFault) {  // nothing to hover with: motors off
    enterMode(SafeMode::kLanded, t);
  } else if (mocapHealthy(t)) {
    status_.hover_point_ned_m = mocap_.pos_ned_m;
    enterMode(SafeMode::kHover, t);
  } else {
    status_.blind_reason = blindReason();
    enterMode(SafeMode::kBlindDescent, t);
  }
}

SafeReason SafeModule::blindReason() const {
  if (checks_.jumped()) return SafeReason::kMocapJump;
  return active_[idx(SafeReason::kMocapFrozen)] ? SafeReason::kMocapFrozen : SafeReason::kMocapStale;
}

AttitudeSetpoint SafeModule::levelCommand(double thrust_N) const {
  AttitudeSetpoint sp;
  sp.thrust_N = thrust_N;
  sp.roll_rad = 0.0;
  sp.pitch_rad = 0.0;
  sp.yaw_rad = hold_yaw_;
  return sp;
}

AttitudeSetpoint SafeModule::hoverCommand(const Vec3& p, const Vec3& dp, double yaw_rad) {
  PositionReference ref;
  ref.p_ned_m = p;
  ref.dp_ned_mps = dp;
  ref.ddp_ned_mps2 = Vec3::Zero();
  return ctrl_.update(ref, mocap_, yaw_rad);
}

AttitudeSetpoint SafeModule::sanitize(const AttitudeSetpoint& sp, double fallback_thrust_N) const {
  if (!std::isfinite(sp.thrust_N) || !std::isfinite(sp.roll_rad) ||
      !std::isfinite(sp.pitch_rad) || !std::isfinite(sp.yaw_rad)) {
    AttitudeSetpoint f = levelCommand(fallback_thrust_N);
    if (!std::isfinite(f.yaw_rad)) f.yaw_rad = 0.0;
    return f;
  }
  return sp;
}

SafeOutput SafeModule::update(double t_s) {
  const double t = clockIn(t_s);
  if (!std::isfinite(t) || (started_ && t < t_last_update_)) {
    time_health_.count(!std::isfinite(t) ? Rejection::kNonFinite : Rejection::kMalformed);
    return out_;
  }
  if (!started_) {
    started_ = true;
    t0_ = t;
  }
  t_last_update_ = t;
  const Verdicts v = evaluate(t);
  latchTakeover(t, v);
  const bool mocap_ok = mocapHealthy(t);
  advanceModes(t, mocap_ok);
  out_ = output(t, mocap_ok);
  return out_;
}

// Verdicts, evaluated every call and counted on rising edges.
SafeModule::Verdicts SafeModule::evaluate(double t) {
  const bool after_grace = t - t0_ > p_.startup_grace_s;
  Verdicts v{};
  v.mocap_stale = have_mocap_ ? (t - t_mocap_ > p_.mocap_timeout_s) : after_grace;
  v.mocap_frozen = have_mocap_ && mocap_repeated_ && (t - t_mocap_change_ >= p_.mocap_frozen_s);
  v.mocap_jump = checks_.jumped();
  v.imu_stale = have_imu_ ? (t - t_imu_ > p_.imu_timeout_s) : after_grace;
  v.attitude_mismatch = checks_.mismatch();
  v.setpoint = setpoints_.verdicts(t, t0_);
  edge(SafeReason::kMocapStale, v.mocap_stale);
  edge(SafeReason::kMocapFrozen, v.mocap_frozen);
  edge(SafeReason::kImuStale, v.imu_stale);
  edge(SafeReason::kAttitudeMismatch, v.attitude_mismatch);
  edge(SafeReason::kSetpointStale, v.setpoint.stale);
  edge(SafeReason::kSetpointRateLow, v.setpoint.rate_low);
  edge(SafeReason::kSetpointJitter, v.setpoint.jitter);
  return v;
}

// The takeover (latched), by priority.
void SafeModule::latchTakeover(double t, const Verdicts& v) {
  if (status_.taken_over) return;
  const bool pending_bad = pending_ && (pending_reason_ == SafeReason::kSetpointNonFinite ||
                                        pending_reason_ == SafeReason::kSetpointOutOfRange);
  if (rotor_fault_) {
    takeOver(t, SafeReason::kRotorFault, t_rotor_fault_);
  } else if (pending_bad) {
    takeOver(t, pending_reason_, pending_t_);
  } else if (clock_jumped_) {
    takeOver(t, SafeReason::kClockJump, t_clock_jump_);
  } else if (v.mocap_stale) {
    takeOver(t, SafeReason::kMocapStale, have_mocap_ ? t_mocap_ : t0_);
  } else if (v.mocap_frozen) {
    takeOver(t, SafeReason::kMocapFrozen, t_mocap_change_);
  } else if (v.mocap_jump) {
    takeOver(t, SafeReason::kMocapJump, checks_.jumpAt_s());
  } else if (v.imu_stale) {
    takeOver(t, SafeReason::kImuStale, have_imu_ ? t_imu_ : t0_);
  } else if (v.attitude_mismatch) {
    takeOver(t, SafeReason::kAttitudeMismatch, checks_.mismatchSince_s());
  } else if (v.setpoint.stale) {
    takeOver(t, SafeReason::kSetpointStale, v.setpoint.stale_since_s);
  } else if (v.setpoint.rate_low) {
    takeOver(t, SafeReason::kSetpointRateLow, v.setpoint.rate_low_since_s);
  } else if (v.setpoint.jitter) {
    takeOver(t, SafeReason::kSetpointJitter, v.setpoint.jitter_since_s);
  } else if (pending_) {
    takeOver(t, pending_reason_, pending_t_);
  }
}

// The mode machine. Forward transitions may chain within one call.
void SafeModule::advanceModes(double t, bool mocap_ok) {
  if (rotor_fault_ && status_.taken_over && status_.mode != SafeMode::kLanded) {
    enterMode(SafeMode::kLanded, t);  // a rotor lost during a takeover: nothing to land with
    return;
  }
  if (status_.mode == SafeMode::kWaitingForSetpoints && !status_.taken_over && setpoints_.haveSetpoint()) {
    enterMode(SafeMode::kPassThrough, t);
  }
  if ((status_.mode == SafeMode::kHover || status_.mode == SafeMode::kLanding) && !mocap_ok) {
    status_.blind_reason = blindReason();  // active_ holds this update's verdicts (evaluate())
    enterMode(SafeMode::kBlindDescent, t);
  }
  if (status_.mode == SafeMode::kHover && t - status_.t_mode_entered_s >= p_.hover_s) {
    enterMode(SafeMode::kLanding, t);
  }
  if (status_.mode == SafeMode::kLanding &&
      (mocap_.pos_ned_m.z() >= -p_.land_altitude_m || t >= landing_deadline_s_)) {
    enterMode(SafeMode::kLanded, t);
  }
  if (status_.mode == SafeMode::kBlindDescent &&
      t - status_.t_mode_entered_s >= p_.blind_descent_max_s) {
    enterMode(SafeMode::kLanded, t);
  }
}

// What the attitude controller gets in the current mode.
SafeOutput SafeModule::output(double t, bool mocap_ok) {
  const double mg = p_.hover_controller.quad.hoverThrust_N();
  SafeOutput o;
  o.mode = status_.mode;
  o.reason = status_.takeover_reason;
  o.motors_enabled = true;
  const double blind_thrust = p_.blind_descent_thrust_fraction * mg;
  switch (status_.mode) {
    case SafeMode::kWaitingForSetpoints:
      if (have_wait_point_ && mocap_ok) {
        o.setpoint = sanitize(hoverCommand(wait_point_, Vec3::Zero(), wait_yaw_), mg);
      } else {
        o.setpoint = levelCommand(mg);
        o.setpoint.yaw_rad = wait_yaw_;
      }
      break;
    case SafeMode::kPassThrough:
      o.setpoint = setpoints_.lastSetpoint();  // validated on reception
      break;
    case SafeMode::kHover:
      o.setpoint = sanitize(hoverCommand(status_.hover_point_ned_m, Vec3::Zero(), hold_yaw_), mg);
      break;
    case SafeMode::kLanding: {
      const double dt = t - status_.t_mode_entered_s;
      const Vec3 p = status_.hover_point_ned_m + Vec3(0.0, 0.0, p_.landing_speed_mps * dt);
      o.setpoint =
          sanitize(hoverCommand(p, Vec3(0.0, 0.0, p_.landing_speed_mps), hold_yaw_), blind_thrust);
      break;
    }
    case SafeMode::kBlindDescent:
      o.setpoint = levelCommand(blind_thrust);
      break;
    case SafeMode::kLanded:
      o.setpoint = levelCommand(0.0);
      o.motors_enabled = false;
      break;
  }
  return o;
}

bool SafeModule::reset() {
  if (status_.mode == SafeMode::kHover || status_.mode == SafeMode::kLanding ||
      status_.mode == SafeMode::kBlindDescent) {
    return false;
  }
  clearRuntime();
  return true;
}

}  // namespace core
}  // namespace swarm_teleop
