#include "swarm_teleop/stack/master_side.hpp"

namespace swarm_teleop {
namespace stack {

MasterSide::MasterSide(const core::PspmParams& pspm, const core::HapticFeedbackParams& feedback,
                       const std::vector<int>& control_set, const std::vector<int>& sensing_set,
                       const core::OperatorPresenceParams& presence)
    : sets_(feedback.num_agents), pspm_(pspm), feedback_(feedback), presence_(presence) {
  setSets(control_set, sensing_set);
}

void MasterSide::start(double t_s, const core::Vec3& q_m) {
  pspm_.reset(t_s, q_m);
  started_ = true;
}

core::ReceiveResult MasterSide::receive(double t_s, const core::HapticFeedbackSample& y) {
  return feedback_.receive(t_s, y);
}

bool MasterSide::applyFeedback(double t_s, const core::Vec3& q_m) {
  if (!started_ || !feedback_.hasNewData()) return false;
  core::Vec3 y;
  if (!feedback_.compute(t_s, sets_, &y)) return false;
  pspm_.update(t_s, q_m, y);  // y(k) at t_k, q(t_k)
  y_last_ = y;
  return true;
}

const core::Vec3& MasterSide::step(double t_s, const core::Vec3& q_m, const core::Vec3& qdot_mps) {
  if (!started_) return tau_;
  applyFeedback(t_s, q_m);
  pspm_.sample(t_s, q_m);
  tau_ = pspm_.force_N(q_m, qdot_mps);  // eq. (16)
  if (!presence_.engaged(t_s)) tau_ -= presence_.params().release_damping_Nspm * qdot_mps;  // passive: dissipates only
  return tau_;
}

void MasterSide::setSets(const std::vector<int>& control, const std::vector<int>& sensing) {
  const int n = sets_.numAgents();
  core::AgentSets::validateIds("sets.control", control, n, /*allow_empty=*/true);
  core::AgentSets::validateIds("sets.sensing", sensing, n, /*allow_empty=*/false);
  sets_.setControlSet(control);
  sets_.setSensingSet(sensing);
}

void MasterSide::setFeedbackMode(core::FeedbackMode mode, core::UavId leader_id) {
  if (mode == core::FeedbackMode::kLeader) feedback_.setLeader(leader_id);  // throws first
  feedback_.setMode(mode);
}

}  // namespace stack
}  // namespace swarm_teleop
