// record_gate_node (lockstep, with a recorder or a monitor): holds the lockstep flight at its
// start until the recorder records every topic of the flight and the monitor watches it, so
// that a bag, and the monitor's figures, start with the flight.
//
// In lockstep sim_node starts as soon as its participants have registered, which takes well
// under a second, while rosbag record with a topic regex subscribes to topics only as it
// discovers them (and a subscription needs its own TCPROS handshake): the first seconds of the
// flight were missing from the bag. And with /use_sim_time the recorder subscribes to nothing
// before ROS time is valid, i.e. non-zero: after the flight's first /clock past 0. So this node
// is one more lockstep participant (sim_flight.launch counts it), due at 0 and again just after:
// it holds the flight at the first physics step after 0 (1 ms, when /clock is valid) and polls
// the ROS master's system state (every 0.1 s wall) until
// the recorder node (~recorder, default "/record", or an anonymous "/record_<...>") subscribes to every topic of ~topics and to
// /uav<i>/<suffix> for every i in 1..~num_uavs and suffix in ~uav_topics, and has been so for
// ~settle_s, and the monitor node ~monitor (if not empty) subscribes to /master/state and either
// ~monitor_tracking (if not empty: the tracking probe's topic, /viz/tracking) or /uav<i>/vp and
// /uav<i>/odom (flight_monitor.py's tracking and energy figures), and the probe's node ~probe (if
// not empty, /viz) to /uav<i>/vp and /uav<i>/odom (0.5 s
// wall: for the publishers' side of the connections); meanwhile it keeps itself alive in the
// lockstep (a HELLO every 0.5 s: it is due and must not be dropped as overdue). Then it acks
// with a next deadline at the end of time, so it never holds the flight again. After
// ~timeout_s (default 60 s wall) without the recorder it lets the flight go on, with an error.
//
// Private parameters (unknown ones are refused): ~recorder ("" = none), ~monitor ("" = none),
// ~monitor_tracking ("" = none), ~probe ("" = none),
// ~topics (list of names), ~num_uavs
// (int, [0, 10000]), ~uav_topics (list of suffixes), ~settle_s, ~timeout_s, ~lcm_url, and
// the common ones (node_support.hpp). Needs ~lockstep true (else it only logs and exits 0).
#include <ros/master.h>
#include <ros/ros.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <limits>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "swarm_teleop/ros/node_support.hpp"
#include "swarm_teleop/ros/params.hpp"

namespace st = swarm_teleop;

