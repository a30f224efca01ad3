#include "swarm_teleop/stack/vp_layer.hpp"

namespace swarm_teleop {
namespace stack {

void VpLayerParams::validate() const {
  vp.validate();
  teleop.validate();
  leash.validate();
  core::requireAbove("vp_layer.velocity_timeout_s", velocity_timeout_s, 0.0, 10.0);
}

VpLayer::VpLayer(const VpLayerParams& params, int index, const core::Vec3& start_ned_m,
                 const std::vector<core::NeighbourSpec>& neighbours,
                 const std::vector<core::Vec3>& neighbour_start_ned_m)
    : p_((params.validate(), params)),
      index_(index),
      vp_(p_.vp, index, start_ned_m, neighbours),
      command_(p_.teleop),
      leash_(p_.leash),
      neighbour_pos_(neighbour_start_ned_m),
      pos_(start_ned_m) {  // the UAV starts where its VP starts
  if (neighbour_pos_.size() != neighbours.size())
    throw core::ParamError("vp_layer.neighbour_start_ned_m: " + std::to_string(neighbour_pos_.size()) +
                           " positions for " + std::to_string(neighbours.size()) + " neighbours");
}

bool VpLayer::observeMasterCommand(double t_s, const core::Vec3& q_m) {
  return in_control_ && command_.receive(t_s, q_m);  // eq. (14): only members of N_t are teledriven
}

const VpLayerOutput& VpLayer::step(double t_s, const std::vector<core::Obstacle>& obstacles,
                                   const core::VpPeer* peers, std::size_t n_peers) {
  command_.step(t_s, in_control_);  // through H; decays to 0 outside N_t or when stale
  const bool uav_fresh = t_s - vel_rx_s_ <= p_.velocity_timeout_s;
  const core::Vec3 ut = command_.command_mps();
  const core::Vec3 ut_leashed = leash_.apply(ut, vp_.state().p_ned_m, pos_);  // the UAV's latest known position
  if (ut_leashed != ut) ++leash_steps_;
  out_.state = &vp_.step(p_.vp.dt_s, ut_leashed,
                         core::VirtualPoint::Surroundings{neighbour_pos_.data(), neighbour_pos_.size(), peers, n_peers,
                                                          obstacles.data(), obstacles.size()});
  out_.send_y = false;
  if (in_sensing_) {
    if (uav_fresh) {
      out_.send_y = true;
      out_.y = core::HapticFeedbackSample{id(), ++y_seq_, vel_, out_.state->uo_ned_mps};
    } else {
      ++y_withheld_;
    }
  }
  return out_;
}

}  // namespace stack
}  // namespace swarm_teleop
