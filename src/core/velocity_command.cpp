#include "swarm_teleop/core/velocity_command.hpp"

namespace swarm_teleop {
namespace core {

void VelocityCommandParams::validate() const {
  requireAbove("teleop.lambda", lambda, 0.0, 1e4);
  filter.validate("teleop.filter");
  requireInRange("teleop.stale_timeout_s", stale_timeout_s, 0.0, 1e4);
  requireAbove("teleop.max_abs_q_m", max_abs_q_m, 0.0, 100.0);
}

namespace {
const VelocityCommandParams& validated(const VelocityCommandParams& p) {
  p.validate();
  return p;
}
}  // namespace

VelocityCommand::VelocityCommand(const VelocityCommandParams& params)
    : params_(validated(params)), filter_(params_.filter) {}

void VelocityCommand::reset() {
  filter_.reset(Vec3::Zero());
  q_held_.setZero();
  t_last_rx_s_ = 0.0;
  received_ = false;
  stale_ = false;
}

bool VelocityCommand::receive(double t_s, const Vec3& q_m) {
  if (!std::isfinite(t_s)) {
    health_.count(Rejection::kMalformed);
    return false;
  }
  if (!allFinite(q_m)) {
    health_.count(Rejection::kNonFinite);
    return false;
  }
  if (q_m.cwiseAbs().maxCoeff() > params_.max_abs_q_m || (received_ && t_s < t_last_rx_s_)) {
    health_.count(Rejection::kOutOfRange);
    return false;
  }
  q_held_ = q_m;  // ZOH until the next reception, eq. (14) "for t in [t_k, t_{k+1})"
  t_last_rx_s_ = t_s;
  received_ = true;
  stale_ = false;
  health_.count(Rejection::kNone);
  return true;
}

void VelocityCommand::step(double t_s, bool in_control_set) {
  if (params_.stale_timeout_s > 0.0 && std::isfinite(t_s)) {
    const bool now_stale = !received_ || (t_s - t_last_rx_s_ > params_.stale_timeout_s);
    if (now_stale && !stale_ && received_) health_.count(Rejection::kStale);
    stale_ = now_stale;
  }
  // Outside N_t (or stale) the filter input is 0: u^t_i decays smoothly to zero via H.
  const bool drive = in_control_set && !stale_;
  filter_.step(drive ? q_held_ : Vec3::Zero());
}

}  // namespace core
}  // namespace swarm_teleop
