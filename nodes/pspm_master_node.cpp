// pspm_master_node (one, rates.master_hz = 2.5 kHz): the master side of the teleoperation layer
// of Section II-D, i.e. what scenario_run.cpp's master block does, distributed:
//   LCM "HAPTIC_STATE" (device q, q_dot, human force, applied force; the USB link)
//   /uav<i>/feedback (HapticFeedback y_i, i = 1..N) -> HapticFeedbackAggregator, eq. (15)
//   on each new y(k): Pspm::update(t_k, q(t_k), y(k)) -> ybar(k), E(k)   (PSPM of [10])
//   every tick: Pspm::sample(t, q); tau = Pspm::force_N(q, q_dot), eq. (16) -> LCM "HAPTIC_FORCE"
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
// teledriving the swarm with a frozen q, while N_t / N_s changes still reach the VPs. PSPM
// starts (reset at the device's q) with the first accepted haptic state.
// Energy in: int f^T q_dot dt, summed as f(k)^T (q(k) - q(k-1)) over consecutive accepted haptic
// states (the device model holds f over a step, so this is the exact work of f per step); a
// gap in the state's seq (lost datagrams) is bridged with the newer f and counted.
// Time base: t = (ros::Time::now() - t0).toSec(), t0 taken just before the loop starts.
#include <ros/ros.h>

#include <lcm/lcm-cpp.hpp>

#include <functional>
#include <cstdio>
#include <string>
#include <vector>

#include "swarm_teleop/HapticFeedback.h"
#include "swarm_teleop/MasterCommand.h"
#include "swarm_teleop/MasterState.h"
#include "swarm_teleop/SetAgentSets.h"
#include "swarm_teleop/SetFeedbackMode.h"
#include "swarm_teleop/adapters/ros_conversions.hpp"
#include "swarm_teleop/core/agent_sets.hpp"
#include "swarm_teleop/core/haptic_feedback.hpp"
#include "swarm_teleop/core/pspm.hpp"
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

int masterMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
  const st::config::SystemConfig sc = st::ros_util::loadNodeSystem(pnh);
  const bool realtime = st::ros_util::optionalBoolParam(pnh, "realtime", true);
  const int priority = st::ros_util::loopPriority(pnh, st::ros_util::RtLoop::kMaster);  // its loop and LCM thread (priorities.hpp)
  st::ros_util::rejectUnknownParams(pnh, st::ros_util::commonParams({}));
  const int N = sc.formation.num_agents;
  ros::NodeHandle mh(nh, "/master");  // the master's topics and services, wherever the node runs (nh's queue)

  st::core::AgentSets sets(N);
  sets.setControlSet(sc.control_set);
  sets.setSensingSet(sc.sensing_set);
  st::core::Pspm pspm(sc.pspm);
  st::core::HapticFeedbackAggregator feedback(sc.feedback);
  auto lcm = st::ros_util::openLcm(pnh, ll::Link::kHapticState, 0, realtime ? priority : 0);  // LCM receive thread at the loop's priority
  auto lcm_tx = st::ros_util::openLcmTx(pnh, ll::Port::kDeviceUp, 0);  // HAPTIC_FORCE (write only)

  // Reception time of every callback = the loop iteration that handles it (single thread).
  double t_loop = 0.0;

  // ---- the device (LCM): newest state in an Inbox; energy input integrated per state.
  ll::Inbox<ll::HapticDeviceState> haptic_in;
  const ll::HapticStateLimits haptic_limits;
  double energy_in_J = 0.0;
  std::uint64_t haptic_gaps = 0;
  bool have_prev_state = false;
  ll::HapticDeviceState prev_state;
  struct HapticHandler {
    std::function<void(const lcm::ReceiveBuffer*)> f;
    void handle(const lcm::ReceiveBuffer* rb, const std::string&) { f(rb); }
  } haptic_handler{[&](const lcm::ReceiveBuffer* rb) {
    swarm_teleop_lcm::haptic_state_t m;
    ll::HapticDeviceState s;
    if (!ll::decodeLcm(rb->data, rb->data_size, &m)) return haptic_in.countMalformed();
    const Rejection r = ll::fromLcm(m, haptic_limits, &s);
    if (haptic_in.offer(r, static_cast<std::uint64_t>(m.seq), s, t_loop) != Rejection::kNone) return;
    if (have_prev_state && s.seq > prev_state.seq) {  // not after a sender restart
      if (s.seq != prev_state.seq + 1) ++haptic_gaps;
      energy_in_J += s.human_force_N.dot(s.q_m - prev_state.q_m);
    }
    prev_state = s;
    have_prev_state = true;
  }};
  lcm->subscribe(ll::channelName(ll::Link::kHapticState), &HapticHandler::handle, &haptic_handler);

  // ---- y_i of every UAV (the aggregator filters N_s, duplicates, order and staleness).
  // Hop latency VP -> master of the accepted y_i (bench_flight, docs/benchmarks.md): header
  // stamp (the VP loop's wake) to roscpp's receipt (transport), and to this loop's handling.
  st::ros_util::LatencyHistogram hop_fb_rx, hop_fb_loop;
  st::core::InputHealth fb_health;
  std::vector<ros::Subscriber> sub_fb;
  for (int i = 1; i <= N; ++i) {
    const boost::function<void(const ros::MessageEvent<st::HapticFeedback const>&)> on_fb =
        [&, i](const ros::MessageEvent<st::HapticFeedback const>& ev) {
          const st::HapticFeedback::ConstPtr m = ev.getConstMessage();
          st::core::HapticFeedbackSample y;
          Rejection r = st::adapters::fromMsg(*m, N, &y);
          if (r == Rejection::kNone && y.id != i) r = Rejection::kMalformed;  // wrong sender on the topic
          fb_health.count(r);
          if (r != Rejection::kNone) return;
          hop_fb_rx.record((ev.getReceiptTime() - m->header.stamp).toSec());
          hop_fb_loop.record((ros::Time::now() - m->header.stamp).toSec());
          feedback.receive(t_loop, y);
        };
    sub_fb.push_back(mh.subscribe<st::HapticFeedback>("/uav" + std::to_string(i) + "/feedback", 8, on_fb,
                                                      ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay()));
  }

  // ---- runtime changes of N_t / N_s and of the feedback form.
  ros::ServiceServer srv_sets = mh.advertiseService<st::SetAgentSets::Request, st::SetAgentSets::Response>(
      "set_agent_sets", [&](st::SetAgentSets::Request& rq, st::SetAgentSets::Response& rs) {
        const std::vector<int> c(rq.control.begin(), rq.control.end()), s(rq.sensing.begin(), rq.sensing.end());
        try {  // validate both first: either both sets change or neither
          st::core::AgentSets::validateIds("sets.control", c, N, true);
          st::core::AgentSets::validateIds("sets.sensing", s, N, false);
          sets.setControlSet(c);
          sets.setSensingSet(s);
          rs.ok = true;
          rs.message = "control " + joinIds(sets.control()) + ", sensing " + joinIds(sets.sensing());
          ROS_INFO("pspm_master: sets changed: %s", rs.message.c_str());
        } catch (const st::core::ParamError& e) {
          rs.ok = false;
          rs.message = e.what();
        }
        return true;
      });
  ros::ServiceServer srv_mode = mh.advertiseService<st::SetFeedbackMode::Request, st::SetFeedbackMode::Response>(
      "set_feedback_mode", [&](st::SetFeedbackMode::Request& rq, st::SetFeedbackMode::Response& rs) {
        try {
          const st::core::FeedbackMode mode = st::core::parseFeedbackMode(rq.mode);
          if (mode == st::core::FeedbackMode::kLeader) feedback.setLeader(rq.leader);  // throws first
          feedback.setMode(mode);
          rs.ok = true;
          rs.message = std::string("feedback ") + st::core::toString(mode) +
                       (mode == st::core::FeedbackMode::kLeader ? ", leader " + std::to_string(rq.leader) : "");
          ROS_INFO("pspm_master: %s", rs.message.c_str());
        } catch (const st::core::ParamError& e) {
          rs.ok = false;
          rs.message = e.what();
        }
        return true;
      });

  ros::Publisher pub_q = mh.advertise<st::MasterCommand>("q", st::ros_util::kRecordedTopicQueue);
  ros::Publisher pub_state = mh.advertise<st::MasterState>("state", st::ros_util::kRecordedTopicQueue);

  st::ros_util::PeriodicLoop loop({"pspm_master", static_cast<double>(sc.rates.master_hz), realtime, priority});
  const auto lockstep = st::ros_util::makeLockstepClock(pnh, *lcm, 0, "pspm_master");  // after HAPTIC_FORCE
  loop.setClock(lockstep.get());
  st::ros_util::LoopDiagnosticsPublisher diag(pnh, "master");
  diag.add(loop);
  // Wake latency (now - deadline) while the device state is fresh, i.e. while sim_node runs:
  // the flight's whole-run percentiles, beside cyclictest (bench_flight).
  st::ros_util::LatencyHistogram wake_flight;
  diag.addLatency("wake latency in flight", wake_flight);
  diag.addLatency("hop feedback->master receipt", hop_fb_rx);
  diag.addLatency("hop feedback->master loop", hop_fb_loop);
  diag.start();

  bool pspm_started = false;
  Vec3 q = Vec3::Zero(), qdot = Vec3::Zero(), tau = Vec3::Zero(), y_last = Vec3::Zero();
  std::uint64_t force_seq = 0, q_seq = 0, stale_ticks = 0;
  long long last_out_index = -1;  // 150 Hz outputs on the time grid floor(t * vp_hz)
  ROS_INFO("pspm_master: %d Hz, %d UAVs, LCM %s -> %s, /master/q and /master/state at %d Hz", sc.rates.master_hz, N,
           ll::channelName(ll::Link::kHapticState).c_str(), ll::channelName(ll::Link::kHapticForce).c_str(),
           sc.rates.vp_hz);
  const ros::Time t0 = ros::Time::now();
  loop.run([&](const ros::Time& deadline, const ros::Time& now) {
    t_loop = st::ros_util::since(now, t0);
    const double t = t_loop;
    if (st::ros_util::drainLcm(*lcm) < 0) ROS_ERROR_THROTTLE(1.0, "pspm_master: LCM receive error");
    st::ros_util::drainRos(mh);
    const bool fresh = haptic_in.fresh(t, kHapticTimeout_s);
    if (fresh) wake_flight.record((now - deadline).toSec());
    if (haptic_in.has()) {
      q = haptic_in.value().q_m;
      qdot = haptic_in.value().qdot_mps;
      if (!pspm_started) {
        pspm.reset(t, q);
        pspm_started = true;
      }
    }
    if (pspm_started) {  // the runner's order: new y(k) -> update, then sample, then force
      Vec3 y;
      if (feedback.hasNewData() && feedback.compute(t, sets, &y)) {
        pspm.update(t, q, y);  // y(k) at t_k, q(t_k)
        y_last = y;
      }
      pspm.sample(t, q);
    }
    if (fresh) {
      tau = pspm.force_N(q, qdot);  // eq. (16)
    } else {
      tau.setZero();  // no (fresh) device state: nothing to control, command no force
      ++stale_ticks;
      ROS_WARN_THROTTLE(2.0, "pspm_master: haptic state %s: zero force",
                        haptic_in.has() ? "stale" : "not received yet");
    }
    ll::HapticForceCommand cmd;
    cmd.stamp_s = t;
    cmd.force_N = tau;
    cmd.seq = ++force_seq;
    const auto out = ll::toLcm(cmd);
    lcm_tx->publish(ll::channelName(ll::Link::kHapticForce), &out);

    const long long out_index = static_cast<long long>(t * sc.rates.vp_hz);
    if (out_index <= last_out_index) return;
    last_out_index = out_index;
    // q_ned = q_device. Without a fresh device state q(k) = 0 is sent: u^t decays to zero through
    // H on the VPs, and the sets (which travel with q(k)) still reach them.
    st::MasterCommand mc = st::adapters::toMasterMsg(fresh ? q : Vec3::Zero(), ++q_seq, now);
    mc.control.assign(sets.control().begin(), sets.control().end());
    mc.sensing.assign(sets.sensing().begin(), sets.sensing().end());
    pub_q.publish(mc);
    st::MasterState ms;
    ms.header.stamp = now;
    ms.header.frame_id = st::adapters::kWorldFrame;
    ms.q = st::adapters::toVector3Enu(q);
    ms.q_dot = st::adapters::toVector3Enu(qdot);
    ms.tau = st::adapters::toVector3Enu(tau);
    ms.f_human = st::adapters::toVector3Enu(haptic_in.has() ? haptic_in.value().human_force_N : Vec3::Zero());
    ms.y = st::adapters::toVector3Enu(y_last);
    ms.ybar = st::adapters::toVector3Enu(pspm.ybar_m());
    ms.energy_J = pspm.E_J();
    ms.energy_in_J = energy_in_J;
    ms.passthrough = pspm.passThroughCount();
    ms.modulated = pspm.modulatedCount();
    pub_state.publish(ms);
  });
  auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  // The summary goes to stderr directly: after ros::shutdown() (SIGINT) rosconsole drops
  // ROS_* output, and the loop only returns once ROS is shutting down.
  std::fprintf(stderr, "[ INFO] pspm_master: stopped after %llu ticks; zero-force (stale device) ticks %llu, haptic states rejected "
           "%llu (gaps %llu), y_i rejected %llu (aggregator: rejected %llu, duplicates %llu, out of order %llu), "
           "PSPM pass %llu / modulated %llu / rejected %llu, E = %.4f J, energy in %.4f J\n",
           u(force_seq), u(stale_ticks), u(haptic_in.health().rejected()), u(haptic_gaps), u(fb_health.rejected()),
           u(feedback.health().rejected()), u(feedback.duplicates()), u(feedback.outOfOrder()),
           u(pspm.passThroughCount()), u(pspm.modulatedCount()), u(pspm.health().rejected()), pspm.E_J(),
           energy_in_J);
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return st::ros_util::runNode("pspm_master_node", masterMain, argc, argv); }
