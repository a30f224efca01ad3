// Eq. (14): the human velocity command of the PSPM-based teleoperation layer (Sec. II-D),
//
//   u^t_i(t) = lambda H[q(k)]   for i in N_t,     u^t_i = 0 otherwise,    t in [t_k, t_{k+1}),
//
// computed on UAV i's side from the master configurations q(k) it receives over the network.
// q(k) arrives at irregular reception times t_k (delay, jitter, loss); between receptions the
// last good q(k) is held (ZOH) and fed to H[.] (lowpass_filter.hpp), which makes u^t_i C^1 so
// that the VP (10) has a smooth p_ddot for the position controller (7)(8).
//
// Membership in N_t is an input of every step (sets may change at runtime). When agent i is
// not in N_t the filter input is 0, so u^t_i decays smoothly (through H) to zero instead of
// jumping; an agent that was never in N_t outputs exactly zero.
//
// Safe behaviour on bad or missing input:
// - non-finite q(k) or t_k: rejected, counted (health().non_finite / malformed), last good
//   q(k) held;
// - |q_j(k)| > max_abs_q_m (impossible for the device): rejected, counted (out_of_range), held;
// - reception time earlier than the previous one: rejected, counted (out_of_range);
// - staleness: if stale_timeout_s > 0 and no good q(k) was received for longer than
//   stale_timeout_s (or none was ever received), the filter input becomes 0, i.e. the command
//   DECAYS SMOOTHLY TO ZERO through H (the VPs stop being teledriven and keep only their
//   formation/obstacle behaviour, which Proposition 1 keeps stable). Counted once per stale
//   episode in health().stale; the next good q(k) resumes normal operation.
#pragma once

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/lowpass_filter.hpp"

namespace swarm_teleop {
namespace core {

struct VelocityCommandParams {
  /// lambda of eq. (14) [(m/s)/m], range (0, 1e4]. Default 20: the 0.06 m half-workspace of
  /// the Omega.3 maps to 1.2 m/s.
  double lambda = 20.0;
  /// H[.] of eq. (14); filter.dt_s is the step of step() (the VP loop period, default 1/150 s).
  LowPassFilterParams filter;
  /// Staleness timeout [s], range [0, 1e4]; 0 disables the check. Default 0.5 s.
  double stale_timeout_s = 0.5;
  /// Largest accepted |q_j(k)| per axis [m], range (0, 100]. Default 1 m (the device workspace
  /// is a 0.12 m cube; anything beyond 1 m is corrupt data).
  double max_abs_q_m = 1.0;

  /// Throws ParamError naming the key ("teleop.lambda", "teleop.filter.damping", ...).
  void validate() const;
};

class VelocityCommand {
 public:
  explicit VelocityCommand(const VelocityCommandParams& params);

  /// Reception of q(k) (master configuration [m], device frame mapped to NED by the caller)
  /// at local reception time t_s [s]. Returns true if accepted (held until the next one).
  bool receive(double t_s, const Vec3& q_m);

  /// Advances H[.] by one step dt = params().filter.dt_s ending at time t_s [s].
  /// in_control_set: whether this agent is in N_t now (AgentSets::inControl(id)).
  void step(double t_s, bool in_control_set);

  /// u^t_i = lambda H[q(k)] [m/s, NED] (zero-decaying outside N_t / when stale).
  Vec3 command_mps() const { return params_.lambda * filter_.output(); }
  /// du^t_i/dt [m/s^2, NED], exact derivative of the filter output (for p_ddot).
  Vec3 commandRate_mps2() const { return params_.lambda * filter_.derivative(); }
  /// Last accepted q(k) [m].
  const Vec3& heldQ_m() const { return q_held_; }
  /// True while the stale timeout is exceeded (filter input forced to 0).
  bool stale() const { return stale_; }
  /// Reception time of the last accepted q(k) [s]; meaningful only if hasReceived().
  double lastReception_s() const { return t_last_rx_s_; }
  bool hasReceived() const { return received_; }

  void reset();
  const VelocityCommandParams& params() const { return params_; }
  const InputHealth& health() const { return health_; }

 private:
  VelocityCommandParams params_;
  LowPassFilter3 filter_;
  Vec3 q_held_ = Vec3::Zero();
  double t_last_rx_s_ = 0.0;
  bool received_ = false;
  bool stale_ = false;
  InputHealth health_;
};

}  // namespace core
}  // namespace swarm_teleop
