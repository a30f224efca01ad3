// scenario_runner: the whole human-swarm loop of the paper in one deterministic process, faster
// than real time, no ROS master and no LCM (its contract: docs/scenarios.md).
//
//   scenario_runner --scenario FILE.yaml --out DIR [--duration S] [--seed N]
//                   [--plant FILE]... [--set key=value]... [--log-rate HZ] [--quiet]
//
// Writes DIR/log.csv (header + one row per log tick, NED, SI) and DIR/summary.json, prints the
// key figures on stdout and a progress line on stderr every 2 s of wall time.
// Exit status: 0 run completed, 2 bad command line or scenario (the message names the key),
// 1 I/O or runtime failure.
#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "swarm_teleop/sim/atomic_file.hpp"
#include "swarm_teleop/sim/scenario.hpp"
#include "swarm_teleop/sim/scenario_run.hpp"

namespace {

void usage(std::FILE* to) {
  std::fprintf(to,
               "usage: scenario_runner --scenario FILE.yaml --out DIR [--duration S] [--seed N]\n"
               "                       [--plant FILE]... [--set key=value]... [--log-rate HZ] [--quiet]\n"
               "  --scenario FILE  scenario YAML (config/scenarios/*.yaml; keys in docs/scenarios.md)\n"
               "  --plant FILE     adds FILE's top-level sections (plant, operator, report) to a\n"
               "                   system-only --scenario file (repeatable)\n"
               "  --out DIR        output directory (created): log.csv, summary.json\n"
               "  --duration S     overrides duration_s\n"
               "  --seed N         overrides seed\n"
               "  --set k=v        overrides any scenario value by dotted key (repeatable),\n"
               "                   e.g. --set network.delay_ms=50 --set sets.control=[1,2]\n"
               "  --log-rate HZ    log.csv rows per simulated second (default 100; 0 = no log)\n"
               "  --quiet          no progress line on stderr\n");
}

bool makeDirs(const std::string& path) {
  std::string cur;
  for (std::size_t i = 0; i <= path.size(); ++i) {
    if (i == path.size() || path[i] == '/') {
      if (!cur.empty() && ::mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST) return false;
    }
    if (i < path.size()) cur += path[i];
  }
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

bool parseDouble(const char* s, double* v) {
  char* end = nullptr;
  *v = std::strtod(s, &end);
  return end != s && *end == '\0' && std::isfinite(*v);
}

/// The command line. Returns -1 to go on, else the exit status (0 after --help, 2 on a usage error).
struct Args {
  std::string scenario_file, out_dir;
  std::vector<std::string> sets, plant_files;
  double log_rate = 100.0;
  bool quiet = false;
};

int parseArgs(int argc, char** argv, Args* out) {
  Args& r = *out;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto value = [&](const char* name) -> const char* {
      if (a + 1 >= argc) {
        std::fprintf(stderr, "scenario_runner: %s needs a value\n", name);
        usage(stderr);
        std::exit(2);
      }
      return argv[++a];
    };
    if (arg == "--scenario") r.scenario_file = value("--scenario");
    else if (arg == "--out") r.out_dir = value("--out");
    else if (arg == "--set") r.sets.push_back(value("--set"));
    else if (arg == "--plant") r.plant_files.push_back(value("--plant"));
    else if (arg == "--duration") r.sets.push_back(std::string("duration_s=") + value("--duration"));
    else if (arg == "--seed") r.sets.push_back(std::string("seed=") + value("--seed"));
    else if (arg == "--log-rate") {
      const char* v = value("--log-rate");
      if (!parseDouble(v, &r.log_rate) || r.log_rate < 0) {
        std::fprintf(stderr, "scenario_runner: --log-rate: '%s' is not a rate >= 0 [Hz]\n", v);
        return 2;
      }
    } else if (arg == "--quiet") r.quiet = true;
    else if (arg == "--help" || arg == "-h") {
      usage(stdout);
      return 0;
    } else {
      std::fprintf(stderr, "scenario_runner: unknown argument '%s'\n", arg.c_str());
      usage(stderr);
      return 2;
    }
  }
  if (r.scenario_file.empty() || r.out_dir.empty()) {
    std::fprintf(stderr, "scenario_runner: --scenario and --out are required\n");
    usage(stderr);
    return 2;
  }
  return -1;
}

void printSummary(const swarm_teleop::sim::Scenario& sc, const swarm_teleop::sim::RunSummary& s) {
  std::printf("scenario_runner: %s, %d UAVs, %.2f s simulated in %.2f s wall (%.0f UAV-s per wall-s)\n",
              sc.name.c_str(), s.num_uavs, s.sim_time_s, s.wall_time_s, s.uav_seconds_per_wall_second);
  std::printf("  collisions %llu (UAV-UAV %llu, UAV-obstacle %llu), separations %llu\n",
              static_cast<unsigned long long>(s.collisions), static_cast<unsigned long long>(s.uav_uav_contacts),
              static_cast<unsigned long long>(s.uav_obstacle_contacts), static_cast<unsigned long long>(s.separations));
  std::printf("  min inter-UAV %.3f m, max edge %.3f m, min obstacle clearance %.3f m\n", s.min_interdistance_m,
              s.max_edge_distance_m, s.min_obstacle_clearance_m);
  std::printf("  max VP-UAV tracking error %.3f m, filter RMS error %.3f deg\n", s.max_tracking_error_m,
              s.cf_rms_error_deg);
  std::printf("  min E %.4f J, int f^T qdot %.4f J, PSPM %llu passed / %llu modulated\n", s.min_energy_reservoir_J,
              s.master_energy_in_J, static_cast<unsigned long long>(s.pspm_passthrough),
              static_cast<unsigned long long>(s.pspm_modulated));
  if (s.uavs_past_line >= 0) std::printf("  UAVs past the line: %d / %d\n", s.uavs_past_line, s.num_uavs);
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (const int rc = parseArgs(argc, argv, &args); rc >= 0) return rc;
  const std::string& out_dir = args.out_dir;
  const double log_rate = args.log_rate;

  swarm_teleop::sim::Scenario sc;
  try {
    sc = swarm_teleop::sim::loadScenario(args.scenario_file, args.sets, args.plant_files);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "scenario_runner: %s\n", e.what());
    return 2;
  }
  if (!makeDirs(out_dir)) {
    std::fprintf(stderr, "scenario_runner: cannot create output directory '%s': %s\n", out_dir.c_str(),
                 std::strerror(errno));
    return 1;
  }