namespace {

// What the observers miss, as "node topic" lines; *error set when the master cannot be asked.
// rosbag record names itself anonymously (/record_<pid>_<time>) even when launched as /record:
// a node matches its name or that name followed by "_".
std::vector<std::string> missingTopics(const std::vector<std::pair<std::string, std::vector<std::string>>>& wanted,
                                       std::string* error) {
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ros::this_node::getName();
  if (!ros::master::execute("getSystemState", args, result, payload, false) || payload.getType() != XmlRpc::XmlRpcValue::TypeArray ||
      payload.size() < 2) {
    *error = "getSystemState failed";
    return {"(the ROS master)"};
  }
  std::set<std::pair<std::string, std::string>> subscribed;  // (observer, topic)
  for (int k = 0; k < payload[1].size(); ++k) {
    XmlRpc::XmlRpcValue& entry = payload[1][k];
    for (int j = 0; j < entry[1].size(); ++j) {
      const std::string node = static_cast<std::string>(entry[1][j]);
      for (const auto& w : wanted) {
        if (node == w.first || node.rfind(w.first + "_", 0) == 0) subscribed.insert({w.first, static_cast<std::string>(entry[0])});
      }
    }
  }
  std::vector<std::string> missing;
  for (const auto& w : wanted) {
    for (const std::string& t : w.second) {
      if (!subscribed.count({w.first, t})) missing.push_back(w.first + " " + t);
    }
  }
  error->clear();
  return missing;
}

/// Who must subscribe to what before the flight may go on (from the private parameters).
struct Wanted {
  std::vector<std::pair<std::string, std::vector<std::string>>> topics;  ///< node -> its topics
  std::string who;  ///< "NODE and NODE", for the log
};

Wanted readWanted(ros::NodeHandle& pnh) {
  // Node names; empty (or absent) = no such observer.
  auto nodeName = [&pnh](const std::string& key) {
    std::string v;
    if (pnh.hasParam(key) && !pnh.getParam(key, v))
      throw st::ros_util::ParamLoadError(pnh.resolveName(key) + ": expected a node name (a string, may be empty)");
    if (!v.empty() && v.front() != '/')
      throw st::ros_util::ParamLoadError(pnh.resolveName(key) + " = '" + v + "': expected a global node name (/name)");
    return v;
  };
  const std::string recorder = nodeName("recorder");
  const std::string monitor = nodeName("monitor");
  const std::string probe = nodeName("probe");
  std::string monitor_tracking;
  if (pnh.hasParam("monitor_tracking") && !pnh.getParam("monitor_tracking", monitor_tracking))
    throw st::ros_util::ParamLoadError(pnh.resolveName("monitor_tracking") + ": expected a topic name (a string, may be empty)");
  if (recorder.empty() && monitor.empty()) {
    ROS_INFO("record_gate: neither ~recorder nor ~monitor: nothing to wait for");
  }
  std::vector<std::string> topics;
  if (pnh.hasParam("topics") && !pnh.getParam("topics", topics))
    throw st::ros_util::ParamLoadError(pnh.resolveName("topics") + ": expected a list of topic names");
  const int num_uavs = st::ros_util::optionalIntParam(pnh, "num_uavs", 0, 0, 10000);
  std::vector<std::string> suffixes;
  if (pnh.hasParam("uav_topics") && !pnh.getParam("uav_topics", suffixes))
    throw st::ros_util::ParamLoadError(pnh.resolveName("uav_topics") + ": expected a list of topic suffixes");
  Wanted w;
  if (!recorder.empty()) {
    for (int i = 1; i <= num_uavs; ++i) {
      for (const std::string& sfx : suffixes) topics.push_back("/uav" + std::to_string(i) + "/" + sfx);
    }
    w.topics.emplace_back(recorder, topics);
  }
  std::vector<std::string> streams;  // what the tracking is paired from
  for (int i = 1; i <= num_uavs; ++i) {
    for (const char* sfx : {"vp", "odom"}) streams.push_back("/uav" + std::to_string(i) + "/" + sfx);
  }
  if (!monitor.empty()) {
    std::vector<std::string> mt{"/master/state"};
    if (monitor_tracking.empty()) {
      mt.insert(mt.end(), streams.begin(), streams.end());
    } else {
      mt.push_back(monitor_tracking);
    }
    w.topics.emplace_back(monitor, mt);
  }
  if (!probe.empty()) w.topics.emplace_back(probe, streams);
  for (const auto& t : w.topics) w.who += (w.who.empty() ? "" : " and ") + t.first;
  return w;
}

/// Holds simulated time at t = 0 until every wanted node subscribes to its topics (settled for
/// settle_s), or timeout_s (wall) passes; keeps the lockstep participation alive meanwhile.
/// Returns false when the node was shut down.
template <typename Clock>
bool holdUntilSubscribed(const Wanted& w, Clock& clock, double settle_s, double timeout_s) {
  const double t0 = ros::WallTime::now().toSec();
  double ok_since = -1.0, last_log = t0, last_alive = t0;
  std::vector<std::string> missing;
  std::string error;
  while (ros::ok()) {
    const double now = ros::WallTime::now().toSec();
    missing = missingTopics(w.topics, &error);
    if (missing.empty() && error.empty()) {
      if (ok_since < 0) ok_since = now;
      if (now - ok_since >= settle_s) break;
    } else {
      ok_since = -1.0;
    }
    if (now - t0 > timeout_s) {
      ROS_ERROR("record_gate: after %.0f s %s still miss %zu topic(s) (first: %s)%s; the flight goes on "
                "anyway", timeout_s, w.who.c_str(), missing.size(), missing.empty() ? "-" : missing.front().c_str(),
                error.empty() ? "" : (" (" + error + ")").c_str());
      break;
    }
    if (now - last_log > 5.0) {
      ROS_INFO("record_gate: holding the flight at t = %.3f s for %s: %zu topic(s) to go, e.g. %s",
               1e-9 * static_cast<double>(clock.now_ns()), w.who.c_str(), missing.size(),
               missing.empty() ? "-" : missing.front().c_str());
      last_log = now;
    }
    if (now - last_alive > 0.5) {
      clock.keepAlive();
      last_alive = now;
    }
    ros::WallDuration(0.1).sleep();
  }
  if (!ros::ok()) return false;
  ROS_INFO("record_gate: %s on every topic after %.1f s: the flight goes on", w.who.c_str(),
           ros::WallTime::now().toSec() - t0);
  return true;
}

int gateMain(ros::NodeHandle&, ros::NodeHandle& pnh) {
  const Wanted wanted = readWanted(pnh);
  const double settle_s = st::ros_util::optionalParam(pnh, "settle_s", 0.5, 0.0, 10.0);
  const double timeout_s = st::ros_util::optionalParam(pnh, "timeout_s", 60.0, 1.0, 3600.0);
  st::ros_util::rejectUnknownParams(
      pnh, st::ros_util::commonParams({"recorder", "monitor", "monitor_tracking", "probe", "topics", "num_uavs",
                                       "uav_topics", "settle_s", "timeout_s"}));
  if (!st::ros_util::optionalBoolParam(pnh, "lockstep", false)) {
    ROS_INFO("record_gate: ~lockstep is false: nothing to hold");
    return 0;
  }
  // UAV 1's link group, like the link emulator: this participant has none of its own.
  auto lcm = st::ros_util::openLcm(pnh, st::links::Link::kMocap, st::core::UavId(1));
  const auto clock = st::ros_util::makeLockstepClock(pnh, *lcm, st::core::UavId(1), "record_gate");

  // Registered at t = 0, due again at the first event after it (the flight's first valid /clock).
  if (!clock->waitUntil(0, [] { return !ros::ok(); })) return 0;
  clock->reportDone(1);
  if (!clock->waitUntil(1, [] { return !ros::ok(); })) return 0;
  if (!holdUntilSubscribed(wanted, *clock, settle_s, timeout_s)) return 0;
  clock->reportDone(std::numeric_limits<std::int64_t>::max());
  while (ros::ok()) ros::WallDuration(0.1).sleep();
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return st::ros_util::runNode("record_gate", gateMain, argc, argv); }
