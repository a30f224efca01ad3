// sim_node: the simulated test bed (Bullet world, IMUs, motion capture, haptic device and the
// operator's hand) in scaled real time, speaking only LCM -- it stands where the hardware links
// stand (docs/architecture.md): UAV{i}_IMU, UAV{i}_MOCAP and HAPTIC_STATE out, UAV{i}_ROTOR_CMD and
// HAPTIC_FORCE in (msg/README.md).
//
//   sim_node --scenario FILE [--plant FILE]... [--set k=v]... [--rtf X] [--duration S] [--lcm-url URL]
//            [--no-preflight] [--stats-period S] [--rotor-timeout S] [--haptic-timeout S]
//            [--clock-hz HZ] [--hand-timeout S] [--truth-out FILE] [--no-realtime]
//            [--freeze-mocap I:T] [--max-lag S] [--lockstep N] [--lockstep-grace S]
//            [--lockstep-join-timeout S]
//
// Lockstep (--lockstep N, docs/realtime.md): the simulation is the only clock. Each event publishes
// its sensors and LOCKSTEP_CLOCK, then waits until every participant (each loop of the stack) has
// acked it (sim/lcm/lockstep_coordinator.hpp), and only then steps the world; --rtf is then a cap
// (the achieved rtf is whatever the host gives, at most the cap). It first waits for N
// participants to register, at most --lockstep-join-timeout wall seconds (exit 4 naming who came).
//
// Also on the device link: SIM_CLOCK out (the simulation time, for sim_clock_node's /clock) and
// HAND_TARGET in (a live operator's target for the simulated hand, operator_node; see
// docs/operator.md and sim_bridge.hpp for the script / live / hold modes).
//
// The schedule and the watchdogs are SimBridge's (sim/lcm/sim_bridge.hpp); the wall-clock pacing
// is RealTimePacer's (absolute deadlines, clock_nanosleep). The links are LcmLinks (one multicast
// port per direction of each link group, lcm_link.hpp; printed at start-up).
// This file is only the command line,
// the signals and the statistics.
//
// Exit codes: 0 done (duration reached, SIGINT or SIGTERM), 1 LCM failure while running,
// 2 bad arguments / scenario / parameters, 3 LCM unusable (open or preflight failed),
// 4 lockstep: the participants did not all register in time.
#include <lcm/lcm-cpp.hpp>

#include <sys/resource.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <sstream>
#include <memory>
#include <string>
#include <vector>

#include <poll.h>
#include <sched.h>
#include <sys/mman.h>
#include <cmath>

#include "swarm_teleop/core/common.hpp"
#include "swarm_teleop/core/uav_id.hpp"
#include "swarm_teleop/links/lcm_link.hpp"
#include "swarm_teleop/sim/lcm/real_time_pacer.hpp"
#include "swarm_teleop/sim/lcm/sim_bridge.hpp"
#include "swarm_teleop/sim/atomic_file.hpp"
#include "swarm_teleop/sim/flight_figures.hpp"
#include "swarm_teleop/sim/plant.hpp"
#include "swarm_teleop/sim/scenario.hpp"
#include "sim_node_lockstep.hpp"
#include "sim_node_options.hpp"

namespace st = swarm_teleop;
namespace ll = swarm_teleop::links;
using swarm_teleop::sim_node::g_stop_signal;
using swarm_teleop::sim_node::LockstepWaits;
using swarm_teleop::sim_node::Options;
using swarm_teleop::sim_node::printLockstepLog;
using swarm_teleop::sim_node::serviceBlocking;
using swarm_teleop::sim_node::waitForAcks;
using swarm_teleop::sim_node::waitForParticipants;
using swarm_teleop::sim_node::wallNow_s;
using swarm_teleop::sim_node::parseArgs;

namespace {

extern "C" void onStopSignal(int sig) { swarm_teleop::sim_node::g_stop_signal = sig; }

double cpuSeconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

std::string healthText(const st::core::InputHealth& h) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%llu ok, %llu rejected (nonfinite %llu, range %llu, stale %llu, malformed %llu)",
                static_cast<unsigned long long>(h.accepted), static_cast<unsigned long long>(h.rejected()),
                static_cast<unsigned long long>(h.non_finite), static_cast<unsigned long long>(h.out_of_range),
                static_cast<unsigned long long>(h.stale), static_cast<unsigned long long>(h.malformed));
  return buf;
}

