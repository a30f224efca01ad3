// sim_node's command line: its options with their defaults, and the parser (usage on error,
// exit code 2; -h / --help prints it and exits 0). Private to the sim_node executable.
#pragma once

#include <string>
#include <vector>

namespace swarm_teleop {
namespace sim_node {

struct Options {
  std::string scenario;
  std::vector<std::string> plant_files;
  std::vector<std::string> overrides;
  double rtf = 1.0;
  double duration_s = 0.0;  // 0 = until a signal
  std::string truth_out;    // ground-truth figures (JSON) written at exit
  bool realtime = true;     // SCHED_FIFO 90 + mlockall when permitted
  int freeze_uav = 0;       // fault injection: frozen mocap of this UAV (0 = off)
  double freeze_from_s = 0.0;
  std::string lcm_url;
  bool preflight = true;
  double stats_period_s = 5.0;
  double rotor_timeout_s = 0.1;
  double haptic_timeout_s = 0.05;
  int clock_hz = 1000;          // SIM_CLOCK rate, 0 = off (divisibility checked by SimBridgeParams)
  double hand_timeout_s = 0.5;  // HAND_TARGET staleness
  double max_lag_s = 0.02;      // pacer re-base threshold (wall clock)
  int lockstep = 0;             // participants (0 = off)
  double lockstep_grace_s = 5.0;
  double lockstep_join_timeout_s = 120.0;
};

/// Parses argv (roslaunch's __name:= / __log:= arguments are skipped); exits on a bad one.
Options parseArgs(int argc, char** argv);

}  // namespace sim_node
}  // namespace swarm_teleop
