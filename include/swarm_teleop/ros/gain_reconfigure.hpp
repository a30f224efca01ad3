// Runtime gain changes through dynamic_reconfigure (docs/ros.md), the same way in every node.
//
//   GainReconfigure<swarm_teleop::PositionGainsConfig> gains(pnh, initial, [&](const auto& c) {
//     controller.setGains(...);   // validates; throws core::ParamError to refuse the set
//   });
//
// - The initial values are the node's validated scenario values (not the .cfg defaults): the
//   server is created, told `initial`, and only then given the callback, whose first call (with
//   `initial`) is not counted as a change.
// - A change is applied by `apply`. If it throws core::ParamError the whole set is refused, the
//   error is logged naming the key, the refusal is counted, and the config the server reports
//   back (rqt_reconfigure, dynamic_reconfigure.client) is the set that is still running; a
//   refused value never reaches the controller. dynamic_reconfigure itself clamps each value to
//   the .cfg's [min, max] before the node sees it.
// - Restarts: the server leaves the .cfg's keys under the node's namespace. A restarted node
//   accepts them (paramNames() for its unknown-parameter check), and `initial` overrides them,
//   so a restart starts from the scenario's gains, not from the last runtime change.
// - Threading: the server's service callbacks run on the node handle's callback queue, i.e. in
//   the node's loop thread when the loop drains the global queue (ros_util::drainRos), so
//   `apply` never races the controller.
#pragma once

#include <dynamic_reconfigure/server.h>
#include <ros/ros.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "swarm_teleop/core/common.hpp"

namespace swarm_teleop {
namespace ros_util {

template <class Config>
class GainReconfigure {
 public:
  using Apply = std::function<void(const Config&)>;

  /// The .cfg's parameter names. The server keeps them on the parameter server under the node's
  /// namespace, where a restarted node finds them: its unknown-parameter check must accept them.
  static std::vector<std::string> paramNames() {
    std::vector<std::string> names;
    for (const auto& d : Config::__getParamDescriptions__()) names.push_back(d->name);
    return names;
  }

  GainReconfigure(const ros::NodeHandle& pnh, const Config& initial, Apply apply)
      : server_(pnh), current_(initial), apply_(std::move(apply)), name_(pnh.getNamespace()) {
    server_.updateConfig(initial);
    server_.setCallback([this](Config& c, std::uint32_t) { onChange(c); });
  }

  std::uint64_t applied() const { return applied_; }  ///< accepted changes (initial not counted)
  std::uint64_t refused() const { return refused_; }  ///< sets refused by the node's validation
  const Config& current() const { return current_; }

 private:
  void onChange(Config& c) {
    if (first_) {  // setCallback's immediate call with the initial (already validated) values
      first_ = false;
      return;
    }
    try {
      apply_(c);
      current_ = c;
      ++applied_;
      ROS_INFO("%s: gains changed at runtime (change %llu)", name_.c_str(),
               static_cast<unsigned long long>(applied_));
    } catch (const core::ParamError& e) {
      ++refused_;
      ROS_ERROR("%s: runtime gain change refused, keeping the running gains: %s", name_.c_str(), e.what());
      c = current_;  // the server reports back what is really running
    }
  }

  dynamic_reconfigure::Server<Config> server_;
  Config current_;
  Apply apply_;
  std::string name_;
  bool first_ = true;
  std::uint64_t applied_ = 0;
  std::uint64_t refused_ = 0;
};

}  // namespace ros_util
}  // namespace swarm_teleop
