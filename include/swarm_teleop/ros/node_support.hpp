// What every swarm_teleop node does the same way: read its scenario (the one YAML file that the
// scenario runner, sim_node and all nodes share, loaded and validated once), its UAV id, open
// LCM with the multicast preflight, and service its inputs without blocking.
//
// Private parameters common to the nodes:
//   ~scenario   (string, required)  path of config/scenarios/<name>.yaml
//   ~set        (list of strings)   overrides "key=value", as scenario_runner --set
//   ~id         (int, per-UAV nodes) 1-based UAV id in [1, N]
//   ~lcm_url    (string)            LCM base URL (default: $LCM_DEFAULT_URL or udpm ttl=0);
//                                   each node opens the ports it reads (openLcm) and writes (openLcmTx)
//   ~realtime   (bool, default true) try SCHED_FIFO + mlockall for the loop thread
//   ~lockstep   (bool, default false) the loop runs on sim_node's lockstep clock (LockstepClock)
// Unknown private parameters are refused (typo protection), as are missing or out-of-range ones.
#pragma once

#include <ros/ros.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "swarm_teleop/ros/periodic_loop.hpp"
#include "swarm_teleop/ros/priorities.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/links/lcm_link.hpp"
#include "swarm_teleop/links/lcm_reader.hpp"
#include "swarm_teleop/config/system_config.hpp"

namespace lcm {
class LCM;
class Subscription;
struct ReceiveBuffer;
}

namespace swarm_teleop {
namespace ros_util {

/// Loads the system configuration of ~scenario (a system-only file or a full scenario: the
/// simulator's sections are skipped) with ~set overrides. Throws (ParamLoadError /
/// config::ScenarioError) naming the key.
config::SystemConfig loadNodeSystem(const ros::NodeHandle& pnh);
/// ~id in [1, N].
int loadUavId(const ros::NodeHandle& pnh, int num_uavs);

/// What every per-UAV node reads the same way, in this order: its system configuration, its
/// id, ~realtime (default true), its loop's SCHED_FIFO priority, and the check that no private
/// parameter is unknown (the common ones and `extra_params`). Construct it first: before a
/// dynamic_reconfigure server adds parameters of its own.
struct UavNodeContext {
  UavNodeContext(const ros::NodeHandle& nh, const ros::NodeHandle& pnh, RtLoop loop,
                 const std::vector<std::string>& extra_params = {});
  ros::NodeHandle nh, pnh;
  config::SystemConfig sc;
  int id;
  bool realtime;
  int priority;
  /// "uav<id>".
  std::string uavName() const { return "uav" + std::to_string(id); }
};
/// Opens LCM to READ `link` of UAV `uav_id` (1-based; ignored for the device links) on
/// links::linkUrl(base, link, uav_id), base = ~lcm_url (or the default): the port of that
/// link's direction (lcm_link.hpp's table), so the node receives only what it reads (e.g. UAV
/// i's IMU and the lockstep clock, never the rotor commands). A links::LcmReader: on udpm:// the
/// loop thread reads the port's socket itself, with no receive thread of LCM's (lcm_reader.hpp).
/// Runs the multicast preflight; throws std::runtime_error with the preflight's advice on
/// failure, std::invalid_argument on a bad URL.
std::unique_ptr<links::LcmReader> openLcm(const ros::NodeHandle& pnh, links::Link link, int uav_id);
/// LCM traffic on channels foreign to their port (links/foreign_channels.hpp) that reached this
/// process: every instance that openLcm opened counts it (a ForeignChannels on the port's channels
/// of lcm_link.hpp's table; on memq://, any link channel), and drops it. Each loop's diagnostics
/// show the count ("foreign LCM messages", loop_diagnostics.hpp's registerProcessCount), a ROS
/// warning names the channel when it grows, and runNode / runStack print it at exit.
struct ForeignLcmTraffic {
  std::uint64_t count = 0;
  std::string last_channel;  ///< of the last instance that saw any
  std::string last_url;
};
ForeignLcmTraffic foreignLcmTraffic();
/// Opens LCM to WRITE on `port` (of UAV `uav_id`, or the device's): publishing only, so no
/// receive socket is ever opened (never subscribe to, handle or getFileno it). No preflight (it
/// would subscribe); a publish error is the caller's to count. Throws as openLcm.
std::unique_ptr<lcm::LCM> openLcmTx(const ros::NodeHandle& pnh, links::Port port, int uav_id);
/// A raw LCM message handler (the node decodes with links/lcm_conversions.hpp).
using LcmHandler = std::function<void(const lcm::ReceiveBuffer*)>;
/// Lockstep simulated time, the participant's side (docs/realtime.md "Lockstep";
/// sim/include/swarm_teleop/sim/lcm/lockstep_coordinator.hpp for sim_node's): a LoopClock fed by
/// LOCKSTEP_CLOCK on the node's own link-group instance, which also sets ROS time
/// (ros::Time::setNow), so every stamp, timeout and watchdog of the node is in simulated time and
/// nothing of it reads the wall clock. The loop reports each next deadline as LOCKSTEP_ACK on the
/// same instance, after its outputs: sim_node steps on only when every participant is done.
/// - Before the first clock it sends HELLO every 0.2 s (wall), so sim_node can count it in.
/// - A repeated clock (sim_node re-sends while it waits) is answered with the last ack again,
///   which heals a lost datagram. Datagrams are ordered by their seq: an older seq (reordered,
///   duplicated) is rejected and counted. A newer seq with an older time is simulated time
///   stepping back (sim_node's clock_jump fault): ROS time follows it back, it is counted
///   (jumpsBack()), and a wait in progress returns, so that PeriodicLoop re-anchors its grid.
/// - No clock for warn_after_s of wall time: a warning every warn_after_s (sim_node missing,
///   stopped, or waiting for a participant that never came).
/// - At destruction (node shutdown, rosnode kill): BYE, so sim_node drops it at once.
/// The node must not also receive /clock (roscpp would set ROS time from it, later and behind):
/// with /use_sim_time true, /clock must be remapped away (the launch files do; else
/// makeLockstepClock throws naming the fix).
class LockstepClock : public LoopClock {
 public:
  /// Subscribes LOCKSTEP_CLOCK on `rx` (not owned; outlives this; the loop thread's instance on
  /// a downlink port of its group, which the clock's waits also dispatch) and sends HELLO / ACK /
  /// BYE on `tx` (the group's uplink port; may be `rx` on memq://). `name` identifies the
  /// participant in sim_node's logs.
  LockstepClock(links::LcmReader& rx, lcm::LCM& tx, std::string name, double warn_after_s = 10.0);
  /// As above, owning `tx`.
  LockstepClock(links::LcmReader& rx, std::unique_ptr<lcm::LCM> tx, std::string name, double warn_after_s = 10.0);
  ~LockstepClock() override;  ///< BYE
  LockstepClock(const LockstepClock&) = delete;
  LockstepClock& operator=(const LockstepClock&) = delete;

