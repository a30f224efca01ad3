// link_emulator_node (optional, 1 kHz): the master <-> UAV "Internet" of Section II-D for the
// ROS flight, so the ROS flight can show PSPM (eq. (16), Theorem 1) under imperfect
// communication. The same model as the scenario runner: one wire::NetworkLink per UAV and
// direction (delay, jitter, loss, reordering, duplication; include/swarm_teleop/wire/network_link.hpp),
// parameters from the scenario's `network` section (network.delay_ms, ...; --set / ~set
// overrides), seeds derived from the scenario seed exactly as the runner derives them.
//
//   downlink i:  "/master/q"            -> link i -> "/uav<i>/link/q"    (vp_node remapped to it)
//   uplink i:    "/uav<i>/feedback_tx"  -> link i -> "/uav<i>/feedback"  (vp_node publishes _tx)
//   team i:      "/uav<i>/vp"           -> link i -> "/uav<i>/link/vp"   (the other UAVs' vp_node
//                read it: ~team_topic; UAV i's own position_node still reads "/uav<i>/vp"),
//                with the scenario's `team_network` section: the vehicles' own network
//
// launch/sim_flight.launch link:=true starts it and adds the two remaps in launch/uav.launch;
// without it nothing changes (the real ROS transport is the only link). Messages are relayed
// unchanged, header stamps included, so every receiver's hop latency (docs/benchmarks.md)
// includes the emulated delay. Delivery granularity: the 1 kHz loop (1 ms). Time: ROS time, so
// on use_sim_time the delays are in simulated seconds, like the runner's. On exit it prints
// the per-direction counts (sent, lost, reordered, duplicated, delivered).
#include <ros/ros.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "swarm_teleop/HapticFeedback.h"
#include "swarm_teleop/MasterCommand.h"
#include "swarm_teleop/VpState.h"
#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/ros/loop_diagnostics.hpp"
#include "swarm_teleop/ros/node_support.hpp"
#include "swarm_teleop/ros/params.hpp"
#include "swarm_teleop/ros/periodic_loop.hpp"

#include <lcm/lcm-cpp.hpp>
#include "swarm_teleop/wire/network_link.hpp"
#include "swarm_teleop/core/seed_streams.hpp"

namespace st = swarm_teleop;
namespace wire = swarm_teleop::wire;

