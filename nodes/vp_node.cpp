// vp_node (per UAV, ns uav<i>, rates.vp_hz = 150 Hz): the VP control layer of Section II-C and
// the UAV side of the teleoperation layer of Section II-D, i.e. what scenario_run.cpp's VP
// block does for one UAV, distributed:
//   eq. (14)     u^t_i = lambda H[q(k)]  from "/master/q" (only while i is in N_t), on the leash
//                of the UAV's tracked position (core/tracking_leash.hpp)
//   eqs. (10)-(12), (10') p_dot_i = u^t_i + u^c_i(neighbours on G) + u^o_i(obstacles)
//                + u^p_i(every VP within the proximity range)
//   eq. (15)     y_i = (x_dot_i, u^o_i)  to the master ("feedback", only while i is in N_s)
// in:  "/uav<j>/<~team_topic>" (VpState, default "vp") of every other UAV j: the team exchange,
//      held in a stack::PeerTable (positions for eq. (11) over G and for (10'); until the first
//      message a VP sits at its start, as in the runner; a silent one where it was last heard),
//      ~team_topic "link/vp" with the link emulator (launch/uav.launch link:=true),
//      "/master/q" (MasterCommand: q(k) mapped to the world + N_t and N_s),
//      "odom" (nav_msgs/Odometry from position_node: x_i for the leash, x_dot_i of y_i).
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
#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/stack/peer_table.hpp"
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
constexpr std::uint64_t kReorderWindow = 1000;  // like links::SeqFilter and stack::PeerTable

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

bool contains(const std::vector<int>& v, st::core::UavId id) { return std::find(v.begin(), v.end(), id.value()) != v.end(); }

}  // namespace

namespace {

/// One UAV's VP node: the VP layer between q(k) from the master, the neighbours' VPs on G, its
/// own odometry, and its outputs (vp, feedback y_i, tf).
class VpNode {
 public:
  VpNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : ctx_(nh, pnh, st::ros_util::RtLoop::kVp, {"team_topic"}),
        N_(ctx_.sc.formation.num_agents),
        nbr_(ctx_.sc.formation.neighbourLists()[ctx_.id.index()]),
        layer_(makeLayer()),
        peers_(st::stack::PeerTableParams{}, ctx_.id.indexInt(), ctx_.sc.formation.nominal_positions_ned_m),
        slot_(static_cast<std::size_t>(N_), -1),
        reach_m_(ctx_.sc.vp.peerReach_m()) {
    const std::string own_ns = "/uav" + st::core::to_string(ctx_.id);
    if (nh.getNamespace() != own_ns)
      ROS_WARN("vp_node uav%d runs in namespace '%s', not '%s': the neighbours and the master "
               "address this VP as %s/vp and %s/feedback", ctx_.id.value(), nh.getNamespace().c_str(), own_ns.c_str(),
               own_ns.c_str(), own_ns.c_str());
    st::core::AgentSets::validateIds("sets.control", ctx_.sc.control_set, N_, true);
    st::core::AgentSets::validateIds("sets.sensing", ctx_.sc.sensing_set, N_, false);
    layer_.setSets(contains(ctx_.sc.control_set, ctx_.id), contains(ctx_.sc.sensing_set, ctx_.id));
    const auto hints = ros::TransportHints().tcpNoDelay();
    for (std::size_t k = 0; k < nbr_.size(); ++k) slot_[static_cast<std::size_t>(nbr_[k].j)] = static_cast<int>(k);
    const std::string team_topic = st::ros_util::optionalStringParam(pnh, "team_topic", "vp");
    for (int j = 0; j < N_; ++j) {  // the team exchange: every other UAV's VP
      const st::core::UavId jid = st::core::UavId::ofIndex(j);
      if (jid == ctx_.id) continue;
      sub_peers_.push_back(nh.subscribe<st::VpState>("/uav" + st::core::to_string(jid) + "/" + team_topic, 4,
                                                     [this, jid](const st::VpState::ConstPtr& m) { onPeer(jid, *m); },
                                                     ros::VoidConstPtr(), hints));
    }
    const boost::function<void(const ros::MessageEvent<st::MasterCommand const>&)> on_q =
        [this](const ros::MessageEvent<st::MasterCommand const>& ev) { onMasterCommand(ev); };
    sub_q_ = nh.subscribe<st::MasterCommand>("/master/q", 4, on_q, ros::VoidConstPtr(), hints);
    sub_odom_ = nh.subscribe<nav_msgs::Odometry>("odom", 2, [this](const nav_msgs::Odometry::ConstPtr& m) { onOdom(*m); },
                                                 ros::VoidConstPtr(), hints);
    pub_vp_ = nh.advertise<st::VpState>("vp", st::ros_util::kRecordedTopicQueue);
    pub_fb_ = nh.advertise<st::HapticFeedback>("feedback", st::ros_util::kRecordedTopicQueue);
  }

