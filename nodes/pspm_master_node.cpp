// pspm_master_node (one, rates.master_hz = 2.5 kHz): the master side of the teleoperation layer
// of Section II-D, i.e. what scenario_run.cpp's master block does, distributed:
//   LCM "HAPTIC_STATE" (device q, q_dot, human force, applied force; the USB link)
//   /uav<i>/feedback (HapticFeedback y_i, i = 1..N) -> the master side (stack::MasterSide, the
//   runner's own): on each new y(k) of eq. (15), Pspm::update(t_k, q(t_k), y(k)) -> ybar(k), E(k)
//   (PSPM of [10]); every tick Pspm::sample(t, q) and tau of eq. (16) -> LCM "HAPTIC_FORCE"
// and for the UAVs and the recording, at rates.vp_hz (150 Hz):
//   /master/q      (MasterCommand: q(k) with seq, plus N_t and N_s). The device frame is
//                  x North, y East, z Down, so q_ned = q_device (as in the runner); the adapter
//                  converts to ENU.
//   /master/state  (MasterState: q, q_dot, tau, f_human, y, ybar, E, int f^T q_dot, PSPM counts)
// Services while flying (handled between loop iterations, same thread: no locking):
//   /master/set_agent_sets    (SetAgentSets: both sets validated first, then applied atomically)
//   /master/set_feedback_mode (SetFeedbackMode: mode string of parseFeedbackMode, leader id)
// Safety: without a fresh haptic state (0.05 s) the command is zero force (counted) and q(k) = 0
// is sent (u^t_i then decays to zero through H on the VPs): a dead device link must not keep
// teledriving the swarm with a frozen q, while N_t / N_s changes still reach the VPs. The same
// q(k) = 0 goes out while the operator's hand is off the device (the state's hand_on, the
// deadman input; core/operator_presence.hpp), and the device is damped to rest. PSPM starts
// (reset at the device's q) with the first accepted haptic state.
// Energy in: int f^T q_dot dt, summed as f(k)^T (q(k) - q(k-1)) over consecutive accepted haptic
// states (the device model holds f over a step, so this is the exact work of f per step); a
// gap in the state's seq (lost datagrams) is bridged with the newer f and counted.
// Time base: t = (ros::Time::now() - t0).toSec(), t0 taken just before the loop starts.
#include <ros/ros.h>

#include <lcm/lcm-cpp.hpp>

#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "swarm_teleop/HapticFeedback.h"
#include "swarm_teleop/MasterCommand.h"
#include "swarm_teleop/MasterState.h"
#include "swarm_teleop/SetAgentSets.h"
#include "swarm_teleop/SetFeedbackMode.h"
#include "swarm_teleop/adapters/ros_conversions.hpp"
#include "swarm_teleop/core/haptic_feedback.hpp"
#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/stack/master_side.hpp"
#include "swarm_teleop/ros/loop_diagnostics.hpp"
#include "swarm_teleop/ros/node_support.hpp"
#include "swarm_teleop/ros/params.hpp"
#include "swarm_teleop/ros/periodic_loop.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/links/lcm_link.hpp"
#include "swarm_teleop_lcm/haptic_state_t.hpp"

namespace st = swarm_teleop;
namespace ll = swarm_teleop::links;
using st::core::Rejection;
using st::core::Vec3;

