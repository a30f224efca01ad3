// setpoint_fault_relay_node (test tool, like link_emulator_node): the faults of one UAV's
// setpoint stream in the ROS flight. It sits between that UAV's position node and its Safe
// Module and applies wire::SetpointFaults, the code the scenario runner applies its scenario
// faults of the same kinds with (sim::StackFaults), so that a fault means the same in both:
//
//   "/uav<i>/setpoint_raw" (position_node, remapped) -> faults -> "/uav<i>/setpoint" (safe_module)
//
// launch/uav.launch starts it for the UAVs listed in sim_flight.launch's setpoint_fault_uavs
// and remaps that UAV's position node; every other UAV is untouched.
//
// Parameters (private):
//   ~faults  list of {kind, at_s, duration_s (default: to the end), magnitude}, kind one of
//            position_silent, nan_setpoint, setpoint_rate, setpoint_stall, setpoint_tilt, with
//            the ranges of the scenario key `faults` (docs/scenarios.md "Faults"); an unknown
//            kind or key, a wrong type or a value out of range stops the node naming it.
//   ~id and the other common ones (node_support.hpp).
// Time: ROS time when each setpoint arrives (simulated on /clock in lockstep and with
// sim_time). It is not a lockstep participant: it forwards in its callback, so the hop adds
// the transport's latency (well under one 8.3 ms setpoint period) and no other delay.
// What passes is stamped with the time it passes (held-back setpoints arrive late, and say so).
// A setpoint that does not convert (NaN, out of range) is passed on unchanged, so that the Safe
// Module counts and rejects it as it would without the relay. On exit it prints its counts.
#include <ros/callback_queue.h>
#include <ros/ros.h>

#include <cstdio>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "swarm_teleop/AttitudeSetpoint.h"
#include "swarm_teleop/adapters/ros_conversions.hpp"
#include "swarm_teleop/wire/setpoint_faults.hpp"
#include "swarm_teleop/ros/node_support.hpp"
#include "swarm_teleop/ros/params.hpp"

namespace st = swarm_teleop;
namespace wire = swarm_teleop::wire;
using st::wire::SetpointFault;

namespace {

double number(XmlRpc::XmlRpcValue& v, const std::string& key) {
  if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble) return static_cast<double>(v);
  if (v.getType() == XmlRpc::XmlRpcValue::TypeInt) return static_cast<int>(v);
  throw st::ros_util::ParamLoadError(key + ": expected a number");
}

/// ~faults, validated; throws ParamLoadError / core::ParamError naming the entry and the key.
std::vector<SetpointFault> loadFaults(const ros::NodeHandle& pnh) {
  std::vector<SetpointFault> out;
  const std::string base = pnh.resolveName("faults");
  XmlRpc::XmlRpcValue list;
  if (!pnh.getParam("faults", list)) return out;
  if (list.getType() != XmlRpc::XmlRpcValue::TypeArray)
    throw st::ros_util::ParamLoadError(base + ": expected a list of {kind, at_s, duration_s, magnitude}");
  for (int k = 0; k < list.size(); ++k) {
    const std::string key = base + "[" + std::to_string(k) + "]";
    XmlRpc::XmlRpcValue& e = list[k];
    if (e.getType() != XmlRpc::XmlRpcValue::TypeStruct)
      throw st::ros_util::ParamLoadError(key + ": expected {kind, at_s, duration_s, magnitude}");
    SetpointFault f;
    bool have_kind = false, have_at = false;
    for (auto& kv : e) {
      const std::string name = kv.first;
      if (name == "kind") {
        if (kv.second.getType() != XmlRpc::XmlRpcValue::TypeString)
          throw st::ros_util::ParamLoadError(key + ".kind: expected a string");
        const std::string kind = static_cast<std::string>(kv.second);
        if (!st::wire::parseSetpointFaultKind(kind, &f.kind))
          throw st::ros_util::ParamLoadError(key + ".kind: unknown kind '" + kind +
                                             "' (position_silent, nan_setpoint, setpoint_rate, setpoint_stall, setpoint_tilt)");
        have_kind = true;
      } else if (name == "at_s") {
        f.at_s = number(kv.second, key + ".at_s");
        have_at = true;
      } else if (name == "duration_s") {
        f.duration_s = number(kv.second, key + ".duration_s");
      } else if (name == "magnitude") {
        f.magnitude = number(kv.second, key + ".magnitude");
      } else {
        throw st::ros_util::ParamLoadError(key + "." + name + ": unknown key (kind, at_s, duration_s, magnitude)");
      }
    }
    if (!have_kind || !have_at) throw st::ros_util::ParamLoadError(key + ": kind and at_s are required");
    f.validate(key);
    out.push_back(f);
  }
  return out;
}

int relayMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
  const st::config::SystemConfig sc = st::ros_util::loadNodeSystem(pnh);
  const int id = st::ros_util::loadUavId(pnh, sc.formation.num_agents).value();  // for the messages
  std::vector<SetpointFault> list = loadFaults(pnh);
  st::ros_util::rejectUnknownParams(pnh, st::ros_util::commonParams({"faults"}));
  for (const SetpointFault& f : list)
    ROS_INFO("setpoint_fault_relay uav%d: %s from %.3f s for %.3f s, magnitude %g", id, st::wire::toString(f.kind), f.at_s,
             f.duration_s, f.magnitude);
  st::wire::SetpointFaults faults(std::move(list));

  struct Counts {
    unsigned long long received = 0, passed = 0, withheld = 0, invalid = 0, unconverted = 0;
  } n;
  std::vector<st::core::AttitudeSetpoint> arriving;
  ros::Publisher pub = nh.advertise<st::AttitudeSetpoint>("setpoint", st::ros_util::kRecordedTopicQueue);
  ros::Subscriber sub = nh.subscribe<st::AttitudeSetpoint>(
      "setpoint_raw", 16,
      [&](const st::AttitudeSetpoint::ConstPtr& m) {
        ++n.received;
        st::core::AttitudeSetpoint sp;
        bool enabled = false;
        if (st::adapters::fromMsg(*m, &sp, &enabled) != st::core::Rejection::kNone) {
          ++n.unconverted;
          pub.publish(*m);  // the Safe Module counts and rejects it, as without the relay
          return;
        }
        const ros::Time now = ros::Time::now();
        using Fate = st::wire::SetpointFaults::Fate;
        switch (faults.route(now.toSec(), sp, &arriving)) {
          case Fate::kWithheld: ++n.withheld; return;
          case Fate::kInvalid: {
            ++n.invalid;
            st::AttitudeSetpoint bad = *m;
            bad.thrust_N = std::numeric_limits<double>::quiet_NaN();
            pub.publish(bad);
            return;
          }
          case Fate::kDelivered:
            for (const st::core::AttitudeSetpoint& a : arriving) {
              pub.publish(st::adapters::toMsg(a, enabled, now));
              ++n.passed;
            }
            return;
        }
      },
      ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());

  auto* queue = dynamic_cast<ros::CallbackQueue*>(nh.getCallbackQueue());
  if (queue == nullptr) queue = ros::getGlobalCallbackQueue();
  while (ros::ok()) queue->callAvailable(ros::WallDuration(0.05));
  std::fprintf(stderr,
               "setpoint_fault_relay uav%d: received %llu, passed %llu, withheld %llu, turned NaN %llu, passed "
               "unconverted %llu\n",
               id, n.received, n.passed, n.withheld, n.invalid, n.unconverted);
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return st::ros_util::runNode("setpoint_fault_relay", relayMain, argc, argv); }