  int run() {
    st::ros_util::PeriodicLoop loop({"vp", static_cast<double>(ctx_.sc.rates.vp_hz), ctx_.realtime, ctx_.priority});
    // Lockstep only: the VP loop has no hardware link of its own; it takes the lockstep clock on
    // its UAV's link group (the on-board computer's), like the position and attitude loops.
    std::unique_ptr<st::links::LcmReader> lcm;
    if (st::ros_util::optionalBoolParam(ctx_.pnh, "lockstep", false)) lcm = st::ros_util::openLcm(ctx_.pnh, st::links::Link::kMocap, ctx_.id);
    const auto lockstep = lcm ? st::ros_util::makeLockstepClock(ctx_.pnh, *lcm, ctx_.id, "vp") : nullptr;
    loop.setClock(lockstep.get());
    st::ros_util::LoopDiagnosticsPublisher diag(ctx_.pnh, "uav" + st::core::to_string(ctx_.id));
    diag.add(loop);
    diag.addLatency("hop /master/q->vp receipt", hop_q_rx_);
    diag.addLatency("hop /master/q->vp loop", hop_q_loop_);
    diag.start();
    ROS_INFO("vp_node uav%d: %d Hz, %zu neighbours on G, %d peers (proximity %s, range %.2f m), %zu obstacles, control %s, "
             "sensing %s", ctx_.id.value(), ctx_.sc.rates.vp_hz, nbr_.size(), N_ - 1, ctx_.sc.vp.proximity.enabled ? "on" : "off",
             ctx_.sc.vp.proximity.range_m, ctx_.sc.obstacles.size(), layer_.inControl() ? "yes" : "no",
             layer_.inSensing() ? "yes" : "no");
    t0_ = ros::Time::now();
    loop.run([this](const ros::Time&, const ros::Time& now) { step(now); });
    printSummary();
    return 0;
  }

