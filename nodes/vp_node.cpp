// vp_node (per UAV, ns uav<i>, rates.vp_hz = 150 Hz): the VP control layer of Section II-C and
// the UAV side of the teleoperation layer of Section II-D, i.e. what scenario_run.cpp's VP
// block does for one UAV, distributed:
//   eq. (14)     u^t_i = lambda H[q(k)]  from "/master/q" (only while i is in N_t)
//   eqs. (10)-(12) p_dot_i = u^t_i + u^c_i(neighbours on G only) + u^o_i(obstacles)
//   eq. (15)     y_i = (x_dot_i, u^o_i)  to the master ("feedback", only while i is in N_s)
// in:  "/uav<j>/vp" (VpState) of the neighbours j in N_i of G (positions for eq. (11); until the
//      first message a neighbour sits at its nominal start position, as in the runner),
//      "/master/q" (MasterCommand: q(k) mapped to the world + N_t and N_s),
//      "odom" (nav_msgs/Odometry from position_node: x_dot_i of y_i).
// out: "vp" (VpState, seq 1, 2, ...) for position_node and the neighbours, "feedback"
//      (HapticFeedback, per-sender seq) = /uav<i>/feedback, tf world -> uav<i>/vp.
// The VP starts at the UAV's initial position (sc.startPosition_ned_m(id), the system configuration). Until the first
// MasterCommand the sets are the scenario's (sets.control / sets.sensing). y_i is withheld
// while odom is stale (0.2 s): a UAV whose velocity is unknown must not feed back a made-up
// x_dot_i; the master's aggregator then excludes it (counted on both sides).
// Every rejected input is counted (InputHealth per stream) and summarised on exit.
#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <tf2_ros/transform_broadcaster.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "swarm_teleop/HapticFeedback.h"
#include "swarm_teleop/MasterCommand.h"
#include "swarm_teleop/VpState.h"
#include "swarm_teleop/adapters/ros_conversions.hpp"
#include "swarm_teleop/core/agent_sets.hpp"
#include "swarm_teleop/core/haptic_feedback.hpp"
#include "swarm_teleop/stack/vp_layer.hpp"
#include "swarm_teleop/ros/loop_diagnostics.hpp"
#include "swarm_teleop/ros/node_support.hpp"
#include "uav_layers.hpp"
#include "swarm_teleop/ros/params.hpp"
#include "swarm_teleop/ros/periodic_loop.hpp"

#include <lcm/lcm-cpp.hpp>

namespace st = swarm_teleop;
using st::core::Rejection;
using st::core::Vec3;

namespace {

constexpr double kOdomTimeout_s = 0.2;
constexpr std::uint64_t kReorderWindow = 1000;  // like links::SeqFilter

// Per-stream sequence check: newer accepted; a duplicate or a bounded step back is a late /
// repeated message (stale); a big step back is a restarted sender (accepted).
struct SeqCheck {
  bool has = false;
  std::uint64_t last = 0;
  Rejection check(std::uint64_t seq) {
    if (has && seq <= last && last - seq <= kReorderWindow) return Rejection::kStale;
    has = true;
    last = seq;
    return Rejection::kNone;
  }
};

bool contains(const std::vector<int>& v, int id) { return std::find(v.begin(), v.end(), id) != v.end(); }

}  // namespace

