// Fuzz harness: the LCM message handling of every link (include/swarm_teleop/links): decode
// arbitrary bytes as each LCM type (decodeLcm), validate what decodes (fromLcm with the
// default limits), and the mocap receiver with its sequence filter (receiveMocap). The first
// byte picks the type. Invariants: nothing crashes or leaks; an accepted message has finite
// fields within its limits (rotor forces clamped to the rotor's range).
#include "fuzz_common.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop_lcm/hand_target_t.hpp"
#include "swarm_teleop_lcm/haptic_force_t.hpp"
#include "swarm_teleop_lcm/haptic_state_t.hpp"
#include "swarm_teleop_lcm/imu_t.hpp"
#include "swarm_teleop_lcm/lockstep_ack_t.hpp"
#include "swarm_teleop_lcm/mocap_t.hpp"
#include "swarm_teleop_lcm/rotor_command_t.hpp"
#include "swarm_teleop_lcm/sim_clock_t.hpp"

using swarm_teleop::core::UavId;

namespace l = swarm_teleop::links;
namespace wire = swarm_teleop::wire;
using swarm_teleop::core::Rejection;
using swarm_teleop::fuzz::require;
using swarm_teleop::fuzz::requireFinite;

namespace {

template <typename Msg, typename Check>
void decodeThen(const std::uint8_t* p, std::size_t n, Check&& check) {
  Msg m;
  if (l::decodeLcm(p, static_cast<std::uint32_t>(n), &m)) check(m);
}

}  // namespace

extern "C" int fuzz_lcm_links(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t kind = data[0] % 9;
  const std::uint8_t* p = data + 1;
  const std::size_t n = size - 1;
  switch (kind) {
    case 0:
      decodeThen<swarm_teleop_lcm::imu_t>(p, n, [](const auto& m) {
        wire::ImuSample s;
        const wire::ImuLimits lim;
        if (l::fromLcm(m, UavId(1), lim, &s) == Rejection::kNone) {
          requireFinite(s.accel_body_mps2);
          requireFinite(s.gyro_body_rps);
          require(std::isfinite(s.stamp_s));
          for (int k = 0; k < 3; ++k) require(std::abs(s.gyro_body_rps(k)) <= lim.gyro_range_rps + lim.gyro_resolution_rps);
        }
      });
      break;
    case 1:
      decodeThen<swarm_teleop_lcm::mocap_t>(p, n, [](const auto& m) {
        wire::MocapSample s;
        if (l::fromLcm(m, UavId(1), wire::MocapLimits{}, &s) == Rejection::kNone) {
          requireFinite(s.pos_ned_m);
          requireFinite(s.rpy_rad);
        }
      });
      break;
    case 2:
      decodeThen<swarm_teleop_lcm::rotor_command_t>(p, n, [](const auto& m) {
        l::RotorCommand c;
        const l::RotorLimits lim;
        if (l::fromLcm(m, UavId(1), lim, &c) == Rejection::kNone) {
          requireFinite(c.rotor_force_N);
          for (int k = 0; k < 4; ++k) require(c.rotor_force_N(k) >= lim.min_N && c.rotor_force_N(k) <= lim.max_N);
        }
      });
      break;
    case 3:
      decodeThen<swarm_teleop_lcm::haptic_state_t>(p, n, [](const auto& m) {
        l::HapticDeviceState s;
        if (l::fromLcm(m, l::HapticStateLimits{}, &s) == Rejection::kNone) {
          requireFinite(s.q_m);
          requireFinite(s.qdot_mps);
          requireFinite(s.human_force_N);
        }
      });
      break;
    case 4:
      decodeThen<swarm_teleop_lcm::haptic_force_t>(p, n, [](const auto& m) {
        l::HapticForceCommand c;
        const l::HapticForceLimits lim;
        if (l::fromLcm(m, lim, &c) == Rejection::kNone) {
          requireFinite(c.force_N);
          require(c.force_N.cwiseAbs().maxCoeff() <= lim.max_abs_force_N);
        }
      });
      break;
    case 5:
      decodeThen<swarm_teleop_lcm::sim_clock_t>(p, n, [](const auto& m) {
        l::SimClockSample c;
        if (l::fromLcm(m, &c) == Rejection::kNone) require(c.sim_time_ns >= 0 && c.seq >= 1);
      });
      break;
    case 6:
      decodeThen<swarm_teleop_lcm::hand_target_t>(p, n, [](const auto& m) {
        l::HandTarget h;
        const l::HandTargetLimits lim;
        if (l::fromLcm(m, lim, &h) == Rejection::kNone) {
          requireFinite(h.target_m);
          require(h.target_m.cwiseAbs().maxCoeff() <= lim.max_abs_m);
        }
      });
      break;
    case 7:
      decodeThen<swarm_teleop_lcm::lockstep_ack_t>(p, n, [](const auto& m) {
        l::LockstepReport r;
        if (l::fromLcm(m, &r) == Rejection::kNone) require(!r.name.empty() && r.name.size() <= 128 && r.seq >= 1);
      });
      break;
    default: {  // the mocap receiver with its sequence filter, twice (a duplicate must be stale)
      l::SeqFilter seq;
      wire::MocapSample s;
      const Rejection a = l::receiveMocap(p, static_cast<std::uint32_t>(n), UavId(1), wire::MocapLimits{}, &seq, &s);
      const Rejection b = l::receiveMocap(p, static_cast<std::uint32_t>(n), UavId(1), wire::MocapLimits{}, &seq, &s);
      if (a == Rejection::kNone) {
        requireFinite(s.pos_ned_m);
        require(b == Rejection::kStale);
      }
      break;
    }
  }
  return 0;
}

#ifdef SWARM_FUZZ_ENTRY
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) { return fuzz_lcm_links(data, size); }
#endif