struct Snapshot {
  double wall_s = 0.0, sim_s = 0.0, cpu_s = 0.0;
  std::uint64_t imu_out = 0;
};

void printStats(const char* tag, const st::sim::SimBridge& b, const st::sim::RealTimePacer& pacer,
                int num_uavs, const Snapshot& prev, const Snapshot& now, const st::core::Vec3& q_m) {
  const st::core::Vec3 q_mm = 1e3 * q_m;
  const st::sim::SimBridgeStats& s = b.stats();
  const double dwall = now.wall_s - prev.wall_s;
  const double rtf = dwall > 0.0 ? (now.sim_s - prev.sim_s) / dwall : 0.0;
  const double imu_hz = dwall > 0.0 ? static_cast<double>(now.imu_out - prev.imu_out) / num_uavs / dwall : 0.0;
  const double cpu = dwall > 0.0 ? 100.0 * (now.cpu_s - prev.cpu_s) / dwall : 0.0;
  const st::core::InputHealth rh = b.rotorHealth();
  const st::core::InputHealth& fh = b.hapticInbox().health();
  const st::core::InputHealth& hh = b.handInbox().health();
  std::fprintf(stderr,
               "sim_node: %s t=%.3f s rtf=%.3f (asked %.3f) | out imu=%llu (%.1f Hz/UAV wall) mocap=%llu "
               "haptic=%llu | in msgs=%llu rotor %s; force %s; unknown=%llu foreign=%llu%s | watchdog trips=%llu "
               "(%llu UAV-steps) force stale=%llu steps | late=%llu max_late=%.2f ms rebases=%llu | cpu=%.0f%% | "
               "clock out=%llu | hand %s: target %s; overrides=%llu timeouts=%llu releases=%llu live=%llu "
               "hold=%llu steps; q=(%.2f, %.2f, %.2f) mm\n",
               tag, now.sim_s, rtf, pacer.params().rtf, static_cast<unsigned long long>(s.imu_out), imu_hz,
               static_cast<unsigned long long>(s.mocap_out), static_cast<unsigned long long>(s.haptic_state_out),
               static_cast<unsigned long long>(s.messages_in), healthText(rh).c_str(), healthText(fh).c_str(),
               static_cast<unsigned long long>(s.unknown_channel), static_cast<unsigned long long>(b.foreignMessages()),
               b.foreignMessages() > 0 ? (" (last " + b.lastForeignChannel() + ")").c_str() : "",
               static_cast<unsigned long long>(s.rotor_timeouts),
               static_cast<unsigned long long>(s.rotor_timeout_steps),
               static_cast<unsigned long long>(s.haptic_stale_steps),
               static_cast<unsigned long long>(pacer.lateEvents()), pacer.maxLate_s() * 1e3,
               static_cast<unsigned long long>(pacer.rebases()), cpu, static_cast<unsigned long long>(s.clock_out),
               st::sim::toString(b.handMode()), healthText(hh).c_str(), static_cast<unsigned long long>(s.hand_overrides),
               static_cast<unsigned long long>(s.hand_timeouts), static_cast<unsigned long long>(s.hand_releases),
               static_cast<unsigned long long>(s.hand_live_steps), static_cast<unsigned long long>(s.hand_hold_steps),
               q_mm.x(), q_mm.y(), q_mm.z());
}

