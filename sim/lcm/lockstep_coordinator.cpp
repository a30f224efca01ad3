// Lockstep bookkeeping of the simulator (lockstep_coordinator.hpp).
#include "swarm_teleop/sim/lcm/lockstep_coordinator.hpp"

#include <algorithm>

namespace swarm_teleop {
namespace sim {

void LockstepParams::validate() const {
  core::requireInRange("lockstep.expected", expected, 1, 100000);
  core::requireInRange("lockstep.grace_s", grace_s, 0.5, 600.0);
}

LockstepCoordinator::LockstepCoordinator(const LockstepParams& params) : p_(params) { p_.validate(); }

int LockstepCoordinator::find(const std::string& name) const {
  for (std::size_t k = 0; k < participants_.size(); ++k) {
    if (participants_[k].name == name) return static_cast<int>(k);
  }
  return -1;
}

LockstepChange LockstepCoordinator::onReport(const links::LockstepReport& r, int group, double wall_s) {
  const int k = find(r.name);
  if (r.kind == links::LockstepKind::kHello) {
    if (k >= 0 && participants_[static_cast<std::size_t>(k)].instance == r.instance) {
      participants_[static_cast<std::size_t>(k)].last_report_wall_s = wall_s;  // a repeated HELLO
      return LockstepChange::kNone;
    }
    LockstepParticipant p;
    p.name = r.name;
    p.instance = r.instance;
    p.group = group;
    p.last_seq = r.seq;
    p.last_report_wall_s = wall_s;
    if (k >= 0) {  // the same name, a new process: it replaces the old one
      participants_[static_cast<std::size_t>(k)] = p;
      ++restarts_;
      return LockstepChange::kRestarted;
    }
    participants_.push_back(p);
    ++joins_;
    if (static_cast<int>(participants_.size()) >= p_.expected) joined_ = true;
    return LockstepChange::kJoined;
  }
  if (k < 0) {
    ++strays_;
    return LockstepChange::kNone;
  }
  LockstepParticipant& p = participants_[static_cast<std::size_t>(k)];
  if (p.instance != r.instance || r.seq <= p.last_seq) {
    ++ignored_;
    return LockstepChange::kNone;
  }
  p.last_seq = r.seq;
  p.last_report_wall_s = wall_s;
  if (r.kind == links::LockstepKind::kBye) {
    participants_.erase(participants_.begin() + k);
    ++leaves_;
    return LockstepChange::kLeft;
  }
  // An ack: the participant is done up to its clock, due again at next_due (never moves back:
  // a reordered older ack cannot un-finish work that a newer one reported).
  p.next_due_ns = std::max(p.next_due_ns, r.next_due_ns);
  p.clock_ns = std::max(p.clock_ns, r.clock_ns);
  ++p.acks;
  return LockstepChange::kNone;
}

bool LockstepCoordinator::clocked(int group, bool device_clocked, bool uavs_clocked) const {
  if (group == kSharedGroup) return true;
  return group == 0 ? device_clocked : uavs_clocked;
}

bool LockstepCoordinator::ready(std::int64_t t_ns, bool device_clocked, bool uavs_clocked) const {
  for (const LockstepParticipant& p : participants_) {
    if (clocked(p.group, device_clocked, uavs_clocked) && p.next_due_ns <= t_ns) return false;
  }
  return true;
}

std::vector<std::string> LockstepCoordinator::blockers(std::int64_t t_ns, bool device_clocked, bool uavs_clocked,
                                                       std::size_t max) const {
  std::vector<std::string> out;
  for (const LockstepParticipant& p : participants_) {
    if (out.size() >= max) break;
    if (clocked(p.group, device_clocked, uavs_clocked) && p.next_due_ns <= t_ns) out.push_back(p.name);
  }
  return out;
}

void LockstepCoordinator::beginWait(std::int64_t t_ns, double wall_s) {
  wait_t_ns_ = t_ns;
  wait_start_wall_s_ = wall_s;
}

std::vector<std::string> LockstepCoordinator::dropOverdue(std::int64_t t_ns, bool device_clocked, bool uavs_clocked,
                                                          double wall_s) {
  std::vector<std::string> out;
  const double since_wait = t_ns == wait_t_ns_ ? wall_s - wait_start_wall_s_ : 0.0;
  for (std::size_t k = 0; k < participants_.size();) {
    const LockstepParticipant& p = participants_[k];
    const bool blocking = clocked(p.group, device_clocked, uavs_clocked) && p.next_due_ns <= t_ns;
    const double silent = std::min(since_wait, wall_s - p.last_report_wall_s);
    if (blocking && silent > p_.grace_s) {
      out.push_back(p.name);
      participants_.erase(participants_.begin() + static_cast<std::ptrdiff_t>(k));
      ++dropped_;
    } else {
      ++k;
    }
  }
  return out;
}

}  // namespace sim
}  // namespace swarm_teleop
