// sim_clock_node: the simulator's clock on ROS. sim_node is ROS-free (it stands in for the
// hardware) and publishes its simulation time on LCM "SIM_CLOCK" (msg/sim_clock_t.lcm, device
// link, --clock-hz, default 1 kHz); this node republishes every message at once as
// rosgraph_msgs/Clock on /clock, so that ROS tools and nodes may run with /use_sim_time
// (rosbag record / rqt / rviz of a run at rtf != 1, or nodes paced by the simulation).
//
//   in   LCM SIM_CLOCK (sim_clock_t: sim_time_ns, seq) on the device link's port (openLcm)
//   out  /clock (rosgraph_msgs/Clock, latched), one message per accepted SIM_CLOCK, published from the
//        LCM handler (no queue of our own, no rate of our own: the latency is LCM's receive plus
//        one TCPROS write)
//
// The node itself runs on WALL time and never needs /clock: roscpp reads the global
// /use_sim_time, so with use_sim_time true this node's ros::Time::now() is its own output. It
// therefore never waits on ROS time (no ros::Rate, ros::Timer, ros::Duration::sleep, nor
// ROS_*_THROTTLE, which use ros::Time::now()): it blocks only in LCM's handleTimeout (100 ms
// wall), and its throttled warnings use ros::WallTime. A node that publishes /clock while
// /use_sim_time is true is the normal arrangement (gazebo does it).
//
// Never backwards: a message whose time is not strictly after the last published one (a
// reordered or duplicated datagram, or a restarted sim_node) is rejected and counted, as are a
// bad encoding, seq < 1 (malformed) and a negative time or one beyond ros::Time's 32-bit seconds
// (out of range); rejections are logged throttled (1 per 5 s wall). A gap in seq (lost
// datagrams) is counted, not rejected. A restarted sim_node is therefore followed only after a
// restart of this node (ROS time must not jump back while nodes run on it).
//
// Private parameters (unknown ones are refused):
//   ~lcm_url       (string)  LCM base URL (node_support.hpp; default $LCM_DEFAULT_URL or udpm ttl=0)
//   ~stale_warn_s  (double, [0.01, 60], default 1.0)  warn (throttled) when no SIM_CLOCK arrived
//                  for that long (wall) -- sim_node not running, stopped or --clock-hz 0
//   the common ones (~scenario, ~set, ~id, ~realtime) are accepted and ignored, so that a launch
//   file may pass them to every node.
// At exit (SIGINT / rosnode kill) a one-line summary: received, published, each rejection, seq
// gaps, the last time, the achieved wall rate and the longest wall gap between two publications.
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>

#include "swarm_teleop/ros/node_support.hpp"
#include "swarm_teleop/ros/params.hpp"
#include "swarm_teleop/links/lcm_conversions.hpp"
#include "swarm_teleop/links/lcm_link.hpp"
#include "swarm_teleop_lcm/sim_clock_t.hpp"

namespace st = swarm_teleop;
namespace ll = swarm_teleop::links;
using st::core::Rejection;

namespace {

constexpr std::int64_t kNsPerS = 1000000000LL;
// ros::Time holds unsigned 32-bit seconds.
constexpr std::int64_t kMaxClock_ns = static_cast<std::int64_t>(std::numeric_limits<std::uint32_t>::max()) * kNsPerS;

struct ClockStats {
  std::uint64_t received = 0, published = 0, backwards = 0, repeated = 0, malformed = 0, out_of_range = 0;
  std::uint64_t seq_gaps = 0;  // messages missing by seq
  std::int64_t last_ns = -1;
  std::uint64_t last_seq = 0;
  double first_wall_s = 0.0, last_wall_s = 0.0, max_gap_wall_s = 0.0;
  std::uint64_t rejected() const { return backwards + repeated + malformed + out_of_range; }
};

// A throttle on the wall clock (ROS_*_THROTTLE would use ros::Time, i.e. our own /clock).
class WallThrottle {
 public:
  explicit WallThrottle(double period_s) : period_s_(period_s) {}
  bool ready() {
    const double now = ros::WallTime::now().toSec();
    if (now - last_s_ < period_s_) return false;
    last_s_ = now;
    return true;
  }

 private:
  double period_s_;
  double last_s_ = -1e300;
};

int clockMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
  const double stale_warn_s = st::ros_util::optionalParam(pnh, "stale_warn_s", 1.0, 0.01, 60.0);
  st::ros_util::rejectUnknownParams(pnh, st::ros_util::commonParams({"stale_warn_s"}));
  auto lcm = st::ros_util::openLcm(pnh, ll::Link::kSimClock, st::core::UavId());
  // Latched: a subscriber that connects while simulated time stands still (lockstep holding at a
  // step, e.g. record_gate waiting for the recorder) still gets the present time; rosbag record
  // subscribes to nothing before ROS time is valid.
  ros::Publisher pub = nh.advertise<rosgraph_msgs::Clock>("/clock", 10, /*latch=*/true);