// One line on stderr when something changes that an operator must know at once: a watchdog
// trip or the first rejected command of a kind (later ones are only counted in the statistics).
struct EventLog {
  std::uint64_t rotor_trips = 0, force_trips = 0, rotor_rejected = 0, force_rejected = 0, hand_rejected = 0;
  st::sim::HandMode hand_mode = st::sim::HandMode::kScript;
  void report(const st::sim::SimBridge& b, int num_uavs) {
    const st::sim::SimBridgeStats& s = b.stats();
    if (b.handMode() != hand_mode) {
      hand_mode = b.handMode();
      const st::core::Vec3 t = 1e3 * b.handInbox().value().target_m;
      switch (hand_mode) {
        case st::sim::HandMode::kLive:
          std::fprintf(stderr, "sim_node: t=%.3f s: HAND_TARGET: a live operator moves the hand (target %.1f, %.1f, %.1f mm)\n",
                       b.time_s(), t.x(), t.y(), t.z());
          break;
        case st::sim::HandMode::kHold:
          std::fprintf(stderr, "sim_node: t=%.3f s: HAND_TARGET older than %.3f s: the hand holds the device centre\n",
                       b.time_s(), b.params().hand_timeout_s);
          break;
        case st::sim::HandMode::kScript:
          std::fprintf(stderr, "sim_node: t=%.3f s: HAND_TARGET inactive: the hand follows the scenario's script\n",
                       b.time_s());
          break;
      }
    }
    if (s.hand_rejected != hand_rejected) {
      if (hand_rejected == 0) {
        std::fprintf(stderr, "sim_node: t=%.3f s: rejected a HAND_TARGET (%s); further rejections are counted\n",
                     b.time_s(), st::core::toString(s.last_hand_rejection));
      }
      hand_rejected = s.hand_rejected;
    }
    if (s.rotor_timeouts != rotor_trips) {
      rotor_trips = s.rotor_timeouts;
      std::string ids;
      int shown = 0;
      for (int i = 0; i < num_uavs && shown < 8; ++i) {
        if (b.rotorTimedOut(i)) {
          ids += (shown++ ? "," : "") + st::core::to_string(st::core::UavId::ofIndex(i));
        }
      }
      std::fprintf(stderr,
                   "sim_node: t=%.3f s: rotor watchdog: no fresh UAV{i}_ROTOR_CMD for %.3f s, motors "
                   "stopped (UAV %s%s; %llu trips so far)\n",
                   b.time_s(), b.params().rotor_timeout_s, ids.c_str(), shown == 8 ? ",..." : "",
                   static_cast<unsigned long long>(rotor_trips));
    }
    if (s.haptic_timeouts != force_trips) {
      force_trips = s.haptic_timeouts;
      std::fprintf(stderr, "sim_node: t=%.3f s: HAPTIC_FORCE older than %.3f s: device force zero (%llu times so far)\n",
                   b.time_s(), b.params().haptic_timeout_s, static_cast<unsigned long long>(force_trips));
    }
    if (s.rotor_rejected != rotor_rejected) {
      if (rotor_rejected == 0) {
        std::fprintf(stderr, "sim_node: t=%.3f s: rejected a rotor command (%s); further rejections are counted\n",
                     b.time_s(), st::core::toString(s.last_rotor_rejection));
      }
      rotor_rejected = s.rotor_rejected;
    }
    if (s.force_rejected != force_rejected) {
      if (force_rejected == 0) {
        std::fprintf(stderr, "sim_node: t=%.3f s: rejected a HAPTIC_FORCE command (%s); further rejections are counted\n",
                     b.time_s(), st::core::toString(s.last_force_rejection));
      }
      force_rejected = s.force_rejected;
    }
  }
};


// Prints the plant's new contact events; returns how many were touchdowns (a UAV on the floor,
// a plane obstacle), which are not collisions.
std::uint64_t reportContacts(const st::sim::Plant& plant, const std::vector<st::core::Obstacle>& obstacles) {
  std::uint64_t touchdowns = 0;
  for (const auto& e : plant.newContactEvents()) {
    const bool obstacle = e.tag_b == st::sim::BodyTag::kObstacle && e.id_b >= 0 &&
                          e.id_b < static_cast<int>(obstacles.size());
    const bool floor =
        obstacle && obstacles[static_cast<std::size_t>(e.id_b)].kind() == st::core::ObstacleKind::kPlane;
    if (floor) ++touchdowns;
    std::fprintf(stderr, "sim_node: t=%.3f s %s: uav%d - %s %d\n", e.time_s, floor ? "touchdown" : "CONTACT",
                 st::core::UavId::ofIndex(e.id_a).value(), e.tag_b == st::sim::BodyTag::kUav ? "uav" : "obstacle",
                 e.tag_b == st::sim::BodyTag::kUav ? st::core::UavId::ofIndex(e.id_b).value() : e.id_b);
  }
  return touchdowns;
}