namespace {

constexpr double kLoopHz = 1000.0;

// One direction of one UAV's link: what goes in on `in` comes out on `out` after the link.
template <class Msg>
struct Relay {
  Relay(const st::wire::NetworkLinkParams& p, std::uint64_t seed) : link(p, seed) {}
  st::wire::NetworkLink<Msg> link;
  ros::Publisher out;
  void deliver(double t_s) {
    link.poll(t_s, [this](const Msg& m) { out.publish(m); });
  }
};

void printCounts(const char* dir, st::core::UavId id, const st::wire::NetworkLinkCounts& c) {
  std::fprintf(stderr, "  uav%d %s: sent %llu lost %llu reordered %llu duplicated %llu delivered %llu\n", id.value(), dir,
               static_cast<unsigned long long>(c.sent), static_cast<unsigned long long>(c.lost),
               static_cast<unsigned long long>(c.reordered), static_cast<unsigned long long>(c.duplicated),
               static_cast<unsigned long long>(c.delivered));
}

int linkMain(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
  const st::config::SystemConfig sc = st::ros_util::loadNodeSystem(pnh);
  const bool realtime = st::ros_util::optionalBoolParam(pnh, "realtime", true);
  const int priority = st::ros_util::loopPriority(pnh, st::ros_util::RtLoop::kLinkEmulator);  // its loop and LCM thread (priorities.hpp)
  st::ros_util::rejectUnknownParams(pnh, st::ros_util::commonParams({}));
  const int N = sc.formation.num_agents;

  // Relays live in unique_ptrs: the subscription callbacks hold their addresses.
  std::vector<std::unique_ptr<Relay<st::MasterCommand>>> down;
  std::vector<std::unique_ptr<Relay<st::HapticFeedback>>> up;
  std::vector<std::unique_ptr<Relay<st::VpState>>> team;
  std::vector<ros::Subscriber> subs;
  for (int i = 0; i < N; ++i) {  // the seeds' streams by index, as the runner's
    const std::string ns = "/uav" + st::core::to_string(st::core::UavId::ofIndex(i));
    down.push_back(std::make_unique<Relay<st::MasterCommand>>(
        sc.network, st::core::deriveSeed(sc.seed, st::core::kDownlinkStream, static_cast<std::uint64_t>(i))));
    up.push_back(std::make_unique<Relay<st::HapticFeedback>>(
        sc.network, st::core::deriveSeed(sc.seed, st::core::kUplinkStream, static_cast<std::uint64_t>(i))));
    down.back()->out = nh.advertise<st::MasterCommand>(ns + "/link/q", st::ros_util::kRecordedTopicQueue);
    up.back()->out = nh.advertise<st::HapticFeedback>(ns + "/feedback", st::ros_util::kRecordedTopicQueue);
    Relay<st::HapticFeedback>* u = up.back().get();
    subs.push_back(nh.subscribe<st::HapticFeedback>(
        ns + "/feedback_tx", 16, [u](const st::HapticFeedback::ConstPtr& m) {
          u->link.send(ros::Time::now().toSec(), *m);
        }, ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay()));
    // The team exchange: UAV i's VP to the rest of the team, through a link of its own.
    team.push_back(std::make_unique<Relay<st::VpState>>(
        sc.team_network, st::core::deriveSeed(sc.seed, st::core::kTeamStream, static_cast<std::uint64_t>(i))));
    team.back()->out = nh.advertise<st::VpState>(ns + "/link/vp", st::ros_util::kRecordedTopicQueue);
    Relay<st::VpState>* v = team.back().get();
    subs.push_back(nh.subscribe<st::VpState>(
        ns + "/vp", 16, [v](const st::VpState::ConstPtr& m) { v->link.send(ros::Time::now().toSec(), *m); },
        ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay()));
  }
  // q(k) once from the master, into every UAV's own downlink (independent losses and delays).
  subs.push_back(nh.subscribe<st::MasterCommand>(
      "/master/q", 16, [&down](const st::MasterCommand::ConstPtr& m) {
        const double now = ros::Time::now().toSec();
        for (auto& d : down) d->link.send(now, *m);
      }, ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay()));

  st::ros_util::PeriodicLoop loop({"link", kLoopHz, realtime, priority});
  // Lockstep only: the emulated network delays in simulated time, so it takes part. It has no
  // link group of its own; UAV 1's carries the 1 kHz physics clock, the rate of this loop.
  std::unique_ptr<st::links::LcmReader> lcm;
  if (st::ros_util::optionalBoolParam(pnh, "lockstep", false)) lcm = st::ros_util::openLcm(pnh, st::links::Link::kMocap, st::core::UavId(1));
  const auto lockstep = lcm ? st::ros_util::makeLockstepClock(pnh, *lcm, st::core::UavId(1), "link") : nullptr;
  loop.setClock(lockstep.get());
  st::ros_util::LoopDiagnosticsPublisher diag(pnh, "link");
  diag.add(loop);
  diag.start();
  const auto& p = sc.network;
  ROS_INFO("link_emulator_node: %d UAVs, each direction delay %.1f ms + jitter %.1f ms, loss %.3f, reorder %.3f, "
           "duplicate %.3f (seed %llu); between the vehicles delay %.1f ms + jitter %.1f ms, loss %.3f", N, 1e3 * p.delay_s,
           1e3 * p.jitter_s, p.loss, p.reorder, p.duplicate, static_cast<unsigned long long>(sc.seed),
           1e3 * sc.team_network.delay_s, 1e3 * sc.team_network.jitter_s, sc.team_network.loss);
  loop.run([&](const ros::Time&, const ros::Time& now) {
    st::ros_util::drainRos(nh);
    const double t_s = now.toSec();
    for (auto& d : down) d->deliver(t_s);
    for (auto& u : up) u->deliver(t_s);
    for (auto& v : team) v->deliver(t_s);
  });
  std::fprintf(stderr, "link_emulator_node: stopped\n");
  for (int i = 0; i < N; ++i) {
    printCounts("master->uav", st::core::UavId::ofIndex(i), down[static_cast<std::size_t>(i)]->link.counts());
    printCounts("uav->master", st::core::UavId::ofIndex(i), up[static_cast<std::size_t>(i)]->link.counts());
    printCounts("uav->team  ", st::core::UavId::ofIndex(i), team[static_cast<std::size_t>(i)]->link.counts());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return st::ros_util::runNode("link_emulator_node", linkMain, argc, argv); }