namespace {

constexpr double kHapticTimeout_s = 0.05;

std::string joinIds(const std::vector<int>& v) {
  std::string s = "[";
  for (std::size_t k = 0; k < v.size(); ++k) s += (k ? "," : "") + std::to_string(v[k]);
  return s + "]";
}

/// The master node: its parameters, its I/O (LCM device link, y_i topics, services, outputs)
/// and its step at rates.master_hz. One thread: callbacks run inside step() (drained there).
class MasterNode {
 public:
  MasterNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : pnh_(pnh),
        sc_(st::ros_util::loadNodeSystem(pnh)),
        realtime_(st::ros_util::optionalBoolParam(pnh, "realtime", true)),
        priority_(st::ros_util::loopPriority(pnh, st::ros_util::RtLoop::kMaster)),
        N_(sc_.formation.num_agents),
        mh_(nh, "/master"),  // the master's topics and services, wherever the node runs (nh's queue)
        master_(sc_.pspm, sc_.feedback, sc_.control_set, sc_.sensing_set, sc_.presence) {
    st::ros_util::rejectUnknownParams(pnh, st::ros_util::commonParams({}));
    lcm_ = st::ros_util::openLcm(pnh, ll::Link::kHapticState, st::core::UavId());  // read by the loop thread itself
    lcm_tx_ = st::ros_util::openLcmTx(pnh, ll::Port::kDeviceUp, st::core::UavId());  // HAPTIC_FORCE (write only)
    on_haptic_state_ = [this](const lcm::ReceiveBuffer* rb) { onHapticState(rb); };
    st::ros_util::subscribeLcm(*lcm_, ll::channelName(ll::Link::kHapticState), &on_haptic_state_);
    for (const st::core::UavId id : st::core::teamIds(N_)) {
      const boost::function<void(const ros::MessageEvent<st::HapticFeedback const>&)> cb =
          [this, id](const ros::MessageEvent<st::HapticFeedback const>& ev) { onFeedback(id, ev); };
      sub_fb_.push_back(mh_.subscribe<st::HapticFeedback>("/uav" + st::core::to_string(id) + "/feedback", 8, cb,
                                                          ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay()));
    }
    srv_sets_ = mh_.advertiseService("set_agent_sets", &MasterNode::onSetAgentSets, this);
    srv_mode_ = mh_.advertiseService("set_feedback_mode", &MasterNode::onSetFeedbackMode, this);
    pub_q_ = mh_.advertise<st::MasterCommand>("q", st::ros_util::kRecordedTopicQueue);
    pub_state_ = mh_.advertise<st::MasterState>("state", st::ros_util::kRecordedTopicQueue);
  }

  int run() {
    st::ros_util::PeriodicLoop loop({"pspm_master", static_cast<double>(sc_.rates.master_hz), realtime_, priority_});
    const auto lockstep = st::ros_util::makeLockstepClock(pnh_, *lcm_, st::core::UavId(), "pspm_master");  // after HAPTIC_FORCE
    loop.setClock(lockstep.get());
    st::ros_util::LoopDiagnosticsPublisher diag(pnh_, "master");
    diag.add(loop);
    // Wake latency (now - deadline) while the device state is fresh, i.e. while sim_node runs:
    // the flight's whole-run percentiles, beside cyclictest (bench_flight).
    diag.addLatency("wake latency in flight", wake_flight_);
    diag.addLatency("hop feedback->master receipt", hop_fb_rx_);
    diag.addLatency("hop feedback->master loop", hop_fb_loop_);
    diag.start();
    ROS_INFO("pspm_master: %d Hz, %d UAVs, LCM %s -> %s, /master/q and /master/state at %d Hz", sc_.rates.master_hz, N_,
             ll::channelName(ll::Link::kHapticState).c_str(), ll::channelName(ll::Link::kHapticForce).c_str(),
             sc_.rates.vp_hz);
    t0_ = ros::Time::now();
    loop.run([this](const ros::Time& deadline, const ros::Time& now) { step(deadline, now); });
    printSummary();
    return 0;
  }

