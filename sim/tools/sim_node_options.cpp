// sim_node's command line (sim_node_options.hpp).
#include "sim_node_options.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

namespace swarm_teleop {
namespace sim_node {

namespace {

const char* kUsage =
    "usage: sim_node --scenario FILE [--plant FILE]... [--set key=value]... [--rtf X] [--duration S]\n"
    "                [--lcm-url URL] [--no-preflight] [--stats-period S]\n"
    "                [--rotor-timeout S] [--haptic-timeout S] [--clock-hz HZ] [--hand-timeout S]\n"
    "                [--truth-out FILE] [--no-realtime] [--freeze-mocap I:T] [--max-lag S]\n"
    "                [--lockstep N] [--lockstep-grace S] [--lockstep-join-timeout S]\n"
    "  --scenario FILE      scenario YAML (config/scenarios/); its plant and rates are used\n"
    "  --plant FILE         adds FILE's top-level sections (plant, operator, report) to a\n"
    "                       system-only --scenario file (docs/flying_real_vehicles.md); repeatable\n"
    "  --set key=value      override a scenario value by dotted key (repeatable)\n"
    "  --rtf X              real-time factor in [0.001, 1000] (default 1; 0.5 = half speed); with\n"
    "                       --lockstep the cap of the achieved rtf (1000: as fast as the host goes)\n"
    "  --duration S         stop after S s of simulation time (default: run until SIGINT/SIGTERM)\n"
    "  --truth-out FILE     write the ground-truth figures (contacts, distances) as JSON at exit\n"
    "  --no-realtime        do not try SCHED_FIFO (priority 90, above the nodes) and mlockall\n"
    "  --freeze-mocap I:T   fault injection: UAV I's mocap repeats its last pose from T s on\n"
    "                       (as faults=[{kind: mocap_freeze, uav: I, at_s: T}]; the scenario's other\n"
    "                       hardware faults, docs/scenarios.md, are injected too)\n"
    "  --lcm-url URL        LCM base URL (default: $LCM_DEFAULT_URL, else " "udpm://239.255.76.67:7667?ttl=0);\n"
    "                       device links on its port and port + 1, UAV i's on port + 3i - 1 ..\n"
    "                       port + 3i + 1 (memq://: one bus)\n"
    "  --no-preflight       skip the check that LCM multicast delivers our own messages\n"
    "  --stats-period S     statistics line on stderr every S wall seconds (default 5, 0 = off)\n"
    "  --rotor-timeout S    rotor command watchdog, simulation s (default 0.1): motors to zero\n"
    "  --haptic-timeout S   HAPTIC_FORCE staleness, simulation s (default 0.05): zero force\n"
    "  --clock-hz HZ        SIM_CLOCK rate (default 1000 = every step at 1 kHz physics); must divide\n"
    "                       rates.physics_hz; 0 = off\n"
    "  --hand-timeout S     HAND_TARGET staleness, simulation s (default 0.5): the hand then holds\n"
    "                       the device centre until a fresh target (docs/operator.md)\n"
    "  --max-lag S          wall clock: lateness [s] beyond which the schedule is re-based after a\n"
    "                       stall of sim_node (default 0.02; the lost time is not simulated in a burst)\n"
    "  --lockstep N         lockstep simulated time with N participants (each loop of the stack):\n"
    "                       every step waits until all have done their work for it (docs/realtime.md)\n"
    "  --lockstep-grace S   wall seconds a due participant may stay silent before it is dropped\n"
    "                       from the lockstep (default 5; [0.5, 600])\n"
    "  --lockstep-join-timeout S  wall seconds to wait for the N participants (default 120)\n";


[[noreturn]] void usageError(const std::string& what) {
  std::fprintf(stderr, "sim_node: error: %s\n%s", what.c_str(), kUsage);
  std::exit(2);
}

double parseNumber(const std::string& opt, const std::string& text, double lo, double hi) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == nullptr || *end != '\0' || errno != 0 || !(v >= lo && v <= hi)) {
    std::ostringstream os;
    os << opt << " " << text << ": expected a number in [" << lo << ", " << hi << "]";
    usageError(os.str());
  }
  return v;
}

}  // namespace

Options parseArgs(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    // roslaunch appends ROS remapping arguments (__name:=sim, __log:=...): not ours, skip them.
    if (a.find(":=") != std::string::npos) continue;
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usageError(a + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "--scenario") {
      o.scenario = value();
    } else if (a == "--plant") {
      o.plant_files.push_back(value());
    } else if (a == "--set") {
      const std::string kv = value();
      if (kv.find('=') == std::string::npos || kv.front() == '=') {
        usageError("--set " + kv + ": expected key=value");
      }
      o.overrides.push_back(kv);
    } else if (a == "--rtf") {
      o.rtf = parseNumber(a, value(), 1e-3, 1e3);
    } else if (a == "--duration") {
      o.duration_s = parseNumber(a, value(), 0.0, 1e7);
    } else if (a == "--lcm-url") {
      o.lcm_url = value();
      if (o.lcm_url.empty()) usageError("--lcm-url needs a non-empty URL");
    } else if (a == "--freeze-mocap") {  // fault injection: UAV:T
      const std::string v = value();
      const auto c = v.find(':');
      if (c == std::string::npos) usageError("--freeze-mocap " + v + ": expected UAV:T (1-based id, seconds)");
      o.freeze_uav = static_cast<int>(parseNumber(a, v.substr(0, c), 1, 4096));
      o.freeze_from_s = parseNumber(a, v.substr(c + 1), 0.0, 1e7);
    } else if (a == "--no-realtime") {
      o.realtime = false;
    } else if (a == "--truth-out") {
      o.truth_out = value();
    } else if (a == "--no-preflight") {
      o.preflight = false;
    } else if (a == "--stats-period") {
      o.stats_period_s = parseNumber(a, value(), 0.0, 1e6);
    } else if (a == "--rotor-timeout") {
      o.rotor_timeout_s = parseNumber(a, value(), 1e-4, 10.0);
    } else if (a == "--haptic-timeout") {
      o.haptic_timeout_s = parseNumber(a, value(), 1e-4, 10.0);
    } else if (a == "--clock-hz") {
      const std::string v = value();
      const double hz = parseNumber(a, v, 0.0, 10000.0);
      if (hz != std::floor(hz)) usageError("--clock-hz " + v + ": expected an integer rate in [0, 10000] Hz");
      o.clock_hz = static_cast<int>(hz);
    } else if (a == "--lockstep") {
      const std::string v = value();
      const double n = parseNumber(a, v, 1.0, 100000.0);
      if (n != std::floor(n)) usageError("--lockstep " + v + ": expected a whole number of participants in [1, 100000]");
      o.lockstep = static_cast<int>(n);
    } else if (a == "--max-lag") {
      o.max_lag_s = parseNumber(a, value(), 1e-3, 60.0);
    } else if (a == "--lockstep-grace") {
      o.lockstep_grace_s = parseNumber(a, value(), 0.5, 600.0);
    } else if (a == "--lockstep-join-timeout") {
      o.lockstep_join_timeout_s = parseNumber(a, value(), 1.0, 3600.0);
    } else if (a == "--hand-timeout") {
      o.hand_timeout_s = parseNumber(a, value(), 1e-3, 10.0);
    } else {
      usageError("unknown argument " + a);
    }
  }
  if (o.scenario.empty()) usageError("--scenario FILE is required");
  return o;
}


}  // namespace sim_node
}  // namespace swarm_teleop
