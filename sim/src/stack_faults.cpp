#include "swarm_teleop/sim/stack_faults.hpp"

#include <cmath>
#include <utility>

#include "swarm_teleop/sim/plant_faults.hpp"

namespace swarm_teleop {
namespace sim {

namespace {

// The scenario's kinds of the setpoint stream, as wire::SetpointFault kinds.
bool setpointKind(FaultKind k, wire::SetpointFault::Kind* out) {
  using L = wire::SetpointFault::Kind;
  switch (k) {
    case FaultKind::kPositionSilent: *out = L::kSilent; return true;
    case FaultKind::kNanSetpoint: *out = L::kNan; return true;
    case FaultKind::kSetpointRate: *out = L::kRate; return true;
    case FaultKind::kSetpointStall: *out = L::kStall; return true;
    case FaultKind::kSetpointTilt: *out = L::kTilt; return true;
    default: return false;
  }
}

wire::SetpointFaults setpointFaultsOf(const std::vector<FaultSpec>& faults, core::UavId uav) {
  std::vector<wire::SetpointFault> out;
  for (const FaultSpec& f : faults) {
    wire::SetpointFault s;
    if (f.uav != uav || !setpointKind(f.kind, &s.kind)) continue;
    s.at_s = f.at_s;
    s.duration_s = f.duration_s;
    s.magnitude = f.magnitude;
    out.push_back(s);
  }
  return wire::SetpointFaults(std::move(out));
}

}  // namespace

StackFaults::StackFaults(const std::vector<FaultSpec>& faults, core::UavId uav)
    : uav_(uav), setpoint_(setpointFaultsOf(faults, uav)) {
  wire::SetpointFault::Kind unused;
  for (const FaultSpec& f : faults)  // the setpoint stream's kinds live in setpoint_ alone
    if (f.uav == uav && !isPlantFault(f.kind) && !setpointKind(f.kind, &unused)) faults_.push_back(f);
}

const FaultSpec* StackFaults::find(FaultKind kind, double t_s) const {
  for (const FaultSpec& f : faults_)
    if (f.kind == kind && f.activeAt(t_s)) return &f;
  return nullptr;
}

double clockLag_s(const std::vector<FaultSpec>& faults, core::UavId uav, double t_s) {
  double lag = 0.0;
  for (const FaultSpec& f : faults)
    if (f.kind == FaultKind::kClockJump && f.uav == uav && t_s >= f.at_s) lag += f.magnitude;
  return lag;
}

double StackFaults::clockLag_s(double t_s) const { return sim::clockLag_s(faults_, uav_, t_s); }

bool StackFaults::restartDue(double t_s) {
  if (restarted_) return false;
  for (const FaultSpec& f : faults_) {
    if (f.kind != FaultKind::kPositionRestart) continue;
    restarted_ = t_s >= f.at_s + f.duration_s;
    return restarted_;
  }
  return false;
}

void StackFaults::deliverSetpoint(double t_s, double t_stack_s, const core::AttitudeSetpoint& sp,
                                  stack::UavStack* stack) {
  using Fate = wire::SetpointFaults::Fate;
  switch (setpoint_.route(t_s, sp, &arriving_)) {
    case Fate::kWithheld: return;
    case Fate::kInvalid: return stack->safe.observeInvalidSetpoint(t_stack_s);
    case Fate::kDelivered:
      for (const core::AttitudeSetpoint& a : arriving_) stack->deliverSetpoint(t_stack_s, a);
      return;
  }
}

}  // namespace sim
}  // namespace swarm_teleop