 private:
  /// The device's state (LCM): the newest in an Inbox; the energy input integrated per state.
  void onHapticState(const lcm::ReceiveBuffer* rb) {
    swarm_teleop_lcm::haptic_state_t m;
    ll::HapticDeviceState s;
    if (!ll::decodeLcm(rb->data, rb->data_size, &m)) return haptic_in_.countMalformed();
    const Rejection r = ll::fromLcm(m, haptic_limits_, &s);
    if (haptic_in_.offer(r, static_cast<std::uint64_t>(m.seq), s, t_loop_) != Rejection::kNone) return;
    if (have_prev_state_ && s.seq > prev_state_.seq) {  // not after a sender restart
      if (s.seq != prev_state_.seq + 1) ++haptic_gaps_;
      energy_in_J_ += s.human_force_N.dot(s.q_m - prev_state_.q_m);
    }
    prev_state_ = s;
    have_prev_state_ = true;
  }
  /// y_i of UAV i (the aggregator filters N_s, duplicates, order and staleness). Hop latency
  /// VP -> master of the accepted y_i (bench_flight, docs/benchmarks.md): header stamp (the VP
  /// loop's wake) to roscpp's receipt (transport), and to this loop's handling.
  void onFeedback(st::core::UavId id, const ros::MessageEvent<st::HapticFeedback const>& ev) {
    const st::HapticFeedback::ConstPtr m = ev.getConstMessage();
    st::core::HapticFeedbackSample y;
    Rejection r = st::adapters::fromMsg(*m, N_, &y);
    if (r == Rejection::kNone && y.id != id) r = Rejection::kMalformed;  // wrong sender on the topic
    fb_health_.count(r);
    if (r != Rejection::kNone) return;
    hop_fb_rx_.record((ev.getReceiptTime() - m->header.stamp).toSec());
    hop_fb_loop_.record((ros::Time::now() - m->header.stamp).toSec());
    master_.receive(t_loop_, y);
  }
  /// Runtime change of N_t / N_s: both validated first, then applied together or not at all.
  bool onSetAgentSets(st::SetAgentSets::Request& rq, st::SetAgentSets::Response& rs) {
    const std::vector<int> c(rq.control.begin(), rq.control.end()), s(rq.sensing.begin(), rq.sensing.end());
    try {
      master_.setSets(c, s);
      rs.ok = true;
      rs.message = "control " + joinIds(master_.sets().control()) + ", sensing " + joinIds(master_.sets().sensing());
      ROS_INFO("pspm_master: sets changed: %s", rs.message.c_str());
    } catch (const st::core::ParamError& e) {
      rs.ok = false;
      rs.message = e.what();
    }
    return true;
  }
  /// Runtime change of the feedback form of eq. (15).
  bool onSetFeedbackMode(st::SetFeedbackMode::Request& rq, st::SetFeedbackMode::Response& rs) {
    try {
      const st::core::FeedbackMode mode = st::core::parseFeedbackMode(rq.mode);
      master_.setFeedbackMode(mode, st::core::UavId(rq.leader));
      rs.ok = true;
      rs.message = std::string("feedback ") + st::core::toString(mode) +
                   (mode == st::core::FeedbackMode::kLeader ? ", leader " + std::to_string(rq.leader) : "");
      ROS_INFO("pspm_master: %s", rs.message.c_str());
    } catch (const st::core::ParamError& e) {
      rs.ok = false;
      rs.message = e.what();
    }
    return true;
  }

