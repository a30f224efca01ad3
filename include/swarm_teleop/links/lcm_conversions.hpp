// Conversions between the LCM types of the hardware links (msg/*.lcm, package swarm_teleop_lcm)
// and the links' plain structs (samples.hpp and below), with validation of everything received.
//
// Outbound (toLcm): a sim struct becomes a message; times [s] become utime [us] (rounded to the
// nearest microsecond); every message carries the uav_id (core::UavId) given by the caller.
//
// Inbound (fromLcm): a message is checked in this order and the first failure is the verdict
//   1. non-finite value anywhere                         -> Rejection::kNonFinite
//   2. wrong uav_id (!= expected), seq < 1, unknown flag  -> Rejection::kMalformed
//   3. utime < 0 or a value outside its *Limits          -> Rejection::kOutOfRange
// and on any failure the output is not touched: a rejected message is never applied. The caller
// counts the verdict (core::InputHealth::count), typically through an Inbox (inbox.hpp), which also
// rejects duplicated / reordered messages by seq (Rejection::kStale, see SeqFilter) and answers
// "is the newest value fresh?" for the watchdogs.
//
// Frames and units are the messages' (msg/README.md): body frame for the IMU, NED world for the
// mocap pose, the device frame (x North, y East, z Down) for the haptic device; SI units.
#pragma once

#include <cstdint>
#include <exception>
#include <limits>
#include <utility>
#include <string>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/quadrotor_params.hpp"
#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/links/inbox.hpp"
#include "swarm_teleop/wire/samples.hpp"

#include "swarm_teleop_lcm/hand_target_t.hpp"
#include "swarm_teleop_lcm/haptic_force_t.hpp"
#include "swarm_teleop_lcm/haptic_state_t.hpp"
#include "swarm_teleop_lcm/imu_t.hpp"
#include "swarm_teleop_lcm/lockstep_ack_t.hpp"
#include "swarm_teleop_lcm/mocap_t.hpp"
#include "swarm_teleop_lcm/rotor_command_t.hpp"
#include "swarm_teleop_lcm/sim_clock_t.hpp"

