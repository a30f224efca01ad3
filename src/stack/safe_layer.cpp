#include "swarm_teleop/stack/safe_layer.hpp"

#include <limits>

namespace swarm_teleop {
namespace stack {

core::SafeModuleParams SafeLayerParams::flightDefaults() {
  core::SafeModuleParams p;
  p.imu_timeout_s = 0.08;
  p.max_jitter_s = 0.04;
  p.rate_window_s = 0.5;
  return p;
}

void SafeLayerParams::validate() const {
  module.validate();
  tracker.validate();
  core::requireInRange("safe_module.rate_hz", rate_hz, 50.0, 2000.0);
  if (output_divider < 1 || output_divider > 1000)
    throw core::ParamError("safe_module.output_divider: " + std::to_string(output_divider) + " is out of range [1, 1000]");
}

SafeLayer::SafeLayer(const SafeLayerParams& params)
    : p_((params.validate(), params)), safe_(p_.module), tracker_(p_.tracker) {}

void SafeLayer::observeSetpoint(double t_s, const core::AttitudeSetpoint& sp) {
  setpoint_news_ = true;
  safe_.observeSetpoint(t_s, sp);
}

void SafeLayer::observeInvalidSetpoint(double t_s) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  observeSetpoint(t_s, core::AttitudeSetpoint{nan, nan, nan, nan});
}

void SafeLayer::observeMocap(double t_s, double stamp_s, const core::Vec3& pos_ned_m, const core::Vec3& rpy_rad) {
  tracker_.update(stamp_s, pos_ned_m);
  safe_.observeMocap(t_s, core::UavState{pos_ned_m, tracker_.velocity_ned_mps(), rpy_rad.x(), rpy_rad.y(), rpy_rad.z()},
                     stamp_s);
}

const SafeLayerOutput& SafeLayer::step(double t_s) {
  const core::SafeMode last = out_.out.mode;
  out_.out = safe_.update(t_s);
  out_.mode_changed = first_ || out_.out.mode != last;
  first_ = false;
  out_.publish = out_.out.mode == core::SafeMode::kPassThrough
                     ? setpoint_news_
                     : (out_.mode_changed || iter_ % static_cast<std::uint64_t>(p_.output_divider) == 0);
  setpoint_news_ = false;
  ++iter_;
  return out_;
}

}  // namespace stack
}  // namespace swarm_teleop