 private:
  /// The stack's VP layer, built exactly as the runner builds it.
  st::stack::VpLayer makeLayer() const {
    std::vector<st::core::NeighbourSpec> specs;
    std::vector<Vec3> neighbour_start;
    for (const auto& n : nbr_) {
      specs.push_back({n.j, n.desired_m});
      neighbour_start.push_back(ctx_.sc.startPosition_ned_m(st::core::UavId::ofIndex(n.j)));
    }
    st::stack::VpLayerParams lp = st::config::vpLayerParams(ctx_.sc);
    lp.velocity_timeout_s = kOdomTimeout_s;
    return st::stack::VpLayer(lp, ctx_.id.indexInt(), ctx_.sc.startPosition_ned_m(ctx_.id), specs, neighbour_start);
  }
  // Reception time of every callback = the loop iteration that handles it (single thread).
  /// Another UAV's VP (the team exchange): into the peer table, and to eq. (11) if on G.
  void onPeer(st::core::UavId jid, const st::VpState& m) {
    Vec3 p;
    Rejection r = st::adapters::vpPositionFromMsg(m, &p);
    if (r == Rejection::kNone && static_cast<int>(m.id) != jid.value()) r = Rejection::kMalformed;  // wrong sender on the topic
    if (r != Rejection::kNone) {
      peer_msg_health_.count(r);
      return;
    }
    if (peers_.observe(t_loop_, jid.indexInt(), m.seq, p) != Rejection::kNone) return;  // counted by the table
    const int k = slot_[jid.index()];
    if (k >= 0) layer_.observeNeighbour(static_cast<std::size_t>(k), p);
  }
  /// q(k) and the sets from the master. Hop latency master -> VP of the accepted q(k) while odom
  /// is fresh (in flight; bench_flight, docs/benchmarks.md): header stamp (the master loop's
  /// wake) to roscpp's receipt (transport), and to this loop's handling.
  void onMasterCommand(const ros::MessageEvent<st::MasterCommand const>& ev) {
    const st::MasterCommand::ConstPtr m = ev.getConstMessage();
    Vec3 q;
    Rejection r = st::adapters::fromMsg(*m, &q);
    if (r == Rejection::kNone) {
      try {  // the sets travel with q(k): a malformed list rejects the whole message
        st::core::AgentSets::validateIds("sets.control", std::vector<int>(m->control.begin(), m->control.end()), N_, true);
        st::core::AgentSets::validateIds("sets.sensing", std::vector<int>(m->sensing.begin(), m->sensing.end()), N_, false);
      } catch (const st::core::ParamError&) {
        r = Rejection::kMalformed;
      }
    }
    if (r == Rejection::kNone) r = q_seq_.check(m->seq);
    q_health_.count(r);
    if (r != Rejection::kNone) return;
    if (t_loop_ - odom_rx_s_ <= kOdomTimeout_s) {
      hop_q_rx_.record((ev.getReceiptTime() - m->header.stamp).toSec());
      hop_q_loop_.record((ros::Time::now() - m->header.stamp).toSec());
    }
    const bool was_control = layer_.inControl(), was_sensing = layer_.inSensing();
    const bool in_control = std::find(m->control.begin(), m->control.end(), ctx_.id.value()) != m->control.end();
    const bool in_sensing = std::find(m->sensing.begin(), m->sensing.end(), ctx_.id.value()) != m->sensing.end();
    layer_.setSets(in_control, in_sensing);
    if (in_control != was_control || in_sensing != was_sensing)
      ROS_INFO("vp_node uav%d: %s the control set, %s the sensing set", ctx_.id.value(), in_control ? "in" : "not in",
               in_sensing ? "in" : "not in");
    // eq. (14): only members of N_t are teledriven (the runner sends q(k) to N_t only).
    if (layer_.observeMasterCommand(t_loop_, q)) ++q_received_;
  }
  /// The UAV's own velocity x_dot_i (position_node's tracker).
  void onOdom(const nav_msgs::Odometry& m) {
    st::core::UavState s;
    const Rejection r = st::adapters::fromOdometry(m, &s);
    odom_health_.count(r);
    if (r != Rejection::kNone) return;
    layer_.observeUav(t_loop_, s.pos_ned_m, s.vel_ned_mps);
    odom_rx_s_ = t_loop_;
  }
  void step(const ros::Time& now) {
    t_loop_ = st::ros_util::since(now, t0_);
    st::ros_util::drainRos(ctx_.nh);
    // The peers within reach, at their latest known positions (stale ones where last heard).
    const std::vector<st::core::VpPeer>& near = peers_.near(t_loop_, layer_.vp().state().p_ned_m, reach_m_);
    if (peers_.staleSteps() != stale_warned_) {
      stale_warned_ = peers_.staleSteps();
      ROS_WARN_THROTTLE(2.0, "vp_node uav%d: a VP within %.2f m has been silent for more than %.0f ms: held where last heard",
                        ctx_.id.value(), reach_m_, 1e3 * st::stack::PeerTableParams{}.stale_s);
    }
    const st::stack::VpLayerOutput& o = layer_.step(t_loop_, ctx_.sc.obstacles, near.data(), near.size());  // (14), (10)
    const st::core::VpState& s = *o.state;
    pub_vp_.publish(st::adapters::toMsg(s, ctx_.id, ++vp_seq_, now));
    if (o.send_y) pub_fb_.publish(st::adapters::toMsg(o.y, now));
    else if (layer_.inSensing()) ROS_WARN_THROTTLE(2.0, "vp_node uav%d: odom stale, y_i withheld", ctx_.id.value());
    geometry_msgs::TransformStamped tr;
    tr.header.stamp = now;
    tr.header.frame_id = st::adapters::kWorldFrame;
    tr.child_frame_id = vp_frame_;
    const geometry_msgs::Point p = st::adapters::toPointEnu(s.p_ned_m);
    tr.transform.translation.x = p.x;
    tr.transform.translation.y = p.y;
    tr.transform.translation.z = p.z;
    tr.transform.rotation.w = 1.0;  // a VP is a point: identity orientation
    if (tf_tick_++ % tf_div_ == 0) tf_.sendTransform(tr);  // ~30 Hz (node_support.hpp kTfRate_hz)
  }
  /// The summary goes to stderr directly: after ros::shutdown() (SIGINT) rosconsole drops ROS_*
  /// output, and the loop only returns once ROS is shutting down.
  void printSummary() const {
    auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
    std::fprintf(stderr, "[ INFO] vp_node uav%d: stopped after %llu steps; q(k) accepted %llu (rejected: msg %llu, command %llu), "
                 "team VPs rejected %llu (messages %llu), steps with a stale peer within reach %llu, peers never heard %d, "
                 "odom rejected %llu, VP inputs rejected %llu, speed caps %llu, leash %llu steps, "
                 "y_i sent %llu, withheld %llu\n", ctx_.id.value(), u(vp_seq_), u(q_received_), u(q_health_.rejected()),
                 u(layer_.command().health().rejected()), u(peers_.health().rejected()), u(peer_msg_health_.rejected()),
                 u(peers_.staleSteps()), peers_.unheard(), u(odom_health_.rejected()), u(layer_.vp().health().rejected()),
                 u(layer_.vp().speedCapCount()), u(layer_.leashSteps()), u(layer_.ySent()), u(layer_.yWithheld()));
  }