  ClockStats s;
  WallThrottle reject_log(5.0), stale_log(5.0);
  const std::string channel = ll::channelName(ll::Link::kSimClock);
  rosgraph_msgs::Clock out;
  st::ros_util::LcmHandler on_clock = [&](const lcm::ReceiveBuffer* rb) {
    ++s.received;
    const double wall = ros::WallTime::now().toSec();
    swarm_teleop_lcm::sim_clock_t m;
    ll::SimClockSample c;
    Rejection r = Rejection::kNone;
    const char* why = nullptr;
    if (!ll::decodeLcm(rb->data, rb->data_size, &m)) {
      ++s.malformed;
      why = "malformed payload";
    } else if ((r = ll::fromLcm(m, &c)) != Rejection::kNone || c.sim_time_ns > kMaxClock_ns) {
      if (r == Rejection::kMalformed) {
        ++s.malformed;
        why = "seq < 1";
      } else {
        ++s.out_of_range;
        why = "time out of range";
      }
    } else if (c.sim_time_ns < s.last_ns) {
      ++s.backwards;
      why = "time backwards";
    } else if (c.sim_time_ns == s.last_ns) {
      ++s.repeated;
      why = "time repeated";
    }
    if (why != nullptr) {
      if (reject_log.ready()) {
        ROS_WARN("sim_clock: rejected a %s message (%s; last published %.9f s); %llu rejected so far",
                 channel.c_str(), why, 1e-9 * static_cast<double>(std::max<std::int64_t>(s.last_ns, 0)),
                 static_cast<unsigned long long>(s.rejected()));
      }
      return;
    }
    out.clock.sec = static_cast<std::uint32_t>(c.sim_time_ns / kNsPerS);
    out.clock.nsec = static_cast<std::uint32_t>(c.sim_time_ns % kNsPerS);
    pub.publish(out);  // at once: /clock latency is what it is for
    if (s.published == 0) {
      s.first_wall_s = wall;
      ROS_INFO("sim_clock: first %s: t = %.6f s (seq %lld) -> /clock", channel.c_str(),
               1e-9 * static_cast<double>(c.sim_time_ns), static_cast<long long>(c.seq));
    } else {
      s.max_gap_wall_s = std::max(s.max_gap_wall_s, wall - s.last_wall_s);
      if (c.seq > s.last_seq + 1) s.seq_gaps += c.seq - s.last_seq - 1;
    }
    ++s.published;
    s.last_ns = c.sim_time_ns;
    s.last_seq = c.seq;
    s.last_wall_s = wall;
  };
  st::ros_util::subscribeLcm(*lcm, channel, &on_clock);
  ROS_INFO("sim_clock: %s on LCM (device link) -> /clock, on wall time (use_sim_time %s)", channel.c_str(),
           ros::Time::isSimTime() ? "true: our own output" : "false");

  const double t_start = ros::WallTime::now().toSec();
  while (ros::ok()) {
    // Blocks on LCM's socket only (wall clock): never on ROS time.
    const int r = lcm->handleTimeout(100);
    if (r < 0 && errno != EINTR) {
      ROS_FATAL("sim_clock: LCM failed while receiving %s", channel.c_str());
      return 1;
    }
    const double now = ros::WallTime::now().toSec();
    const double since = now - (s.published > 0 ? s.last_wall_s : t_start);
    if (since > stale_warn_s && stale_log.ready()) {
      ROS_WARN("sim_clock: no %s for %.1f s (sim_node not running, paused or --clock-hz 0?)%s", channel.c_str(), since,
               s.published > 0 ? "; /clock stands still" : "");
    }
  }
  const double span = s.last_wall_s - s.first_wall_s;
  const double rate = s.published > 1 && span > 0.0 ? static_cast<double>(s.published - 1) / span : 0.0;
  // printf as well: at shutdown rosout may already be gone, and the tests read this line.
  char line[512];
  std::snprintf(line, sizeof line,
                "sim_clock: summary: %llu %s received, %llu published on /clock (last t = %.6f s), %llu rejected "
                "(backwards %llu, repeated %llu, malformed %llu, range %llu), %llu lost by seq; %.1f Hz wall, "
                "max gap %.2f ms",
                static_cast<unsigned long long>(s.received), channel.c_str(),
                static_cast<unsigned long long>(s.published),
                1e-9 * static_cast<double>(std::max<std::int64_t>(s.last_ns, 0)),
                static_cast<unsigned long long>(s.rejected()), static_cast<unsigned long long>(s.backwards),
                static_cast<unsigned long long>(s.repeated), static_cast<unsigned long long>(s.malformed),
                static_cast<unsigned long long>(s.out_of_range), static_cast<unsigned long long>(s.seq_gaps), rate,
                1e3 * s.max_gap_wall_s);
  std::printf("%s\n", line);
  std::fflush(stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return st::ros_util::runNode("sim_clock", clockMain, argc, argv); }
