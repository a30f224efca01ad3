// LCM <-> sim struct conversions with validation (lcm_conversions.hpp).
#include "swarm_teleop/links/lcm_conversions.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace swarm_teleop {
namespace links {

using core::Rejection;
namespace msg = swarm_teleop_lcm;

namespace {

template <std::size_t N>
bool finite(const double (&a)[N]) {
  for (double v : a) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}
template <std::size_t N>
bool withinAbs(const double (&a)[N], double limit) {
  for (double v : a) {
    if (!(std::fabs(v) <= limit)) return false;
  }
  return true;
}
template <typename Vec, std::size_t N>
void copyOut(const Vec& v, double (&a)[N]) {
  for (std::size_t i = 0; i < N; ++i) a[i] = v(static_cast<Eigen::Index>(i));
}
template <std::size_t N>
Eigen::Matrix<double, static_cast<int>(N), 1> copyIn(const double (&a)[N]) {
  Eigen::Matrix<double, static_cast<int>(N), 1> v;
  for (std::size_t i = 0; i < N; ++i) v(static_cast<Eigen::Index>(i)) = a[i];
  return v;
}

constexpr std::int8_t kKnownImuFlags = msg::imu_t::FLAG_ACCEL_SATURATED |
                                       msg::imu_t::FLAG_GYRO_SATURATED |
                                       msg::imu_t::FLAG_REPEATED;

}  // namespace

RotorLimits RotorLimits::from(const core::QuadrotorParams& p) {
  RotorLimits l;
  l.min_N = p.rotor_force_min_N;
  l.max_N = p.rotor_force_max_N;
  return l;
}

std::int64_t toUtime(double t_s) {
  if (!std::isfinite(t_s) || t_s <= 0.0) return 0;
  const double us = std::round(t_s * 1e6);
  // 9.2e18 us is ~292000 years: saturate rather than overflow.
  if (us >= 9.0e18) return static_cast<std::int64_t>(9.0e18);
  return static_cast<std::int64_t>(us);
}

// ---------------------------------------------------------------- outbound

msg::imu_t toLcm(const wire::ImuSample& s, core::UavId uav_id) {
  msg::imu_t m{};
  m.utime = toUtime(s.stamp_s);
  m.uav_id = uav_id.value();
  m.seq = static_cast<std::int64_t>(s.seq);
  copyOut(s.accel_body_mps2, m.accel_body_mps2);
  copyOut(s.gyro_body_rps, m.gyro_body_rps);
  m.flags = static_cast<std::int8_t>((s.accel_saturated ? msg::imu_t::FLAG_ACCEL_SATURATED : 0) |
                                     (s.gyro_saturated ? msg::imu_t::FLAG_GYRO_SATURATED : 0) |
                                     (s.valid ? 0 : msg::imu_t::FLAG_REPEATED));
  return m;
}

msg::mocap_t toLcm(const wire::MocapSample& s, core::UavId uav_id) {
  msg::mocap_t m{};
  m.utime = toUtime(s.stamp_s);
  m.uav_id = uav_id.value();
  m.seq = static_cast<std::int64_t>(s.seq);
  copyOut(s.pos_ned_m, m.pos_ned_m);
  copyOut(s.rpy_rad, m.rpy_rad);
  return m;
}

msg::rotor_command_t toLcm(const RotorCommand& c, core::UavId uav_id) {
  msg::rotor_command_t m{};
  m.utime = toUtime(c.stamp_s);
  m.uav_id = uav_id.value();
  m.seq = static_cast<std::int64_t>(c.seq);
  copyOut(c.rotor_force_N, m.rotor_force_N);
  return m;
}

msg::haptic_state_t toLcm(const HapticDeviceState& s) {
  msg::haptic_state_t m{};
  m.utime = toUtime(s.stamp_s);
  m.seq = static_cast<std::int64_t>(s.seq);
  copyOut(s.q_m, m.q_m);
  copyOut(s.qdot_mps, m.qdot_mps);
  copyOut(s.human_force_N, m.human_force_N);
  copyOut(s.applied_force_N, m.applied_force_N);
  m.hand_on = s.hand_on ? 1 : 0;
  return m;
}

msg::haptic_force_t toLcm(const HapticForceCommand& c) {
  msg::haptic_force_t m{};
  m.utime = toUtime(c.stamp_s);
  m.seq = static_cast<std::int64_t>(c.seq);
  copyOut(c.force_N, m.force_N);
  return m;
}

msg::sim_clock_t toLcm(const SimClockSample& c) {
  msg::sim_clock_t m{};
  m.sim_time_ns = c.sim_time_ns;
  m.seq = static_cast<std::int64_t>(c.seq);
  return m;
}

msg::hand_target_t toLcm(const HandTarget& t) {
  msg::hand_target_t m{};
  m.utime = toUtime(t.stamp_s);
  m.seq = static_cast<std::int64_t>(t.seq);
  copyOut(t.target_m, m.target_m);
  m.active = t.active ? 1 : 0;
  return m;
}

std::int64_t tickTime_ns(std::int64_t tick, std::int64_t base_hz) {
  if (tick <= 0 || base_hz <= 0) return 0;
  // Whole seconds and the remainder separately: tick * 1e9 would overflow int64 beyond
  // ~9.2e9 ticks (~21 days at 5 kHz); r * 1e9 < base_hz * 1e9 <= 1e18 does not.
  constexpr std::int64_t kNsPerS = 1000000000;
  const std::int64_t whole = tick / base_hz, r = tick % base_hz;
  return whole * kNsPerS + (r * kNsPerS + base_hz / 2) / base_hz;
}

// ---------------------------------------------------------------- inbound

Rejection fromLcm(const msg::imu_t& m, core::UavId expected_uav_id, const wire::ImuLimits& l, wire::ImuSample* out) {
  if (!finite(m.accel_body_mps2) || !finite(m.gyro_body_rps)) return Rejection::kNonFinite;
  if (m.uav_id != expected_uav_id.value() || m.seq < 1 || (m.flags & ~kKnownImuFlags) != 0) {
    return Rejection::kMalformed;
  }
  if (m.utime < 0 || !withinAbs(m.accel_body_mps2, l.accel_range_mps2 + l.accel_resolution_mps2) ||
      !withinAbs(m.gyro_body_rps, l.gyro_range_rps + l.gyro_resolution_rps)) {
    return Rejection::kOutOfRange;
  }
  wire::ImuSample s;
  s.stamp_s = fromUtime(m.utime);
  s.accel_body_mps2 = copyIn(m.accel_body_mps2);
  s.gyro_body_rps = copyIn(m.gyro_body_rps);
  s.accel_saturated = (m.flags & msg::imu_t::FLAG_ACCEL_SATURATED) != 0;
  s.gyro_saturated = (m.flags & msg::imu_t::FLAG_GYRO_SATURATED) != 0;
  s.valid = (m.flags & msg::imu_t::FLAG_REPEATED) == 0;
  s.seq = static_cast<std::uint64_t>(m.seq);
  *out = s;
  return Rejection::kNone;
}

Rejection fromLcm(const msg::mocap_t& m, core::UavId expected_uav_id, const wire::MocapLimits& l,
                  wire::MocapSample* out) {
  if (!finite(m.pos_ned_m) || !finite(m.rpy_rad)) return Rejection::kNonFinite;
  if (m.uav_id != expected_uav_id.value() || m.seq < 1) return Rejection::kMalformed;
  if (m.utime < 0 || !withinAbs(m.pos_ned_m, l.max_abs_pos_m) ||
      !withinAbs(m.rpy_rad, l.max_abs_angle_rad)) {
    return Rejection::kOutOfRange;
  }
  wire::MocapSample s;
  s.stamp_s = fromUtime(m.utime);
  s.deliver_s = s.stamp_s;
  s.pos_ned_m = copyIn(m.pos_ned_m);
  s.rpy_rad = copyIn(m.rpy_rad);
  s.seq = static_cast<std::uint64_t>(m.seq);
  *out = s;
  return Rejection::kNone;
}

Rejection fromLcm(const msg::rotor_command_t& m, core::UavId expected_uav_id, const RotorLimits& l,
                  RotorCommand* out) {
  if (!finite(m.rotor_force_N)) return Rejection::kNonFinite;
  if (m.uav_id != expected_uav_id.value() || m.seq < 1) return Rejection::kMalformed;
  if (m.utime < 0) return Rejection::kOutOfRange;
  for (double f : m.rotor_force_N) {
    if (f < l.min_N - l.tolerance_N || f > l.max_N + l.tolerance_N) return Rejection::kOutOfRange;
  }
  RotorCommand c;
  c.stamp_s = fromUtime(m.utime);
  for (int i = 0; i < 4; ++i) c.rotor_force_N(i) = std::clamp(m.rotor_force_N[i], l.min_N, l.max_N);
  c.seq = static_cast<std::uint64_t>(m.seq);
  *out = c;
  return Rejection::kNone;
}

Rejection fromLcm(const msg::haptic_state_t& m, const HapticStateLimits& l,
                  HapticDeviceState* out) {
  if (!finite(m.q_m) || !finite(m.qdot_mps) || !finite(m.human_force_N) ||
      !finite(m.applied_force_N)) {
    return Rejection::kNonFinite;
  }
  if (m.seq < 1 || (m.hand_on != 0 && m.hand_on != 1)) return Rejection::kMalformed;
  if (m.utime < 0 || !withinAbs(m.q_m, l.max_abs_q_m) || !withinAbs(m.qdot_mps, l.max_abs_qdot_mps) ||
      !withinAbs(m.human_force_N, l.max_abs_force_N) ||
      !withinAbs(m.applied_force_N, l.max_abs_force_N)) {
    return Rejection::kOutOfRange;
  }
  HapticDeviceState s;
  s.stamp_s = fromUtime(m.utime);
  s.q_m = copyIn(m.q_m);
  s.qdot_mps = copyIn(m.qdot_mps);
  s.human_force_N = copyIn(m.human_force_N);
  s.applied_force_N = copyIn(m.applied_force_N);
  s.hand_on = m.hand_on == 1;
  s.seq = static_cast<std::uint64_t>(m.seq);
  *out = s;
  return Rejection::kNone;
}

Rejection fromLcm(const msg::haptic_force_t& m, const HapticForceLimits& l,
                  HapticForceCommand* out) {
  if (!finite(m.force_N)) return Rejection::kNonFinite;
  if (m.seq < 1) return Rejection::kMalformed;
  if (m.utime < 0 || !withinAbs(m.force_N, l.max_abs_force_N)) return Rejection::kOutOfRange;
  HapticForceCommand c;
  c.stamp_s = fromUtime(m.utime);
  c.force_N = copyIn(m.force_N);
  c.seq = static_cast<std::uint64_t>(m.seq);
  *out = c;
  return Rejection::kNone;
}

Rejection fromLcm(const msg::sim_clock_t& m, SimClockSample* out) {
  if (m.seq < 1) return Rejection::kMalformed;
  if (m.sim_time_ns < 0) return Rejection::kOutOfRange;
  out->sim_time_ns = m.sim_time_ns;
  out->seq = static_cast<std::uint64_t>(m.seq);
  return Rejection::kNone;
}

msg::lockstep_ack_t toLcm(const LockstepReport& r) {
  msg::lockstep_ack_t m{};
  m.name = r.name;
  m.instance = r.instance;
  m.kind = static_cast<std::int8_t>(r.kind);
  m.clock_ns = r.clock_ns;
  m.next_due_ns = r.next_due_ns;
  m.seq = static_cast<std::int64_t>(r.seq);
  return m;
}

Rejection fromLcm(const msg::lockstep_ack_t& m, LockstepReport* out) {
  if (m.name.empty() || m.name.size() > 128) return Rejection::kMalformed;
  for (const char c : m.name) {
    if (c < 0x20 || c > 0x7e) return Rejection::kMalformed;
  }
  if (m.kind < static_cast<std::int8_t>(LockstepKind::kHello) || m.kind > static_cast<std::int8_t>(LockstepKind::kBye))
    return Rejection::kMalformed;
  if (m.seq < 1 || m.clock_ns < -1) return Rejection::kMalformed;
  if (m.next_due_ns < -1) return Rejection::kOutOfRange;
  if (m.kind == static_cast<std::int8_t>(LockstepKind::kAck) && m.next_due_ns <= m.clock_ns) return Rejection::kMalformed;
  out->name = m.name;
  out->instance = m.instance;
  out->kind = static_cast<LockstepKind>(m.kind);
  out->clock_ns = m.clock_ns;
  out->next_due_ns = m.next_due_ns;
  out->seq = static_cast<std::uint64_t>(m.seq);
  return Rejection::kNone;
}

Rejection fromLcm(const msg::hand_target_t& m, const HandTargetLimits& l, HandTarget* out) {
  if (!finite(m.target_m)) return Rejection::kNonFinite;
  if (m.seq < 1 || (m.active != 0 && m.active != 1)) return Rejection::kMalformed;
  if (m.utime < 0 || !withinAbs(m.target_m, l.max_abs_m)) return Rejection::kOutOfRange;
  HandTarget t;
  t.stamp_s = fromUtime(m.utime);
  t.target_m = copyIn(m.target_m);
  t.active = m.active == 1;
  t.seq = static_cast<std::uint64_t>(m.seq);
  *out = t;
  return Rejection::kNone;
}

// ---------------------------------------------------------------- streams

Rejection receiveMocap(const void* data, std::uint32_t size, core::UavId uav_id, const wire::MocapLimits& limits,
                       SeqFilter* seq, wire::MocapSample* out) {
  swarm_teleop_lcm::mocap_t m;
  if (!decodeLcm(data, size, &m)) return Rejection::kMalformed;
  wire::MocapSample s;
  Rejection r = fromLcm(m, uav_id, limits, &s);
  if (r == Rejection::kNone) r = seq->check(s.seq);
  if (r == Rejection::kNone) *out = s;
  return r;
}

}  // namespace links
}  // namespace swarm_teleop
