#include "swarm_teleop/stack/position_layer.hpp"

namespace swarm_teleop {
namespace stack {

void PositionLayerParams::validate() const {
  control.validate();
  tracker.validate();
  core::requireAbove("position_layer.vp_timeout_s", vp_timeout_s, 0.0, 10.0);
}

PositionLayer::PositionLayer(const PositionLayerParams& params, const core::Vec3& start_ned_m)
    : p_((params.validate(), params)), control_(p_.control), tracker_(p_.tracker) {
  core::requireAllInRange("position_layer.start_ned_m", start_ned_m, -1e6, 1e6);
  ref_.p_ned_m = start_ned_m;
}

bool PositionLayer::observeMocap(double stamp_s, const core::Vec3& pos_ned_m, const core::Vec3& rpy_rad) {
  if (!rpy_rad.allFinite() || !tracker_.update(stamp_s, pos_ned_m)) return false;
  rpy_rad_ = rpy_rad;
  return true;
}

void PositionLayer::observeReference(double t_s, const core::PositionReference& ref) {
  ref_ = ref;
  ref_rx_s_ = t_s;
}

const PositionLayerOutput& PositionLayer::step(double t_s) {
  out_.valid = tracker_.valid();
  if (!out_.valid) {  // nothing to control with yet
    ++no_mocap_;
    return out_;
  }
  if (t_s - ref_rx_s_ > p_.vp_timeout_s) {  // VP hold: last position, no motion
    ref_.dp_ned_mps.setZero();
    ref_.ddp_ned_mps2.setZero();
    out_.holding = true;
    ++vp_holds_;
  } else {
    out_.holding = false;
  }
  out_.state = core::UavState{tracker_.position_ned_m(), tracker_.velocity_ned_mps(), rpy_rad_.x(), rpy_rad_.y(),
                              rpy_rad_.z()};
  out_.setpoint = control_.update(ref_, out_.state, 0.0);
  return out_;
}

}  // namespace stack
}  // namespace swarm_teleop