// The ground truth written at exit (--truth-out): what a real flight cannot know (contacts,
// distances, the passage), and how the host kept up: the achieved rtf; on the wall clock the
// pacer's worst lateness and re-bases (host stalls); in lockstep the participants and the waits.
std::string truthJson(const std::string& name, const st::sim::Plant& plant, const st::sim::SimBridge& bridge,
                      const st::sim::RealTimePacer& pacer, const st::sim::FlightFigures& figures, std::uint64_t touchdowns,
                      double wall_s, const Options& opt, const LockstepWaits& waits) {
  const auto& c = plant.contacts();
  auto num = [](double v) { return std::isfinite(v) ? std::to_string(v) : std::string("null"); };
  return "{\n  \"scenario\": \"" + name + "\",\n  \"sim_time_s\": " + num(bridge.time_s()) +
         ",\n  \"wall_time_s\": " + num(wall_s) + ",\n  \"num_uavs\": " + std::to_string(plant.numUavs()) +
         ",\n  \"collisions\": " + std::to_string(c.uav_uav_events + c.uav_obstacle_events - touchdowns) +
         ",\n  \"touchdowns\": " + std::to_string(touchdowns) +
         ",\n  \"uav_uav_contacts\": " + std::to_string(c.uav_uav_events) +
         ",\n  \"uav_obstacle_contacts\": " + std::to_string(c.uav_obstacle_events) +
         ",\n  \"min_interdistance_m\": " + num(figures.minInterdistance_m()) +
         ",\n  \"min_non_g_interdistance_m\": " + num(figures.minNonGDistance_m()) +
         ",\n  \"non_g_pairs_within_track\": " + std::to_string(figures.nonGApproaches().size()) +
         ",\n  \"max_edge_distance_m\": " + num(figures.maxEdgeDistance_m()) +
         ",\n  \"separations\": " + std::to_string(figures.separations()) +
         ",\n  \"min_obstacle_clearance_m\": " + num(figures.minObstacleClearance_m()) +
         ",\n  \"min_uav_altitude_m\": " + num(figures.minAltitude_m()) +
         ",\n  \"uavs_past_line\": " + std::to_string(figures.uavsPastLine()) +
         ",\n  \"final_max_edge_error_m\": " + num(figures.finalMaxEdgeError_m()) +
         ",\n  \"achieved_rtf\": " + num(wall_s > 0.0 ? bridge.time_s() / wall_s : 0.0) +
         ",\n  \"rtf_requested\": " + num(opt.rtf) +
         ",\n  \"lockstep\": " + (opt.lockstep > 0 ? "true" : "false") +
         ",\n  \"lockstep_participants\": " + std::to_string(opt.lockstep > 0 ? bridge.lockstep().active() : 0) +
         ",\n  \"lockstep_dropped\": " + std::to_string(opt.lockstep > 0 ? bridge.lockstep().dropped() : 0) +
         ",\n  \"lockstep_left\": " + std::to_string(opt.lockstep > 0 ? bridge.lockstep().leaves() : 0) +
         ",\n  \"lockstep_longest_wait_ms\": " + num(1e3 * waits.longest_s) +
         ",\n  \"pacer_max_late_ms\": " + num(1e3 * pacer.maxLate_s()) +
         ",\n  \"pacer_rebases\": " + std::to_string(pacer.rebases()) +
         ",\n  \"rotor_watchdog_trips\": " + std::to_string(bridge.stats().rotor_timeouts) + "\n}\n";
}

// The ports at start-up (the first 16 UAVs, then the last).
void printLinks(ll::LcmLinks& links, int n) {
  if (links.shared()) {
    std::fprintf(stderr, "sim_node: LCM links: all on %s\n", links.portUrl(ll::Port::kDeviceDown).c_str());
    return;
  }
  std::fprintf(stderr, "sim_node: LCM links: device out (HAPTIC_STATE, SIM_CLOCK) on %s, in (HAPTIC_FORCE, "
               "HAND_TARGET) on %s\n", links.portUrl(ll::Port::kDeviceDown).c_str(), links.portUrl(ll::Port::kDeviceUp).c_str());
  for (const st::core::UavId id : st::core::teamIds(n)) {
    const int i = id.value();
    if (i > 16 && i < n) continue;
    if (i == n && n > 17) std::fprintf(stderr, "sim_node: LCM links: ...\n");
    std::fprintf(stderr, "sim_node: LCM links: UAV%d out IMU on %s, MOCAP on %s, in ROTOR_CMD on %s\n", i,
                 links.portUrl(ll::Port::kUavImu, id).c_str(), links.portUrl(ll::Port::kUavMocap, id).c_str(),
                 links.portUrl(ll::Port::kUavUp, id).c_str());
  }
}

}  // namespace

namespace {

/// The simulated test bed as a process: set up (scenario, priority, links, plant, bridge,
/// pacer), then the event loop until the duration or a signal, then the figures.
class SimNode {
 public:
  explicit SimNode(const Options& opt) : opt_(opt) {}