  const st::ros_util::UavNodeContext ctx_;  // first: the configuration, id, priority and parameter check
  const int N_;
  const std::vector<st::core::NeighbourRef> nbr_;
  st::stack::VpLayer layer_;
  st::stack::PeerTable peers_;   // the team exchange: every other VP
  std::vector<int> slot_;        // agent index -> its slot in N_i (-1: not on G)
  const double reach_m_;         // the proximity range + one step at the VP speed cap
  std::uint64_t stale_warned_ = 0;
  SeqCheck q_seq_;
  std::vector<ros::Subscriber> sub_peers_;
  ros::Subscriber sub_q_, sub_odom_;
  ros::Publisher pub_vp_, pub_fb_;
  tf2_ros::TransformBroadcaster tf_;
  ros::Time t0_;
  double t_loop_ = 0.0, odom_rx_s_ = -1e9;
  st::core::InputHealth peer_msg_health_, q_health_, odom_health_;
  st::ros_util::LatencyHistogram hop_q_rx_, hop_q_loop_;
  std::uint64_t q_received_ = 0, vp_seq_ = 0, tf_tick_ = 0;
  const std::string vp_frame_ = st::adapters::uavFrame(ctx_.id, "vp");
  const int tf_div_ = st::ros_util::tfDivider(ctx_.sc.rates.vp_hz);
};

}  // namespace

int swarm_teleop::nodes::vpMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) { return VpNode(nh, pnh).run(); }

