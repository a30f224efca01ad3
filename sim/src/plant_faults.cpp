#include "swarm_teleop/sim/plant_faults.hpp"

namespace swarm_teleop {
namespace sim {

bool isPlantFault(FaultKind kind) {
  switch (kind) {
    case FaultKind::kMocapFreeze:
    case FaultKind::kMocapDropout:
    case FaultKind::kMocapJump:
    case FaultKind::kImuLoss:
    case FaultKind::kImuSaturation:
    case FaultKind::kImuBias:
    case FaultKind::kRotorLoss:
    case FaultKind::kRotorDegrade:
      return true;
    default:
      return false;
  }
}

PlantFaults::PlantFaults(const std::vector<FaultSpec>& faults, int num_uavs, double gyro_range_rps)
    : last_(static_cast<std::size_t>(num_uavs)),
      have_last_(static_cast<std::size_t>(num_uavs), false),
      gyro_range_rps_(gyro_range_rps) {
  for (const FaultSpec& f : faults) {
    if (!isPlantFault(f.kind) || !f.uav.inTeam(num_uavs)) continue;
    if (faults_.empty()) faults_.resize(static_cast<std::size_t>(num_uavs));
    faults_[f.uav.index()].push_back(f);
  }
}

const FaultSpec* PlantFaults::active(int i, FaultKind k, double t_s) const {
  if (faults_.empty()) return nullptr;
  for (const FaultSpec& f : faults_[static_cast<std::size_t>(i)])
    if (f.kind == k && f.activeAt(t_s)) return &f;
  return nullptr;
}

bool PlantFaults::mocap(int i, double t_s, wire::MocapSample* s) {
  if (faults_.empty()) return true;
  const auto k = static_cast<std::size_t>(i);
  if (active(i, FaultKind::kMocapDropout, t_s)) return false;
  if (active(i, FaultKind::kMocapFreeze, t_s) && have_last_[k]) {  // the tracker repeats its last pose
    s->pos_ned_m = last_[k].pos_ned_m;
    s->rpy_rad = last_[k].rpy_rad;
  } else {
    last_[k] = *s;
    have_last_[k] = true;
  }
  if (const FaultSpec* f = active(i, FaultKind::kMocapJump, t_s)) s->pos_ned_m.x() += f->magnitude;
  return true;
}

bool PlantFaults::imu(int i, double t_s, wire::ImuSample* s) const {
  if (faults_.empty()) return true;
  if (active(i, FaultKind::kImuLoss, t_s)) return false;
  if (const FaultSpec* f = active(i, FaultKind::kImuBias, t_s)) s->gyro_body_rps.x() += f->magnitude;
  if (active(i, FaultKind::kImuSaturation, t_s)) {
    s->gyro_body_rps.x() = gyro_range_rps_;
    s->gyro_saturated = true;
  }
  return true;
}

void PlantFaults::rotors(int i, double t_s, core::Vec4* f_N) const {
  if (faults_.empty()) return;
  if (active(i, FaultKind::kRotorLoss, t_s)) (*f_N)(0) = 0.0;  // rotor 1 gives nothing
  if (const FaultSpec* d = active(i, FaultKind::kRotorDegrade, t_s)) (*f_N)(0) *= 1.0 - d->magnitude;
}

}  // namespace sim
}  // namespace swarm_teleop