  /// 0, or the exit code of a failed set-up (2: bad scenario or arguments, 3: LCM).
  int setUp() {
    try {
      scenario_ = st::sim::loadScenario(opt_.scenario, opt_.overrides, opt_.plant_files);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "sim_node: error: %s\n", e.what());
      return 2;
    }
    raisePriority();
    if (const int rc = openLinks()) return rc;
    if (const int rc = buildSimulation()) return rc;
    installSignalHandlers();
    printStartup();
    return 0;
  }

  int run() {
    figures_ = std::make_unique<st::sim::FlightFigures>(scenario_.formation, scenario_.obstacles,
                                                         scenario_.vp.inter_vp.separation_distance_m,
                                                         scenario_.report.pass_line_north_m);
    x_now_.resize(static_cast<std::size_t>(plant_->numUavs()));
    fds_ = bridge_->fileDescriptors();
    if (opt_.lockstep > 0) {
      const int r = waitForParticipants(*bridge_, fds_, opt_);
      if (r == 4 || r == 1) return r;
    }
    pacer_->start(0.0);
    cpu0_ = cpuSeconds();
    wall_start_ns_ = st::sim::monotonicNow_ns();
    const int rc = loop();
    return finish(rc);
  }

 private:
  /// The simulator is the physical world: it must not be starved by the controllers' SCHED_FIFO
  /// loops (a 141 ms stall was measured without this), so it runs above them when permitted.
  /// Before the links open: any thread started later inherits this policy (with
  /// SWARM_TELEOP_LCM_RECEIVE_THREAD=1, LCM's receive threads; left at SCHED_OTHER they were
  /// starved and rotor commands waited 100 ms and more in the sockets, docs/realtime.md).
  void raisePriority() const {
    if (!opt_.realtime) return;
    const bool locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
    sched_param sp{};
    // Lockstep: the loops' priority (ros/priorities.hpp kLockstepLoopPriority), below roscpp's
    // transport threads: the simulation waits for the loops anyway.
    sp.sched_priority = opt_.lockstep > 0 ? 45 : 90;
    const bool fifo = sched_setscheduler(0, SCHED_FIFO, &sp) == 0;
    std::fprintf(stderr, "sim_node: %s %d, %s\n", fifo ? "SCHED_FIFO priority" : "SCHED_FIFO not permitted: SCHED_OTHER",
                 fifo ? sp.sched_priority : 0, locked ? "memory locked" : "memory not locked");
  }
  /// One LCM instance per port (lcm_link.hpp): each direction of each link group on a port of
  /// its own, so that no process receives another link's traffic, nor sim_node its own.
  int openLinks() {
    url_ = ll::resolveLcmUrl(opt_.lcm_url);
    try {
      links_ = std::make_unique<ll::LcmLinks>(url_, static_cast<int>(scenario_.plant.initial_states.size()));
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "sim_node: error: %s\n", e.what());
      return 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "sim_node: error: %s\n", e.what());
      return 3;
    }
    std::string err;
    if (opt_.preflight && !links_->preflight(2.0, &err)) {
      std::fprintf(stderr, "sim_node: error: %s\n", err.c_str());
      return 3;
    }
    return 0;
  }
  int buildSimulation() {
    try {
      plant_ = std::make_unique<st::sim::Plant>(scenario_.plant);
      st::sim::SimBridgeParams bp;
      bp.physics_hz = scenario_.rates.physics_hz;
      bp.master_hz = scenario_.rates.master_hz;
      bp.rotor_timeout_s = opt_.rotor_timeout_s;
      bp.haptic_timeout_s = opt_.haptic_timeout_s;
      bp.faults = scenario_.faults;  // the hardware's; SimBridgeParams::validate refuses the others
      if (opt_.freeze_uav > 0) {
        st::sim::FaultSpec f;
        f.kind = st::sim::FaultKind::kMocapFreeze;
        f.uav = st::core::UavId(opt_.freeze_uav);
        f.at_s = opt_.freeze_from_s;
        bp.faults.push_back(f);
      }
      bp.gyro_range_rps = scenario_.imu_limits.gyro_range_rps;
      bp.clock_hz = opt_.clock_hz;
      bp.hand_timeout_s = opt_.hand_timeout_s;
      bp.lockstep = opt_.lockstep > 0;
      bp.lockstep_params.expected = std::max(1, opt_.lockstep);
      bp.lockstep_params.grace_s = opt_.lockstep_grace_s;
      bridge_ = std::make_unique<st::sim::SimBridge>(*plant_, *links_, bp);
      st::sim::RealTimePacerParams pp;
      pp.rtf = opt_.rtf;
      // Wall clock: after a stall of its own longer than max_lag (the host froze it), sim_node
      // re-bases its schedule instead of simulating the lost time in a burst with the controllers
      // left behind; the stall shows as lateness and re-bases in the statistics and the truth JSON.
      pp.max_lag_s = opt_.max_lag_s;
      // Lockstep: the pacer only caps the rtf. Behind the cap (a slow host, a stall) it re-bases at
      // once, so that the simulation never races to catch up.
      if (opt_.lockstep > 0) pp.max_lag_s = 0.02;
      pacer_ = std::make_unique<st::sim::RealTimePacer>(pp);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "sim_node: error: %s: %s\n", opt_.scenario.c_str(), e.what());
      return 2;
    }
    return 0;
  }
  static void installSignalHandlers() {
    struct sigaction sa {};
    sa.sa_handler = onStopSignal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;  // no SA_RESTART: the pacer's sleep returns EINTR at once
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
  }
  void printStartup() const {
    const int n = plant_->numUavs();
    char duration_buf[64];
    std::snprintf(duration_buf, sizeof duration_buf, "duration %g s", opt_.duration_s);
    const std::string duration_text = opt_.duration_s > 0.0 ? duration_buf : "until SIGINT/SIGTERM";
    std::fprintf(stderr,
                 "sim_node: scenario '%s' (%s): %d UAV(s), physics %d Hz, IMU %.0f Hz, mocap %.0f Hz, "
                 "device %d Hz, %s %.3f, %s, LCM %s%s\n",
                 scenario_.name.c_str(), opt_.scenario.c_str(), n, scenario_.rates.physics_hz,
                 scenario_.plant.imu.rate_hz, scenario_.plant.mocap.rate_hz, scenario_.rates.master_hz,
                 opt_.lockstep > 0 ? "lockstep, rtf cap" : "rtf", opt_.rtf, duration_text.c_str(), url_.c_str(),
                 ll::isMemqUrl(url_) ? " (in-process)" : opt_.preflight ? " (preflight ok)" : " (no preflight)");
    if (opt_.clock_hz > 0) {
      std::fprintf(stderr, "sim_node: SIM_CLOCK at %d Hz of simulation time (every %d physics step(s)); "
                   "HAND_TARGET staleness %.3f s\n", opt_.clock_hz, bridge_->clockDivider(), opt_.hand_timeout_s);
    } else {
      std::fprintf(stderr, "sim_node: SIM_CLOCK off; HAND_TARGET staleness %.3f s\n", opt_.hand_timeout_s);
    }
    printLinks(*links_, n);
  }
  void sampleTruth() {
    for (int i = 0; i < plant_->numUavs(); ++i) x_now_[static_cast<std::size_t>(i)] = plant_->truth(i).pos_ned_m;
  }

  /// The event loop: pace, service LCM, run the due events (waiting for the lockstep acks),
  /// observe the truth, print statistics. Returns 0, or 1 on an LCM failure.
  int loop() {
    const int n = plant_->numUavs();
    Snapshot prev{0.0, 0.0, cpu0_, 0};
    const std::int64_t stats_period_ns = static_cast<std::int64_t>(opt_.stats_period_s * 1e9);
    std::int64_t next_stats_ns = wall_start_ns_ + stats_period_ns;
    while (true) {
      if (g_stop_signal != 0) {
        reason_ = g_stop_signal == SIGINT ? "SIGINT" : "SIGTERM";
        return 0;
      }
      const double t_next = bridge_->nextEventTime_s();
      if (opt_.duration_s > 0.0 && t_next > opt_.duration_s + 1e-12) return 0;
      if (!pacer_->waitUntil(t_next)) continue;  // interrupted by a signal: re-check the flag
      // A signal arriving inside LCM's select() makes handleTimeout fail with EINTR: that is a
      // stop request, not an LCM failure.
      if (bridge_->service() < 0) {
        if (g_stop_signal != 0) continue;
        return lcmFailure();
      }
      bridge_->beginEvents();
      if (opt_.lockstep > 0 && !waitForAcks(*bridge_, fds_, &waits_)) {
        if (g_stop_signal != 0) continue;
        return lcmFailure();
      }
      bridge_->finishEvents();
      observe();
      events_.report(*bridge_, n);
      if (stats_period_ns <= 0) continue;
      const std::int64_t now_ns = st::sim::monotonicNow_ns();
      if (now_ns < next_stats_ns) continue;
      const Snapshot cur{static_cast<double>(now_ns - wall_start_ns_) * 1e-9, bridge_->time_s(), cpuSeconds(),
                         bridge_->stats().imu_out};
      printStats("stats", *bridge_, *pacer_, n, prev, cur, plant_->device().q_m());
      if (opt_.lockstep > 0) printLockstep();
      prev = cur;
      next_stats_ns += stats_period_ns;
      if (next_stats_ns <= now_ns) next_stats_ns = now_ns + stats_period_ns;
    }
  }
  int lcmFailure() {
    std::fprintf(stderr, "sim_node: error: LCM failed while receiving on %s\n", url_.c_str());
    reason_ = "LCM error";
    return 1;
  }
  /// Ground truth for the tests and the demo summary (what a real flight cannot know).
  void observe() {
    const bool stepped = bridge_->stats().physics_steps != last_physics_steps_;
    last_physics_steps_ = bridge_->stats().physics_steps;
    if (stepped) touchdowns_ += reportContacts(*plant_, scenario_.obstacles);
    if (bridge_->time_s() >= next_figures_s_) {  // 100 Hz of simulated time
      sampleTruth();
      figures_->setTime(bridge_->time_s());
      figures_->observe(x_now_);
      next_figures_s_ += 0.01;
    }
  }
  void printLockstep() const {
    std::fprintf(stderr, "sim_node: lockstep: %d participants, %llu waits, %.1f s waited, longest %.1f ms (t=%.3f s, %s), "
                 "dropped %llu\n", bridge_->lockstep().active(), static_cast<unsigned long long>(waits_.waits),
                 waits_.total_s, 1e3 * waits_.longest_s, waits_.longest_at_s, waits_.longest_by.c_str(),
                 static_cast<unsigned long long>(bridge_->lockstep().dropped()));
  }
  /// The summary line and the truth JSON (--truth-out).
  int finish(int rc) {
    const double wall_s = static_cast<double>(st::sim::monotonicNow_ns() - wall_start_ns_) * 1e-9;
    const Snapshot start{0.0, 0.0, cpu0_, 0};
    const Snapshot end{wall_s, bridge_->time_s(), cpuSeconds(), bridge_->stats().imu_out};
    std::fprintf(stderr, "sim_node: stopped (%s) after %.3f s simulated in %.3f s wall\n", reason_, end.sim_s, wall_s);
    printStats("summary", *bridge_, *pacer_, plant_->numUavs(), start, end, plant_->device().q_m());
    if (opt_.truth_out.empty()) return rc;
    sampleTruth();
    figures_->finish(x_now_);
    const std::string j = truthJson(scenario_.name, *plant_, *bridge_, *pacer_, *figures_, touchdowns_, wall_s, opt_, waits_);
    // Atomically: the flight monitor reads it as soon as it exists.
    const std::string err = st::sim::writeFileAtomically(opt_.truth_out, j);
    if (!err.empty()) {
      std::fprintf(stderr, "sim_node: error: %s\n", err.c_str());
      return rc == 0 ? 1 : rc;
    }
    return rc;
  }

  const Options opt_;
  st::sim::Scenario scenario_;
  std::string url_;
  std::unique_ptr<ll::LcmLinks> links_;
  std::unique_ptr<st::sim::Plant> plant_;
  std::unique_ptr<st::sim::SimBridge> bridge_;
  std::unique_ptr<st::sim::RealTimePacer> pacer_;
  std::unique_ptr<st::sim::FlightFigures> figures_;
  std::vector<st::core::Vec3> x_now_;
  std::vector<int> fds_;
  LockstepWaits waits_;
  EventLog events_;
  double next_figures_s_ = 0.0, cpu0_ = 0.0;
  std::uint64_t touchdowns_ = 0, last_physics_steps_ = 0;
  std::int64_t wall_start_ns_ = 0;
  const char* reason_ = "duration reached";
};

}  // namespace

int main(int argc, char** argv) {
  SimNode node(parseArgs(argc, argv));
  if (const int rc = node.setUp()) return rc;
  return node.run();
}