  swarm_teleop::sim::RunOptions opt;
  opt.log_rate_hz = log_rate;
  opt.progress = args.quiet ? nullptr : stderr;
  std::FILE* log = nullptr;
  const std::string log_path = out_dir + "/log.csv";
  if (log_rate > 0) {
    log = std::fopen(log_path.c_str(), "wb");
    if (!log) {
      std::fprintf(stderr, "scenario_runner: cannot write %s: %s\n", log_path.c_str(), std::strerror(errno));
      return 1;
    }
    static char buffer[1 << 20];
    std::setvbuf(log, buffer, _IOFBF, sizeof buffer);
    opt.log = log;
  } else {
    std::remove(log_path.c_str());  // no stale log from an earlier run
  }

  swarm_teleop::sim::RunSummary s;
  try {
    s = swarm_teleop::sim::runScenario(sc, opt);
  } catch (const swarm_teleop::sim::ScenarioError& e) {
    std::fprintf(stderr, "scenario_runner: %s\n", e.what());
    if (log) std::fclose(log);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "scenario_runner: run failed: %s\n", e.what());
    if (log) std::fclose(log);
    return 1;
  }
  if (log && std::fclose(log) != 0) {
    std::fprintf(stderr, "scenario_runner: error writing %s\n", log_path.c_str());
    return 1;
  }
  const std::string summary_path = out_dir + "/summary.json";
  // Atomically: a campaign that reads it never sees half a summary.
  const std::string err = swarm_teleop::sim::writeFileAtomically(summary_path, swarm_teleop::sim::summaryJson(sc, s));
  if (!err.empty()) {
    std::fprintf(stderr, "scenario_runner: %s\n", err.c_str());
    return 1;
  }

  printSummary(sc, s);
  std::printf("  wrote %s%s\n", summary_path.c_str(), log ? (" and " + log_path).c_str() : "");
  return 0;
}
