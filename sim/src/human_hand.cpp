#include "swarm_teleop/sim/human_hand.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

namespace swarm_teleop {
namespace sim {

void HumanHandParams::validate() const {
  core::requireInRange("operator.stiffness_Npm", stiffness_Npm, 0.0, 5000.0);
  core::requireInRange("operator.damping_Nspm", damping_Nspm, 0.0, 200.0);
  core::requireAbove("operator.max_force_N", max_force_N, 0.0, 100.0);
  for (std::size_t i = 0; i < script.size(); ++i) {
    const std::string key = "operator.script[" + std::to_string(i) + "].";
    const OperatorKeyframe& k = script[i];
    core::requireInRange(key + "t_s", k.t_s, 0.0, std::numeric_limits<double>::max());
    if (i > 0 && !(k.t_s > script[i - 1].t_s)) {
      std::ostringstream os;
      os << key << "t_s = " << k.t_s << " is not greater than operator.script[" << i - 1
         << "].t_s = " << script[i - 1].t_s << " (times must be strictly increasing)";
      throw core::ParamError(os.str());
    }
    core::requireAllInRange(key + "target_m", k.target_m, -0.2, 0.2);
  }
}

namespace {
const HumanHandParams& validated(const HumanHandParams& p) {
  p.validate();
  return p;
}
}  // namespace

HumanHand::HumanHand(const HumanHandParams& params) : p_(validated(params)) {}

std::size_t HumanHand::segment(double t_s) const {
  // Index of the last keyframe with t_i <= t_s (script non-empty, t_s >= t_0). Binary search:
  // scripts may be long and this runs at the device rate.
  const auto it = std::upper_bound(
      p_.script.begin(), p_.script.end(), t_s,
      [](double t, const OperatorKeyframe& k) { return t < k.t_s; });
  return static_cast<std::size_t>(it - p_.script.begin()) - 1;
}

bool HumanHand::setTargetOverride(const core::Vec3& target_m) {
  if (!core::allFinite(target_m)) {
    health_.count(core::Rejection::kNonFinite);
    return false;
  }
  if (!(target_m.cwiseAbs().maxCoeff() <= 0.2)) {
    health_.count(core::Rejection::kOutOfRange);
    return false;
  }
  override_m_ = target_m;
  overridden_ = true;
  return true;
}

core::Vec3 HumanHand::target_m(double t_s) const {
  if (overridden_) return override_m_;
  if (p_.script.empty()) return core::Vec3::Zero();
  // NaN: the first keyframe (a defined, in-range value; force_N refuses NaN times anyway).
  if (std::isnan(t_s) || t_s <= p_.script.front().t_s) return p_.script.front().target_m;
  if (t_s >= p_.script.back().t_s) return p_.script.back().target_m;
  const std::size_t i = segment(t_s);
  const OperatorKeyframe& a = p_.script[i];
  if (a.hold) return a.target_m;
  const OperatorKeyframe& b = p_.script[i + 1];
  const double s = (t_s - a.t_s) / (b.t_s - a.t_s);  // in [0, 1): times strictly increase
  return a.target_m + s * (b.target_m - a.target_m);
}

bool HumanHand::released(double t_s) const {
  if (overridden_) return false;  // a live operator holds the handle
  if (p_.script.empty() || std::isnan(t_s) || t_s < p_.script.front().t_s) return false;
  return p_.script[segment(t_s)].released;
}

core::Vec3 HumanHand::force_N(double t_s, const core::Vec3& q_m, const core::Vec3& qdot_mps) {
  if (!std::isfinite(t_s) || !core::allFinite(q_m) || !core::allFinite(qdot_mps)) {
    health_.count(core::Rejection::kNonFinite);
    return core::Vec3::Zero();  // safe value: hand off the device
  }
  health_.count(core::Rejection::kNone);
  if (released(t_s)) return core::Vec3::Zero();
  // Clamping the whole sum keeps the hand passive: with the saturated spring storage U(e) of
  // the header (K|e|^2/2, linear beyond |K e| = F), dU/dt + f^T q_dot <= 0 holds in each of
  // the four saturated / unsaturated cases of K e and K e - B q_dot (see the header), so no
  // separate treatment of spring and damper is needed, and the damping stays active under
  // saturation (which keeps the zero-order-hold sampling at the device rate dissipative).
  const core::Vec3 f = core::clampNorm(
      p_.stiffness_Npm * (target_m(t_s) - q_m) - p_.damping_Nspm * qdot_mps, p_.max_force_N);
  return f;
}

}  // namespace sim
}  // namespace swarm_teleop