  bool waitUntil(std::int64_t deadline_ns, const std::function<bool()>& stop) override;
  void reportDone(std::int64_t next_due_ns) override;
  std::int64_t now_ns() const override { return now_ns_; }
  /// For a participant that is due and needs longer than sim_node's grace period (seconds of
  /// wall time) on purpose: a HELLO, which keeps it from being dropped as overdue.
  void keepAlive() { send(links::LockstepKind::kHello); }

  const std::string& name() const { return name_; }
  std::uint64_t clocks() const { return clocks_; }          ///< clock advances
  std::uint64_t repeats() const { return repeats_; }        ///< repeated clocks (re-acked when done)
  std::uint64_t rejected() const { return rejected_; }      ///< bad, reordered or duplicated clocks
  std::uint64_t jumpsBack() const { return jumps_back_; }   ///< steps back of simulated time
  std::uint64_t acks() const { return acks_; }
  double longestWait_s() const { return longest_wait_s_; }  ///< wall, between two clocks while waiting

 private:
  void onClock(const lcm::ReceiveBuffer* rb);
  void send(links::LockstepKind kind);
  std::unique_ptr<lcm::LCM> owned_tx_;
  links::LcmReader& rx_;
  lcm::LCM& tx_;
  std::string name_, ack_channel_;
  double warn_after_s_;
  std::int64_t instance_ = 0;
  std::int64_t now_ns_ = -1, next_due_ns_ = -1;
  std::uint64_t seq_ = 0, clocks_ = 0, repeats_ = 0, rejected_ = 0, acks_ = 0, jumps_back_ = 0;
  std::uint64_t last_clock_seq_ = 0;  // seq of the newest clock taken
  bool sim_seen_ = false;
  double longest_wait_s_ = 0.0;
  std::function<void(const lcm::ReceiveBuffer*)> handler_;
};

/// The SCHED_FIFO priority of `loop` (priorities.hpp's table): kLockstepLoopPriority when
/// ~lockstep is true, else its wall-clock priority.
int loopPriority(const ros::NodeHandle& pnh, RtLoop loop);

/// When ~lockstep is true: a LockstepClock reading the clock on `rx` (the node's downlink
/// instance) and answering on its own instance on the uplink port of group `uav_id` (0: the
/// device's), named "<node name>:<loop_name>"; else nullptr. Throws ParamLoadError when
/// /use_sim_time is true and /clock is not remapped away.
std::unique_ptr<LockstepClock> makeLockstepClock(const ros::NodeHandle& pnh, links::LcmReader& rx, int uav_id,
                                                 const std::string& loop_name);

/// Subscribes `handler` (which must outlive the subscription) to `channel`.
void subscribeLcm(links::LcmReader& lcm, const std::string& channel, LcmHandler* handler);
/// Handles every LCM message already received, never waits. Returns how many (-1 on error).
int drainLcm(links::LcmReader& lcm);
/// Calls every ROS callback already queued on `nh`'s callback queue (the global one unless set;
/// runNode and runStack give each body its own), never waits.
void drainRos(const ros::NodeHandle& nh);

/// Outgoing queue of the topics that the recorder takes (states, setpoints, q(k), y_i): a
/// subscriber that stalls for a moment (rosbag record on a loaded machine) loses nothing. The
/// control layers' own subscriptions keep only the newest message anyway.
constexpr std::uint32_t kRecordedTopicQueue = 100;

/// tf broadcasts of the per-UAV frames (uav<i>/base_link, uav<i>/vp) run at about 30 Hz, not at
/// the loop rate: rviz needs no more, and 1080 transforms/s (4 x (120 + 150) Hz) cost every tf
/// subscriber and the recording CPU on a 2-core machine. Full-rate states are on odom / vp.
constexpr double kTfRate_hz = 30.0;
/// Every how many iterations of a loop at loop_hz a tf broadcast is due (>= 1).
inline int tfDivider(double loop_hz) { return loop_hz <= kTfRate_hz ? 1 : static_cast<int>(loop_hz / kTfRate_hz + 0.5); }
/// Seconds of ROS time since `t0` (the loops' time base: small numbers keep full precision).
inline double since(const ros::Time& t, const ros::Time& t0) { return (t - t0).toSec(); }
/// The private parameters every node accepts, plus `extra`, for rejectUnknownParams.
std::vector<std::string> commonParams(std::vector<std::string> extra);

/// A node's body: reads ~parameters from pnh, talks on nh, runs until ROS shuts down.
using NodeBody = int (*)(ros::NodeHandle& nh, ros::NodeHandle& pnh);

/// The body as its own process: ros::init(name), the process at SCHED_FIFO 50 when permitted
/// (SWARM_TELEOP_NO_RT=1: not), nh = the node's namespace and pnh = "~" on one callback queue of
/// their own; any exception becomes a ROS_FATAL naming the node and exit code 2.
int runNode(const char* name, NodeBody main_body, int argc, char** argv);

/// One layer of a stack process (runStack): its body, and the name it would have as a node of
/// its own: its private namespace (parameters, services, diagnostics) is <namespace>/<name>.
struct StackLayer {
  const char* name;
  NodeBody body;
};
/// Several bodies in one process (e.g. one UAV's four layers, nodes/uav_stack_node.cpp): as
/// runNode, with each body in a thread of its own and its own callback queue, nh = the
/// process's namespace and pnh = <namespace>/<layer name>, so that every topic, parameter and
/// service is where it would be with one process per layer. Messages between the layers stay in
/// the process (roscpp's intra-process link: no socket, no transport thread). A body that fails
/// shuts the whole process down (a stack is one unit). Returns the first non-zero exit status.
int runStack(const char* name, const std::vector<StackLayer>& layers, int argc, char** argv);

}  // namespace ros_util
}  // namespace swarm_teleop