int swarm_teleop::nodes::vpMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
  const st::config::SystemConfig sc = st::ros_util::loadNodeSystem(pnh);
  const int N = sc.formation.num_agents;
  const int id = st::ros_util::loadUavId(pnh, N);
  const bool realtime = st::ros_util::optionalBoolParam(pnh, "realtime", true);
  const int priority = st::ros_util::loopPriority(pnh, st::ros_util::RtLoop::kVp);  // its loop and LCM thread (priorities.hpp)
  st::ros_util::rejectUnknownParams(pnh, st::ros_util::commonParams({}));
  const std::string own_ns = "/uav" + std::to_string(id);
  if (nh.getNamespace() != own_ns)
    ROS_WARN("vp_node uav%d runs in namespace '%s', not '%s': the neighbours and the master "
             "address this VP as %s/vp and %s/feedback", id, nh.getNamespace().c_str(), own_ns.c_str(),
             own_ns.c_str(), own_ns.c_str());

  // ---- the stack's VP layer, built exactly as the runner builds it (0-based agent index).
  const auto nbr = sc.formation.neighbourLists()[id - 1];
  std::vector<st::core::NeighbourSpec> specs;
  std::vector<Vec3> neighbour_start;
  for (const auto& n : nbr) {
    specs.push_back({n.j, n.desired_m});
    neighbour_start.push_back(sc.startPosition_ned_m(n.j + 1));
  }
  st::stack::VpLayerParams lp = st::config::vpLayerParams(sc);
  lp.velocity_timeout_s = kOdomTimeout_s;
  st::stack::VpLayer layer(lp, id - 1, sc.startPosition_ned_m(id), specs, neighbour_start);
  st::core::AgentSets::validateIds("sets.control", sc.control_set, N, true);
  st::core::AgentSets::validateIds("sets.sensing", sc.sensing_set, N, false);
  layer.setSets(contains(sc.control_set, id), contains(sc.sensing_set, id));

  // Reception time of every callback = the loop iteration that handles it (single thread).
  double t_loop = 0.0;

  // ---- neighbours' VPs (on G only).
  std::vector<SeqCheck> nbr_seq(nbr.size());
  st::core::InputHealth nbr_health;
  std::vector<ros::Subscriber> sub_nbr;
  for (std::size_t k = 0; k < nbr.size(); ++k) {
    const int jid = nbr[k].j + 1;  // 1-based id of neighbour k
    sub_nbr.push_back(nh.subscribe<st::VpState>(
        "/uav" + std::to_string(jid) + "/vp", 4,
        [&, k, jid](const st::VpState::ConstPtr& m) {
          Vec3 p;
          Rejection r = st::adapters::vpPositionFromMsg(*m, &p);
          if (r == Rejection::kNone && static_cast<int>(m->id) != jid) r = Rejection::kMalformed;
          if (r == Rejection::kNone) r = nbr_seq[k].check(m->seq);
          nbr_health.count(r);
          if (r == Rejection::kNone) layer.observeNeighbour(k, p);
        },
        ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay()));
  }

  // ---- q(k) and the sets from the master.
  SeqCheck q_seq;
  st::core::InputHealth q_health;
  std::uint64_t q_received = 0;
  // Hop latency master -> VP of the accepted q(k) while odom is fresh (in flight; bench_flight,
  // docs/benchmarks.md): header stamp (the master loop's wake) to roscpp's receipt
  // (transport), and to this loop's handling.
  st::ros_util::LatencyHistogram hop_q_rx, hop_q_loop;
  double odom_rx_s = -1e9;  // (used below by odom and y_i)
  const boost::function<void(const ros::MessageEvent<st::MasterCommand const>&)> on_q =
      [&](const ros::MessageEvent<st::MasterCommand const>& ev) {
    const st::MasterCommand::ConstPtr m = ev.getConstMessage();
    Vec3 q;
    Rejection r = st::adapters::fromMsg(*m, &q);
    if (r == Rejection::kNone) {
      try {  // the sets travel with q(k): a malformed list rejects the whole message
        st::core::AgentSets::validateIds("sets.control", std::vector<int>(m->control.begin(), m->control.end()), N, true);
        st::core::AgentSets::validateIds("sets.sensing", std::vector<int>(m->sensing.begin(), m->sensing.end()), N, false);
      } catch (const st::core::ParamError&) {
        r = Rejection::kMalformed;
      }
    }
    if (r == Rejection::kNone) r = q_seq.check(m->seq);
    q_health.count(r);
    if (r != Rejection::kNone) return;
    if (t_loop - odom_rx_s <= kOdomTimeout_s) {
      hop_q_rx.record((ev.getReceiptTime() - m->header.stamp).toSec());
      hop_q_loop.record((ros::Time::now() - m->header.stamp).toSec());
    }
    const bool was_control = layer.inControl(), was_sensing = layer.inSensing();
    const bool in_control = std::find(m->control.begin(), m->control.end(), id) != m->control.end();
    const bool in_sensing = std::find(m->sensing.begin(), m->sensing.end(), id) != m->sensing.end();
    layer.setSets(in_control, in_sensing);
    if (in_control != was_control || in_sensing != was_sensing)
      ROS_INFO("vp_node uav%d: %s the control set, %s the sensing set", id, in_control ? "in" : "not in",
               in_sensing ? "in" : "not in");
    // eq. (14): only members of N_t are teledriven (the runner sends q(k) to N_t only).
    if (layer.observeMasterCommand(t_loop, q)) ++q_received;
  };
  ros::Subscriber sub_q =
      nh.subscribe<st::MasterCommand>("/master/q", 4, on_q, ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());

  // ---- own velocity x_dot_i (position_node's tracker).
  st::core::InputHealth odom_health;
  ros::Subscriber sub_odom = nh.subscribe<nav_msgs::Odometry>("odom", 2, [&](const nav_msgs::Odometry::ConstPtr& m) {
    st::core::UavState s;
    const Rejection r = st::adapters::fromOdometry(*m, &s);
    odom_health.count(r);
    if (r != Rejection::kNone) return;
    layer.observeVelocity(t_loop, s.vel_ned_mps);
    odom_rx_s = t_loop;
  }, ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());

  ros::Publisher pub_vp = nh.advertise<st::VpState>("vp", st::ros_util::kRecordedTopicQueue);
  ros::Publisher pub_fb = nh.advertise<st::HapticFeedback>("feedback", st::ros_util::kRecordedTopicQueue);
  tf2_ros::TransformBroadcaster tf;

  st::ros_util::PeriodicLoop loop({"vp", static_cast<double>(sc.rates.vp_hz), realtime, priority});
  // Lockstep only: the VP loop has no hardware link of its own; it takes the lockstep clock on
  // its UAV's link group (the on-board computer's), like the position and attitude loops.
  std::unique_ptr<lcm::LCM> lcm;
  if (st::ros_util::optionalBoolParam(pnh, "lockstep", false)) lcm = st::ros_util::openLcm(pnh, st::links::Link::kMocap, id);
  const auto lockstep = lcm ? st::ros_util::makeLockstepClock(pnh, *lcm, id, "vp") : nullptr;
  loop.setClock(lockstep.get());
  st::ros_util::LoopDiagnosticsPublisher diag(pnh, "uav" + std::to_string(id));
  diag.add(loop);
  diag.addLatency("hop /master/q->vp receipt", hop_q_rx);
  diag.addLatency("hop /master/q->vp loop", hop_q_loop);
  diag.start();
  std::uint64_t vp_seq = 0;
  const std::string vp_frame = st::adapters::uavFrame(id, "vp");
  const int tf_div = st::ros_util::tfDivider(sc.rates.vp_hz);
  std::uint64_t tf_tick = 0;
  ROS_INFO("vp_node uav%d: %d Hz, %zu neighbours on G, %zu obstacles, control %s, sensing %s", id,
           sc.rates.vp_hz, nbr.size(), sc.obstacles.size(), layer.inControl() ? "yes" : "no", layer.inSensing() ? "yes" : "no");
  const ros::Time t0 = ros::Time::now();
  loop.run([&](const ros::Time&, const ros::Time& now) {
    t_loop = st::ros_util::since(now, t0);
    st::ros_util::drainRos(nh);
    const double t = t_loop;
    const st::stack::VpLayerOutput& o = layer.step(t, sc.obstacles);  // eq. (14) through H, eq. (10)
    const st::core::VpState& s = *o.state;
    pub_vp.publish(st::adapters::toMsg(s, id, ++vp_seq, now));
    if (o.send_y) pub_fb.publish(st::adapters::toMsg(o.y, now));
    else if (layer.inSensing()) ROS_WARN_THROTTLE(2.0, "vp_node uav%d: odom stale, y_i withheld", id);
    geometry_msgs::TransformStamped tr;
    tr.header.stamp = now;
    tr.header.frame_id = st::adapters::kWorldFrame;
    tr.child_frame_id = vp_frame;
    const geometry_msgs::Point p = st::adapters::toPointEnu(s.p_ned_m);
    tr.transform.translation.x = p.x;
    tr.transform.translation.y = p.y;
    tr.transform.translation.z = p.z;
    tr.transform.rotation.w = 1.0;  // a VP is a point: identity orientation
    if (tf_tick++ % tf_div == 0) tf.sendTransform(tr);  // ~30 Hz (node_support.hpp kTfRate_hz)
  });
  auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  // The summary goes to stderr directly: after ros::shutdown() (SIGINT) rosconsole drops
  // ROS_* output, and the loop only returns once ROS is shutting down.
  std::fprintf(stderr, "[ INFO] vp_node uav%d: stopped after %llu steps; q(k) accepted %llu (rejected: msg %llu, command %llu), "
           "neighbour VPs rejected %llu, odom rejected %llu, VP inputs rejected %llu, speed caps %llu, "
           "y_i sent %llu, withheld %llu\n", id, u(vp_seq), u(q_received), u(q_health.rejected()),
           u(layer.command().health().rejected()), u(nbr_health.rejected()), u(odom_health.rejected()),
           u(layer.vp().health().rejected()), u(layer.vp().speedCapCount()), u(layer.ySent()), u(layer.yWithheld()));
  return 0;
}