namespace swarm_teleop {
namespace links {

// ---------------------------------------------------------------- plain structs of the links

/// Rotor force command of one UAV (rotor_command_t).
struct RotorCommand {
  double stamp_s = 0.0;                             ///< sender's time [s], >= 0
  core::Vec4 rotor_force_N = core::Vec4::Zero();    ///< f_1..f_4 [N], '+' rotor numbering
  std::uint64_t seq = 0;                            ///< 1, 2, ...
};

/// State of the haptic device (haptic_state_t).
struct HapticDeviceState {
  double stamp_s = 0.0;                              ///< device time [s], >= 0
  core::Vec3 q_m = core::Vec3::Zero();               ///< tip position [m], device frame
  core::Vec3 qdot_mps = core::Vec3::Zero();          ///< tip velocity [m/s], device frame
  core::Vec3 human_force_N = core::Vec3::Zero();     ///< hand force f [N] (simulation truth)
  core::Vec3 applied_force_N = core::Vec3::Zero();   ///< tau applied over the step [N]
  bool hand_on = true;                               ///< a hand holds the device (presence input)
  std::uint64_t seq = 0;                             ///< 1, 2, ...
};

/// Force command to the haptic device (haptic_force_t).
struct HapticForceCommand {
  double stamp_s = 0.0;                           ///< sender's time [s], >= 0
  core::Vec3 force_N = core::Vec3::Zero();        ///< tau [N], device frame
  std::uint64_t seq = 0;                          ///< 1, 2, ...
};

/// The simulator's clock (sim_clock_t).
struct SimClockSample {
  std::int64_t sim_time_ns = 0;  ///< simulation time [ns], >= 0
  std::uint64_t seq = 0;         ///< 1, 2, ...
};

/// A lockstep participant's report to sim_node (lockstep_ack_t; msg/lockstep_ack_t.lcm).
enum class LockstepKind { kHello = 1, kAck = 2, kBye = 3 };
struct LockstepReport {
  std::string name;              ///< participant name, 1..128 printable characters
  std::int64_t instance = 0;     ///< per process start
  LockstepKind kind = LockstepKind::kHello;
  std::int64_t clock_ns = -1;    ///< newest lockstep clock seen [ns], >= -1
  std::int64_t next_due_ns = -1; ///< next deadline [ns]; for kAck > clock_ns
  std::uint64_t seq = 0;         ///< 1, 2, ...
};

/// A live operator's target for the simulated hand (hand_target_t).
struct HandTarget {
  double stamp_s = 0.0;                          ///< sender's time [s], >= 0 (informational)
  core::Vec3 target_m = core::Vec3::Zero();      ///< target tip position [m], device frame
  bool active = true;                            ///< false: back to the scenario's script
  std::uint64_t seq = 0;                         ///< 1, 2, ...
};

// ---------------------------------------------------------------- acceptance limits

// wire::ImuLimits and wire::MocapLimits: wire/samples.hpp (the system configuration sets them).

/// Rotor command acceptance: each force in [min_N - tolerance_N, max_N + tolerance_N]; an
/// accepted force is then clamped to [min_N, max_N] (the tolerance absorbs rounding in the
/// sender's mixer, a larger excess is a broken sender).
struct RotorLimits {
  double min_N = 0.0;            ///< rotor_force_min_N
  double max_N = 9.0;            ///< rotor_force_max_N (Section III-A: 9.0 N)
  double tolerance_N = 1e-6;     ///< [0, 1]
  static RotorLimits from(const core::QuadrotorParams& p);
};

/// Haptic state acceptance (per axis).
struct HapticStateLimits {
  double max_abs_q_m = 1.0;
  double max_abs_qdot_mps = 100.0;
  double max_abs_force_N = 1.0e3;
};

/// Haptic force command acceptance: |force| <= max_abs_force_N per axis (10x the Omega.3's
/// ~10 N: a bigger command is a broken sender, a smaller one is saturated by the device).
struct HapticForceLimits {
  double max_abs_force_N = 100.0;
};

/// Hand target acceptance: each |component| <= max_abs_m, the device workspace's half-edge
/// (core::HapticDeviceParams::half_edge_m, default 0.06 m): a target outside the workspace is a
/// broken sender (the walls would stop the tip anyway).
struct HandTargetLimits {
  double max_abs_m = 0.06;  ///< (0, 1]
};

// ---------------------------------------------------------------- time

/// t [s] -> utime [us], rounded to nearest. Non-finite or negative -> 0; huge values saturate.
std::int64_t toUtime(double t_s);
/// utime [us] -> t [s].
inline double fromUtime(std::int64_t utime) { return static_cast<double>(utime) * 1e-6; }

// ---------------------------------------------------------------- outbound

/// IMU sample of UAV `uav_id`. Flags: saturation bits from the sample,
/// FLAG_REPEATED when !sample.valid (the model rejected its input and repeats its last sample).
swarm_teleop_lcm::imu_t toLcm(const wire::ImuSample& sample, core::UavId uav_id);
/// Mocap sample of UAV `uav_id`; utime = sample.stamp_s (the sampling time, not the delivery).
swarm_teleop_lcm::mocap_t toLcm(const wire::MocapSample& sample, core::UavId uav_id);
swarm_teleop_lcm::rotor_command_t toLcm(const RotorCommand& cmd, core::UavId uav_id);
swarm_teleop_lcm::haptic_state_t toLcm(const HapticDeviceState& state);
swarm_teleop_lcm::haptic_force_t toLcm(const HapticForceCommand& cmd);
swarm_teleop_lcm::sim_clock_t toLcm(const SimClockSample& clock);
/// utime = toUtime(target.stamp_s); active as 1 / 0.
swarm_teleop_lcm::hand_target_t toLcm(const HandTarget& target);
swarm_teleop_lcm::lockstep_ack_t toLcm(const LockstepReport& report);

/// Simulation time of base tick `tick` at `base_hz` ticks per second [ns], rounded to the
/// nearest ns, exact integer arithmetic (no overflow for any tick >= 0 and base_hz in
/// [1, 1e9]); non-positive tick or base_hz -> 0.
std::int64_t tickTime_ns(std::int64_t tick, std::int64_t base_hz);

// ---------------------------------------------------------------- inbound (validated)
// Each returns Rejection::kNone and writes *out when the message is accepted; otherwise returns
// the reason and leaves *out untouched.

core::Rejection fromLcm(const swarm_teleop_lcm::imu_t& msg, core::UavId expected_uav_id,
                        const wire::ImuLimits& limits, wire::ImuSample* out);
/// out->deliver_s is set to out->stamp_s (the delivery time is the receiver's knowledge).
core::Rejection fromLcm(const swarm_teleop_lcm::mocap_t& msg, core::UavId expected_uav_id,
                        const wire::MocapLimits& limits, wire::MocapSample* out);
/// The accepted forces are clamped to [limits.min_N, limits.max_N].
core::Rejection fromLcm(const swarm_teleop_lcm::rotor_command_t& msg, core::UavId expected_uav_id,
                        const RotorLimits& limits, RotorCommand* out);
core::Rejection fromLcm(const swarm_teleop_lcm::haptic_state_t& msg,
                        const HapticStateLimits& limits, HapticDeviceState* out);
core::Rejection fromLcm(const swarm_teleop_lcm::haptic_force_t& msg,
                        const HapticForceLimits& limits, HapticForceCommand* out);
/// seq < 1 -> kMalformed; sim_time_ns < 0 -> kOutOfRange (no ordering check: the caller's).
core::Rejection fromLcm(const swarm_teleop_lcm::sim_clock_t& msg, SimClockSample* out);
/// Non-finite target -> kNonFinite; seq < 1 or active not in {0, 1} -> kMalformed; utime < 0 or
/// a component beyond limits.max_abs_m -> kOutOfRange. An inactive message is validated the same
/// way (its target is not used).
core::Rejection fromLcm(const swarm_teleop_lcm::hand_target_t& msg, const HandTargetLimits& limits,
                        HandTarget* out);

/// Empty, longer than 128 or non-printable name, unknown kind, seq < 1, clock_ns < -1, or an
/// ack (kAck) whose next_due_ns is not after clock_ns (it would vouch for nothing) ->
/// kMalformed; next_due_ns < -1 -> kOutOfRange.
core::Rejection fromLcm(const swarm_teleop_lcm::lockstep_ack_t& msg, LockstepReport* out);

/// Checks, before lcm-gen's decoder runs, the length fields that it trusts. LCM 1.4's generated
/// code decodes a string as assign(p, length - 1) after checking only length <= bytes left: a
/// length of 0 or a negative one throws std::length_error, and INT32_MIN (length - 1 wraps to
/// INT32_MAX) reads 2 GB past the datagram (found by test/fuzz/fuzz_lcm_links.cpp). Types
/// without a string need no check; lockstep_ack_t's only string, `name`, is its first field,
/// right after the 8-byte fingerprint.
template <typename Msg>
bool lengthFieldsSafe(const void*, std::uint32_t) { return true; }
template <>
inline bool lengthFieldsSafe<swarm_teleop_lcm::lockstep_ack_t>(const void* data, std::uint32_t size) {
  if (size < 12) return false;
  const auto* b = static_cast<const std::uint8_t*>(data) + 8;
  const std::int64_t len = static_cast<std::int32_t>((std::uint32_t{b[0]} << 24) | (std::uint32_t{b[1]} << 16) |
                                                     (std::uint32_t{b[2]} << 8) | std::uint32_t{b[3]});
  return len >= 1 && len <= static_cast<std::int64_t>(size) - 12;
}

/// Decodes an LCM payload into `msg`; false when the payload is not a valid encoding of the
/// type (wrong fingerprint, truncated, a bad length field): the caller counts it as
/// Rejection::kMalformed. `msg` is written only on success. Such a datagram would otherwise have
/// ended the receiving process (above); any exception of a decoder also means malformed.
template <typename Msg>
bool decodeLcm(const void* data, std::uint32_t size, Msg* msg) {
  if (size > static_cast<std::uint32_t>(std::numeric_limits<int>::max())) return false;
  if (!lengthFieldsSafe<Msg>(data, size)) return false;
  try {
    Msg m;
    if (m.decode(data, 0, static_cast<int>(size)) != static_cast<int>(size)) return false;
    *msg = std::move(m);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

// ---------------------------------------------------------------- streams

/// One received mocap message of UAV `uav_id`: decoded, validated (fromLcm) and sequence-checked
/// by `seq` (a duplicate or reordered sample is kStale). *out is written only when accepted.
/// Shared by every receiver of the tracker's link (position_node, safe_module).
core::Rejection receiveMocap(const void* data, std::uint32_t size, core::UavId uav_id, const wire::MocapLimits& limits,
                             SeqFilter* seq, wire::MocapSample* out);

}  // namespace links
}  // namespace swarm_teleop
