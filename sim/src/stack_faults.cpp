#include "swarm_teleop/sim/stack_faults.hpp"

#include <cmath>

#include "swarm_teleop/sim/plant_faults.hpp"

namespace swarm_teleop {
namespace sim {

StackFaults::StackFaults(const std::vector<FaultSpec>& faults, int uav_id) : uav_id_(uav_id) {
  for (const FaultSpec& f : faults)
    if (f.uav == uav_id && !isPlantFault(f.kind)) faults_.push_back(f);
}

const FaultSpec* StackFaults::find(FaultKind kind, double t_s) const {
  for (const FaultSpec& f : faults_)
    if (f.kind == kind && f.activeAt(t_s)) return &f;
  return nullptr;
}

double clockLag_s(const std::vector<FaultSpec>& faults, int uav_id, double t_s) {
  double lag = 0.0;
  for (const FaultSpec& f : faults)
    if (f.kind == FaultKind::kClockJump && f.uav == uav_id && t_s >= f.at_s) lag += f.magnitude;
  return lag;
}

double StackFaults::clockLag_s(double t_s) const { return sim::clockLag_s(faults_, uav_id_, t_s); }

bool StackFaults::restartDue(double t_s) {
  if (restarted_) return false;
  for (const FaultSpec& f : faults_) {
    if (f.kind != FaultKind::kPositionRestart) continue;
    restarted_ = t_s >= f.at_s + f.duration_s;
    return restarted_;
  }
  return false;
}

void StackFaults::deliverSetpoint(double t_s, double t_stack_s, core::AttitudeSetpoint sp, stack::UavStack* stack) {
  if (active(FaultKind::kPositionSilent, t_s)) return;
  if (active(FaultKind::kNanSetpoint, t_s)) return stack->safe.observeInvalidSetpoint(t_stack_s);
  if (const FaultSpec* f = find(FaultKind::kSetpointRate, t_s)) {
    rate_credit_ += f->magnitude;
    if (rate_credit_ < 1.0) return;
    rate_credit_ -= 1.0;
  }
  if (const FaultSpec* f = find(FaultKind::kSetpointTilt, t_s)) sp.roll_rad = f->magnitude;
  const FaultSpec* stall = find(FaultKind::kSetpointStall, t_s);
  if (stall && std::fmod(t_s - stall->at_s, kStallEvery_s) < stall->magnitude) {
    held_.push_back(sp);  // held back ...
    return;
  }
  for (const core::AttitudeSetpoint& h : held_) stack->deliverSetpoint(t_stack_s, h);  // ... then all at once
  held_.clear();
  stack->deliverSetpoint(t_stack_s, sp);
}

}  // namespace sim
}  // namespace swarm_teleop