  /// One master tick: inputs, eq. (16), HAPTIC_FORCE; q(k) and the state at rates.vp_hz.
  void step(const ros::Time& deadline, const ros::Time& now) {
    t_loop_ = st::ros_util::since(now, t0_);
    const double t = t_loop_;
    if (st::ros_util::drainLcm(*lcm_) < 0) ROS_ERROR_THROTTLE(1.0, "pspm_master: LCM receive error");
    st::ros_util::drainRos(mh_);
    const bool fresh = haptic_in_.fresh(t, kHapticTimeout_s);
    if (fresh) wake_flight_.record((now - deadline).toSec());
    if (haptic_in_.has()) {
      q_ = haptic_in_.value().q_m;
      qdot_ = haptic_in_.value().qdot_mps;
      if (!master_.started()) master_.start(t, q_);
      master_.observePresence(t, haptic_in_.value().hand_on);  // the deadman input
    }
    // The runner's order (stack::MasterSide): new y(k) -> PSPM update, then sample, then eq. (16).
    const Vec3 tau = master_.step(t, q_, qdot_);
    if (fresh) {
      tau_ = tau;
    } else {
      tau_.setZero();  // no (fresh) device state: nothing to control, command no force
      ++stale_ticks_;
      ROS_WARN_THROTTLE(2.0, "pspm_master: haptic state %s: zero force", haptic_in_.has() ? "stale" : "not received yet");
    }
    ll::HapticForceCommand cmd;
    cmd.stamp_s = t;
    cmd.force_N = tau_;
    cmd.seq = ++force_seq_;
    const auto out = ll::toLcm(cmd);
    lcm_tx_->publish(ll::channelName(ll::Link::kHapticForce), &out);
    const long long out_index = static_cast<long long>(t * sc_.rates.vp_hz);  // 150 Hz on the time grid
    if (out_index <= last_out_index_) return;
    last_out_index_ = out_index;
    publishOutputs(now, fresh);
  }
  /// /master/q (q(k) and the sets) and /master/state.
  void publishOutputs(const ros::Time& now, bool fresh) {
    // q_ned = q_device. Without a fresh device state q(k) = 0 is sent: u^t decays to zero through
    // H on the VPs, and the sets (which travel with q(k)) still reach them.
    st::MasterCommand mc = st::adapters::toMasterMsg(fresh ? master_.command_m(t_loop_, q_) : Vec3::Zero(), ++q_seq_, now);
    mc.control.assign(master_.sets().control().begin(), master_.sets().control().end());
    mc.sensing.assign(master_.sets().sensing().begin(), master_.sets().sensing().end());
    pub_q_.publish(mc);
    st::MasterState ms;
    ms.header.stamp = now;
    ms.header.frame_id = st::adapters::kWorldFrame;
    ms.q = st::adapters::toVector3Enu(q_);
    ms.q_dot = st::adapters::toVector3Enu(qdot_);
    ms.tau = st::adapters::toVector3Enu(tau_);
    ms.f_human = st::adapters::toVector3Enu(haptic_in_.has() ? haptic_in_.value().human_force_N : Vec3::Zero());
    const st::core::Pspm& pspm = master_.pspm();
    ms.y = st::adapters::toVector3Enu(master_.lastY_m());
    ms.ybar = st::adapters::toVector3Enu(pspm.ybar_m());
    ms.energy_J = pspm.E_J();
    ms.energy_in_J = energy_in_J_;
    ms.passthrough = pspm.passThroughCount();
    ms.modulated = pspm.modulatedCount();
    pub_state_.publish(ms);
  }
  /// The summary goes to stderr directly: after ros::shutdown() (SIGINT) rosconsole drops
  /// ROS_* output, and the loop only returns once ROS is shutting down.
  void printSummary() const {
    auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
    const st::core::Pspm& pspm = master_.pspm();
    const st::core::HapticFeedbackAggregator& fb = master_.feedback();
    std::fprintf(stderr, "[ INFO] pspm_master: stopped after %llu ticks; zero-force (stale device) ticks %llu, haptic states rejected "
                 "%llu (gaps %llu), y_i rejected %llu (aggregator: rejected %llu, duplicates %llu, out of order %llu), "
                 "PSPM pass %llu / modulated %llu / rejected %llu, E = %.4f J, energy in %.4f J\n",
                 u(force_seq_), u(stale_ticks_), u(haptic_in_.health().rejected()), u(haptic_gaps_), u(fb_health_.rejected()),
                 u(fb.health().rejected()), u(fb.duplicates()), u(fb.outOfOrder()),
                 u(pspm.passThroughCount()), u(pspm.modulatedCount()), u(pspm.health().rejected()), pspm.E_J(),
                 energy_in_J_);
  }

  // ---- parameters and core objects
  ros::NodeHandle pnh_;
  const st::config::SystemConfig sc_;
  const bool realtime_;
  const int priority_;
  const int N_;
  ros::NodeHandle mh_;
  st::stack::MasterSide master_;  // the sets, eq. (15), PSPM and eq. (16)
  // ---- I/O
  std::unique_ptr<ll::LcmReader> lcm_;
  std::unique_ptr<lcm::LCM> lcm_tx_;
  st::ros_util::LcmHandler on_haptic_state_;
  std::vector<ros::Subscriber> sub_fb_;
  ros::ServiceServer srv_sets_, srv_mode_;
  ros::Publisher pub_q_, pub_state_;
  // ---- inputs (reception time of every callback = the loop iteration that handles it)
  ros::Time t0_;
  double t_loop_ = 0.0;
  ll::Inbox<ll::HapticDeviceState> haptic_in_;
  const ll::HapticStateLimits haptic_limits_{};
  bool have_prev_state_ = false;
  ll::HapticDeviceState prev_state_;
  st::core::InputHealth fb_health_;
  // ---- state and figures
  Vec3 q_ = Vec3::Zero(), qdot_ = Vec3::Zero(), tau_ = Vec3::Zero();
  double energy_in_J_ = 0.0;
  std::uint64_t haptic_gaps_ = 0, force_seq_ = 0, q_seq_ = 0, stale_ticks_ = 0;
  long long last_out_index_ = -1;
  st::ros_util::LatencyHistogram wake_flight_, hop_fb_rx_, hop_fb_loop_;
};

int masterMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) { return MasterNode(nh, pnh).run(); }

}  // namespace

int main(int argc, char** argv) { return st::ros_util::runNode("pspm_master_node", masterMain, argc, argv); }
