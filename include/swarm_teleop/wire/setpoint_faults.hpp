// Faults of one UAV's setpoint stream, from its position loop to its Safe Module (Section III-C,
// Fig. 5): what the Safe Module's setpoint rules (staleness, rate, jitter, range, NaN) are there
// to catch. The scenario runner applies them between the layers of its per-UAV stack
// (sim::StackFaults, scenario key `faults`), and setpoint_fault_relay_node applies the same code
// between the position node and the Safe Module node of a ROS flight, so that both fly one
// definition of each fault. Kinds (t_s in [at_s, at_s + duration_s)):
//   kSilent  nothing arrives;
//   kNan     the setpoint arrives as NaN (the Safe Module sees an invalid setpoint);
//   kRate    only the fraction `magnitude` of them arrives, evenly spread (a credit of magnitude
//            per setpoint; one passes each time the credit reaches 1);
//   kStall   every kStallEvery_s = 0.25 s from at_s they are held back for `magnitude` [s], then
//            arrive at once, in order;
//   kTilt    they arrive with roll = magnitude [rad] and pitch = 0: a tilt of exactly magnitude.
// Faults are checked in the order above (silent before NaN before rate, ...); the same kind twice
// at one instant: the first in the list counts. Times are the caller's clock [s] (simulated time
// in the runner and in lockstep). Not thread-safe; one instance per UAV.
#pragma once

#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "swarm_teleop/core/attitude_control.hpp"

namespace swarm_teleop {
namespace wire {

struct SetpointFault {
  enum class Kind { kSilent, kNan, kRate, kStall, kTilt };
  Kind kind = Kind::kSilent;
  double at_s = 0.0;  ///< onset [s], finite
  double duration_s = std::numeric_limits<double>::infinity();  ///< (0, inf]
  double magnitude = 0.0;  ///< kRate: fraction [0, 1]; kStall: hold [s] (0, 1]; kTilt: [rad] [-3.2, 3.2]
  bool activeAt(double t_s) const { return t_s >= at_s && t_s < at_s + duration_s; }
  /// Throws core::ParamError naming `key` (e.g. "faults[2]") and the field.
  void validate(const std::string& key) const;
};

class SetpointFaults {
 public:
  static constexpr double kStallEvery_s = 0.25;

  /// What becomes of one setpoint.
  enum class Fate {
    kWithheld,   ///< nothing arrives now (silent, rate, or held back by a stall)
    kInvalid,    ///< it arrives as NaN
    kDelivered,  ///< `arriving` holds what arrives now, in order (held-back ones first)
  };

  SetpointFaults() = default;
  /// Validates every fault (throws core::ParamError naming "faults[k]").
  explicit SetpointFaults(std::vector<SetpointFault> faults);

  bool empty() const { return faults_.empty(); }
  bool active(SetpointFault::Kind kind, double t_s) const { return find(kind, t_s) != nullptr; }
  /// The setpoint sp at t_s through the faults. For kDelivered *arriving holds the setpoints that
  /// arrive now (sp, possibly corrupted, last); otherwise it is left empty.
  Fate route(double t_s, core::AttitudeSetpoint sp, std::vector<core::AttitudeSetpoint>* arriving);

 private:
  const SetpointFault* find(SetpointFault::Kind kind, double t_s) const;
  std::vector<SetpointFault> faults_;
  std::vector<core::AttitudeSetpoint> held_;  // kStall
  double rate_credit_ = 0.0;                  // kRate
};

// ---- implementation (header-only, like network_link.hpp: the runner's library has no links library)

namespace detail {
inline constexpr const char* kSetpointFaultNames[] = {"position_silent", "nan_setpoint", "setpoint_rate",
                                                      "setpoint_stall", "setpoint_tilt"};
}  // namespace detail

/// The kind's name as in the scenario key `faults` ("position_silent", "nan_setpoint",
/// "setpoint_rate", "setpoint_stall", "setpoint_tilt"); parseSetpointFaultKind returns false for
/// any other name.
inline const char* toString(SetpointFault::Kind kind) { return detail::kSetpointFaultNames[static_cast<int>(kind)]; }

inline bool parseSetpointFaultKind(const std::string& name, SetpointFault::Kind* kind) {
  for (int k = 0; k < 5; ++k) {
    if (name == detail::kSetpointFaultNames[k]) {
      *kind = static_cast<SetpointFault::Kind>(k);
      return true;
    }
  }
  return false;
}

inline void SetpointFault::validate(const std::string& key) const {
  if (!std::isfinite(at_s)) throw core::ParamError(key + ".at_s = " + std::to_string(at_s) + " is not finite");
  if (!(duration_s > 0.0)) throw core::ParamError(key + ".duration_s = " + std::to_string(duration_s) + " must be > 0");
  // The scenario loader's ranges (docs/scenarios.md "Faults"): a stall of 0.25 s or more holds
  // everything; a tilt beyond pi/2 is as wrong as one below it.
  switch (kind) {
    case Kind::kRate: core::requireInRange(key + ".magnitude", magnitude, 0.0, 1.0); break;
    case Kind::kStall: core::requireAbove(key + ".magnitude", magnitude, 0.0, 1.0); break;
    case Kind::kTilt: core::requireInRange(key + ".magnitude", magnitude, -3.2, 3.2); break;
    default: break;
  }
}

inline SetpointFaults::SetpointFaults(std::vector<SetpointFault> faults) : faults_(std::move(faults)) {
  for (std::size_t k = 0; k < faults_.size(); ++k) faults_[k].validate("faults[" + std::to_string(k) + "]");
}

inline const SetpointFault* SetpointFaults::find(SetpointFault::Kind kind, double t_s) const {
  for (const SetpointFault& f : faults_)
    if (f.kind == kind && f.activeAt(t_s)) return &f;
  return nullptr;
}

inline SetpointFaults::Fate SetpointFaults::route(double t_s, core::AttitudeSetpoint sp,
                                                  std::vector<core::AttitudeSetpoint>* arriving) {
  using K = SetpointFault::Kind;
  arriving->clear();
  if (active(K::kSilent, t_s)) return Fate::kWithheld;
  if (active(K::kNan, t_s)) return Fate::kInvalid;
  if (const SetpointFault* f = find(K::kRate, t_s)) {
    rate_credit_ += f->magnitude;
    if (rate_credit_ < 1.0) return Fate::kWithheld;
    rate_credit_ -= 1.0;
  }
  if (const SetpointFault* f = find(K::kTilt, t_s)) {
    sp.roll_rad = f->magnitude;  // the whole tilt in roll, so that the tilt is exactly magnitude
    sp.pitch_rad = 0.0;
  }
  const SetpointFault* stall = find(K::kStall, t_s);
  if (stall && std::fmod(t_s - stall->at_s, kStallEvery_s) < stall->magnitude) {
    held_.push_back(sp);  // held back ...
    return Fate::kWithheld;
  }
  arriving->swap(held_);  // ... then all at once
  arriving->push_back(sp);
  return Fate::kDelivered;
}

}  // namespace wire
}  // namespace swarm_teleop
